"""A straightforward NumPy implementation of the three methods, for the benchmark only.

This is the code a researcher would write today: a Python loop per target,
small NumPy arrays per segment and ``np.linalg.pinv``. It exists to measure
ccik's kernel against it (``ccik bench``), which also checks that both take
the same number of iterations on the same targets. ccik never uses it to
solve anything.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccik.solvers.options import SolveOptions

Array = NDArray[np.float64]


def _skew(w: Array) -> Array:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _segment(kappa: float, phi: float, length: float) -> Array:
    theta = kappa * length
    a = np.array([-np.sin(phi), np.cos(phi), 0.0])
    b = np.array([np.cos(phi), np.sin(phi), 0.0])
    K = _skew(a)
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * K @ K
    if abs(theta) < 1e-12:
        T[:3, 3] = [0.0, 0.0, length]
    else:
        z = np.array([0.0, 0.0, 1.0])
        T[:3, 3] = length * ((1.0 - np.cos(theta)) / theta * b + np.sin(theta) / theta * z)
    return T


def _log(T: Array) -> Array:
    R, p = T[:3, :3], T[:3, 3]
    s = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    theta = np.arctan2(np.linalg.norm(s), (np.trace(R) - 1.0) / 2.0)
    if theta < 1e-6:
        w = s * (1.0 + theta**2 / 6.0)
        W = _skew(w)
        v = (np.eye(3) - 0.5 * W + W @ W / 12.0) @ p
        return np.concatenate([w, v])
    if np.pi - theta < 1e-6:
        axis = np.sqrt(np.maximum((np.diag(R) + 1.0) / 2.0, 0.0))
        k = int(np.argmax(axis))
        axis = (R[:, k] + np.eye(3)[:, k]) / (2.0 * axis[k])
        w = theta * axis / np.linalg.norm(axis)
    else:
        w = theta / np.sin(theta) * s
    W = _skew(w)
    coef = (1.0 - theta * np.sin(theta) / (2.0 * (1.0 - np.cos(theta)))) / theta**2
    v = (np.eye(3) - 0.5 * W + coef * W @ W) @ p
    return np.concatenate([w, v])


def _adjoint(T: Array) -> Array:
    R, p = T[:3, :3], T[:3, 3]
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = R
    Ad[3:, 3:] = R
    Ad[3:, :3] = _skew(p) @ R
    return Ad


def _jacobian(x: Array, n: int, frames: list[Array], with_lengths: bool) -> Array:
    cols = 3 * n if with_lengths else 2 * n
    J = np.zeros((6, cols))
    for i in range(n):
        kappa, phi, ell = x[i], x[n + i], x[2 * n + i]
        theta = kappa * ell
        a = np.array([-np.sin(phi), np.cos(phi), 0.0])
        b = np.array([np.cos(phi), np.sin(phi), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        if abs(theta) < 1e-6:
            B, C, A = 0.5, theta / 6.0, 1.0
        else:
            A = np.sin(theta) / theta
            B = (1.0 - np.cos(theta)) / theta**2
            C = (theta - np.sin(theta)) / theta**2
        col_k = np.concatenate([ell * a, ell**2 * (-B * b + C * z)])
        col_p = np.concatenate([theta**2 * B * z - theta * A * b, -ell * theta * B * a])
        col_l = np.concatenate([kappa * a, z])
        Ad = _adjoint(frames[i])
        J[:, i] = Ad @ col_k
        J[:, n + i] = Ad @ col_p
        if with_lengths:
            J[:, 2 * n + i] = Ad @ col_l
    return J


_MASK = (1 << 64) - 1


def _splitmix64(z: int) -> int:
    z = (z + 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def _uniform(seed: int, index: int) -> float:
    return (_splitmix64(_splitmix64(seed) ^ index) >> 11) / 9007199254740992.0


def solve(L: Array, target: Array, method: str,
          options: SolveOptions | None = None) -> tuple[int, float]:
    """Solve one target from the straight start with ``options`` (default: the paper's
    conventions, which this baseline implements: success by ``e_V < tol``, unit
    lengths, the last iterate); returns ``(iterations, final e_V)``."""
    o = SolveOptions.paper() if options is None else options
    if o.criterion != "twist":
        raise ValueError("the NumPy baseline implements the paper's criterion only")
    beta, damping, length_ratio = o.beta, o.dls.damping, o.vvl.length_ratio
    max_iter, tol = o.max_iter, o.tol
    seed, patience, bending_limit = o.lm.seed, o.lm.patience, o.lm.bending_limit
    lm_scale, lm_floor, restart_range = o.lm.scale, o.lm.floor, o.lm.restart_range
    n = L.size
    vvl = method == "vvl"
    x = np.zeros(3 * n)
    x[2 * n:] = L * (length_ratio if vvl else 1.0)
    err = np.inf
    best, stalled, restarts = np.inf, 0, 0
    it = 0
    while True:
        frames = [np.eye(4)]
        for i in range(n):
            frames.append(frames[-1] @ _segment(x[i], x[n + i], x[2 * n + i]))
        V = _log(target @ np.linalg.inv(frames[-1]))
        err = float(np.linalg.norm(V))
        d = L - x[2 * n:]
        if (err < tol and np.abs(d).max() < tol) or it == max_iter:
            return it, err
        if method == "lm" and patience > 0:
            best, stalled = (err, 0) if err < 0.5 * best else (best, stalled + 1)
            if stalled >= patience:
                restarts += 1
                span = min(restart_range, bending_limit)
                for i in range(n):
                    k = restarts * 2 * n + 2 * i
                    x[i] = span * (2 * _uniform(seed, k) - 1) / L[i]
                    x[n + i] = np.pi * (2 * _uniform(seed, k + 1) - 1)
                best, stalled = np.inf, 0
                it += 1
                continue
        J = _jacobian(x, n, frames, vvl)
        if method == "jacobian":
            x[:2 * n] += beta * (np.linalg.pinv(J) @ V)
        elif method == "dls":
            x[:2 * n] += beta * (J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), V))
        elif vvl:
            Ja = np.vstack([J, np.hstack([np.zeros((n, 2 * n)), np.eye(n)])])
            x += beta * (np.linalg.pinv(Ja) @ np.concatenate([V, d]))
        elif method == "lm":
            lam = lm_scale * 0.5 * err * err + lm_floor
            x[:2 * n] += J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), V)
            limit = bending_limit / L
            x[:n] = np.clip(x[:n], -limit, limit)
        else:
            raise ValueError(f"the NumPy baseline has no method {method!r}")
        it += 1
