"""Independent NumPy computations of one step of each method, and of a whole vvl run
(tests only)."""

from __future__ import annotations

import numpy as np

from tests.oracles import fk_expm, jacobian_complex_step, jacobian_fd, log_se3


def error_twist(target: np.ndarray, kappa, phi, lengths) -> np.ndarray:
    """V_D = log(T_D T_e^-1) with scipy's logm."""
    return log_se3(target @ np.linalg.inv(fk_expm(kappa, phi, lengths)))


def reference_step(method: str, target: np.ndarray, x: np.ndarray, L: np.ndarray,
                   beta: float, damping: float, J: np.ndarray | None = None,
                   rcond: float = 1e-15, V: np.ndarray | None = None) -> np.ndarray:
    """x after one step of ``method``, with np.linalg.pinv(..., rcond) on J.

    ``J`` defaults to the finite-difference Jacobian of scipy-expm kinematics.
    At an exactly singular configuration the differences leave noise of about
    1e-10 where the true singular values are 0, so there ``rcond`` must be
    set above the differences' accuracy (1e-7 does) to find the true rank.
    ``V`` defaults to the error twist from scipy-expm kinematics.
    """
    n = L.size
    kappa, phi, lengths = x[:n], x[n:2 * n], x[2 * n:]
    if V is None:
        V = error_twist(target, kappa, phi, lengths)
    if J is None:
        J = jacobian_fd(kappa, phi, lengths, wrt_lengths=(method == "vvl"))
    if method == "jacobian":
        dx = np.concatenate([np.linalg.pinv(J[:, :2 * n], rcond=rcond) @ V, np.zeros(n)])
    elif method == "dls":
        A = J[:, :2 * n]
        dy = A.T @ np.linalg.solve(A @ A.T + damping**2 * np.eye(6), V)
        dx = np.concatenate([dy, np.zeros(n)])
    elif method == "vvl":
        Ja = np.vstack([J, np.hstack([np.zeros((n, 2 * n)), np.eye(n)])])
        dx = np.linalg.pinv(Ja, rcond=rcond) @ np.concatenate([V, L - lengths])
    else:
        raise ValueError(method)
    out: np.ndarray = x + beta * dx
    return out


def vvl_run(target: np.ndarray, L: np.ndarray, x0: np.ndarray, beta: float, tol: float,
            max_iter: int) -> tuple[bool, int]:
    """A whole vvl run from ``x0`` = [kappa; phi; lengths]: (converged, steps taken).

    Converged means e_V < tol and max |l - L| < tol max(L), checked before each step;
    the steps are ``np.linalg.pinv`` (cutoff 1e-15, as ccik's) of the augmented
    Jacobian, which comes from complex-step differences of the arc formula (exact to
    rounding, also at the straight start), and e_V from scipy's expm and logm.
    """
    n = L.size
    x = np.array(x0, dtype=float)
    for k in range(max_iter + 1):
        kappa, phi, lengths = x[:n], x[n:2 * n], x[2 * n:]
        V = error_twist(target, kappa, phi, lengths)
        if np.linalg.norm(V) < tol and np.abs(lengths - L).max() < tol * L.max():
            return True, k
        if k == max_iter:
            break
        J = jacobian_complex_step(kappa, phi, lengths)
        Ja = np.vstack([J, np.hstack([np.zeros((n, 2 * n)), np.eye(n)])])
        x = x + beta * (np.linalg.pinv(Ja, rcond=1e-15) @ np.concatenate([V, L - lengths]))
    return False, max_iter
