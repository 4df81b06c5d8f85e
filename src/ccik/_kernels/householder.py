"""Householder QR of ``A^T`` for the well-conditioned fast path of the steps.

For ``A`` (6, m) with m >= 6, ``A^T = Q R`` (Q: m x 6 orthonormal columns
stored as 6 Householder reflectors, R: 6 x 6 upper triangular). Then
``A = R^T Q^T`` and, when A has full row rank,

    A^+ V = Q R^-T V                       (minimum-norm solution)
    A^T (A A^T + lambda^2 I)^-1 V = Q R z,  (R^T R + lambda^2 I) z = V

``inverse_upper`` also gives the rigorous bound
``sigma_min(A) = sigma_min(R) >= 1 / |R^-1|_F`` used to certify that NumPy's
pseudo-inverse rule would keep every singular value, in which case the QR
solution *is* the pseudo-inverse solution.
"""

import math

from numba import njit


@njit(cache=True)
def qr_of_transpose(A, m, H, R, tau):
    """Householder QR of ``A[:, :m]^T``; reflector k is stored in ``H[k, k:m]``.

    ``H`` (6, m) is overwritten (row j of H is column j of A^T), ``R`` (6, 6)
    receives the triangular factor, ``tau`` (6,) the reflector scales
    (``H_k = I - tau_k v_k v_k^T``; ``tau_k = 0`` for a zero column).
    """
    for j in range(6):
        for i in range(m):
            H[j, i] = A[j, i]
        for i in range(6):
            R[j, i] = 0.0
    for k in range(6):
        norm2 = 0.0
        for i in range(k, m):
            norm2 += H[k, i] * H[k, i]
        if norm2 == 0.0:
            tau[k] = 0.0
            for j in range(k + 1, 6):
                R[k, j] = H[j, k]
            continue
        normx = math.sqrt(norm2)
        x0 = H[k, k]
        alpha = -normx if x0 >= 0.0 else normx
        v0 = x0 - alpha
        H[k, k] = v0
        t = 1.0 / (normx * (normx + abs(x0)))  # 2 / |v|^2
        tau[k] = t
        R[k, k] = alpha
        for j in range(k + 1, 6):
            acc = 0.0
            for i in range(k, m):
                acc += H[k, i] * H[j, i]
            f = t * acc
            for i in range(k, m):
                H[j, i] -= f * H[k, i]
            R[k, j] = H[j, k]


@njit(cache=True)
def apply_q(H, tau, m, w, out):
    """``out[:m] = Q [w; 0]`` for the Q of :func:`qr_of_transpose`."""
    for i in range(6):
        out[i] = w[i]
    for i in range(6, m):
        out[i] = 0.0
    for k in range(5, -1, -1):
        t = tau[k]
        if t == 0.0:
            continue
        acc = 0.0
        for i in range(k, m):
            acc += H[k, i] * out[i]
        f = t * acc
        for i in range(k, m):
            out[i] -= f * H[k, i]


@njit(cache=True)
def inverse_upper(R, Rinv):
    """Write ``R^-1`` (6 x 6 upper triangular); return ``|R^-1|_F`` (inf if singular)."""
    for j in range(6):
        for i in range(6):
            Rinv[i, j] = 0.0
    for j in range(6):
        if R[j, j] == 0.0:
            return math.inf
        Rinv[j, j] = 1.0 / R[j, j]
        for i in range(j - 1, -1, -1):
            acc = 0.0
            for k in range(i + 1, j + 1):
                acc += R[i, k] * Rinv[k, j]
            Rinv[i, j] = -acc / R[i, i]
    total = 0.0
    for i in range(6):
        for j in range(i, 6):
            total += Rinv[i, j] * Rinv[i, j]
    return math.sqrt(total)


@njit(cache=True)
def tikhonov_factor(R, damping, Rh, row):
    """Upper-triangular ``Rh`` (6, 6) with ``Rh^T Rh = R^T R + damping^2 I``.

    Givens rotations fold ``damping * I`` into ``R`` one row at a time, so
    ``R^T R`` is never formed. ``row`` (6,) is scratch.
    """
    for i in range(6):
        for j in range(6):
            Rh[i, j] = R[i, j] if j >= i else 0.0
    for k in range(6):
        for j in range(6):
            row[j] = 0.0
        row[k] = damping
        for j in range(k, 6):
            b = row[j]
            if b == 0.0:
                continue
            a = Rh[j, j]
            r = math.hypot(a, b)
            c = a / r
            s = b / r
            for q in range(j, 6):
                u = Rh[j, q]
                w = row[q]
                Rh[j, q] = c * u + s * w
                row[q] = c * w - s * u


@njit(cache=True)
def solve_upper_transpose(R, b, out):
    """``out = R^-T b`` for upper-triangular R (6, 6): forward substitution."""
    for i in range(6):
        acc = b[i]
        for k in range(i):
            acc -= R[k, i] * out[k]
        out[i] = acc / R[i, i]


@njit(cache=True)
def solve_upper(R, b, out):
    """``out = R^-1 b`` for upper-triangular R (6, 6): back substitution."""
    for i in range(5, -1, -1):
        acc = b[i]
        for k in range(i + 1, 6):
            acc -= R[i, k] * out[k]
        out[i] = acc / R[i, i]
