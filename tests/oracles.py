"""Independent reference implementations used only by the tests.

Nothing here calls ccik: forward kinematics from the classical arc transform
(Webster and Jones, 2010) or from ``scipy.linalg.expm`` of each twist,
logarithms from ``scipy.linalg.logm``, derivatives from central differences.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm, logm


def hat(xi: np.ndarray) -> np.ndarray:
    """4x4 twist matrix of [omega; v]."""
    w, v = xi[:3], xi[3:]
    return np.array([[0.0, -w[2], w[1], v[0]],
                     [w[2], 0.0, -w[0], v[1]],
                     [-w[1], w[0], 0.0, v[2]],
                     [0.0, 0.0, 0.0, 0.0]])


def vee(X: np.ndarray) -> np.ndarray:
    return np.array([X[2, 1], X[0, 2], X[1, 0], X[0, 3], X[1, 3], X[2, 3]])


def rot_z(phi: complex) -> np.ndarray:
    T = np.eye(4, dtype=np.result_type(phi, float))
    c, s = np.cos(phi), np.sin(phi)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def webster_jones_arc(kappa: complex, phi: complex, length: complex) -> np.ndarray:
    """Classical CC arc: Rz(phi) [bend by theta about y in the xz-plane] Rz(-phi).

    Accepts complex arguments (for complex-step derivatives).
    """
    theta = kappa * length
    c, s = np.cos(theta), np.sin(theta)
    if kappa == 0.0:
        px, pz = 0.0, length
    else:  # (1 - cos theta) written as 2 sin^2(theta / 2) to avoid cancellation
        px, pz = 2.0 * np.sin(theta / 2) ** 2 / kappa, s / kappa
    bend = np.array([[c, 0.0, s, px],
                     [0.0, 1.0, 0.0, 0.0],
                     [-s, 0.0, c, pz],
                     [0.0, 0.0, 0.0, 1.0]], dtype=np.result_type(theta, float))
    out: np.ndarray = rot_z(phi) @ bend @ rot_z(-phi)
    return out


def strain_twist(kappa: float, phi: float, length: float) -> np.ndarray:
    """The paper's V = l [kappa R(phi) e_y ; e_z]."""
    return length * np.array([-kappa * np.sin(phi), kappa * np.cos(phi), 0.0, 0.0, 0.0, 1.0])


def fk_webster_jones(kappa, phi, lengths) -> np.ndarray:
    T = np.eye(4)
    for k, p, ell in zip(kappa, phi, lengths, strict=True):
        T = T @ webster_jones_arc(float(k), float(p), float(ell)).real
    return T


def fk_expm(kappa, phi, lengths) -> np.ndarray:
    T = np.eye(4)
    for k, p, ell in zip(kappa, phi, lengths, strict=True):
        T = T @ expm(hat(strain_twist(float(k), float(p), float(ell))))
    return T


def log_se3(T: np.ndarray) -> np.ndarray:
    """vee(logm(T)) for T near the identity (principal logarithm)."""
    return vee(np.real(logm(T)))


def jacobian_fd(kappa, phi, lengths, *, wrt_lengths: bool = False,
                rel_step: float = 1e-6) -> np.ndarray:
    """Spatial Jacobian by central differences of FK through the logarithm.

    Column of parameter a: (log(T(a + h) T^-1) - log(T(a - h) T^-1)) / 2h,
    with steps scaled to each parameter's natural size (1/l for kappa,
    radians for phi, l for lengths).
    """
    kappa, phi, lengths = (np.asarray(a, dtype=float) for a in (kappa, phi, lengths))
    n = kappa.size
    x = np.concatenate([kappa, phi, lengths])
    T0inv = np.linalg.inv(fk_expm(kappa, phi, lengths))
    cols = 3 * n if wrt_lengths else 2 * n
    J = np.empty((6, cols))
    for c in range(cols):
        seg = c % n
        scale = 1.0 / lengths[seg] if c < n else (1.0 if c < 2 * n else lengths[seg])
        h = rel_step * scale
        xp, xm = x.copy(), x.copy()
        xp[c] += h
        xm[c] -= h
        Tp = fk_expm(xp[:n], xp[n:2 * n], xp[2 * n:])
        Tm = fk_expm(xm[:n], xm[n:2 * n], xm[2 * n:])
        J[:, c] = (log_se3(Tp @ T0inv) - log_se3(Tm @ T0inv)) / (2.0 * h)
    return J


def jacobian_complex_step(kappa, phi, lengths, h: float = 1e-30) -> np.ndarray:
    """Spatial Jacobian by complex-step differentiation of the arc formula (3n columns).

    ``dT = Im(T(a + i h)) / h`` is exact to rounding (no subtraction), and the
    spatial twist of the column is ``vee(dT T^-1)``; this stays accurate for
    the tiny columns of a nearly straight segment, where differences cannot.
    """
    kappa, phi, lengths = (np.asarray(a, dtype=float) for a in (kappa, phi, lengths))
    n = kappa.size
    x = np.concatenate([kappa, phi, lengths]).astype(complex)
    T0inv = np.linalg.inv(fk_webster_jones(kappa, phi, lengths))
    J = np.empty((6, 3 * n))
    for c in range(3 * n):
        xp = x.copy()
        xp[c] += 1j * h
        T = np.eye(4, dtype=complex)
        for k, p, ell in zip(xp[:n], xp[n:2 * n], xp[2 * n:], strict=True):
            T = T @ webster_jones_arc(k, p, ell)
        J[:, c] = vee(np.imag(T) / h @ T0inv)
    return J


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    out: np.ndarray = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return out


def tip_errors(target: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Distance of T's origin from the target's [length] and the angle of
    R_D R^T [rad] (scipy's Rotation)."""
    from scipy.spatial.transform import Rotation

    pos = float(np.linalg.norm(target[:3, 3] - T[:3, 3]))
    R = target[:3, :3] @ T[:3, :3].T
    return pos, float(Rotation.from_matrix(R).magnitude())
