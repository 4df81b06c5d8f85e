"""Householder QR of ``A^T`` for the well-conditioned fast path of the steps.

For ``A`` (6, m) with m >= 6, ``A^T = Q R`` (Q: m x 6 orthonormal columns
stored as 6 Householder reflectors, R: 6 x 6 upper triangular). Then
``A = R^T Q^T`` and, when A has full row rank,

    A^+ V = Q R^-T V                       (minimum-norm solution)

and :func:`qr_of_damped_transpose` gives the QR of a stacked ``[A^T; lambda I]``, for the
damped step when its normal equations cannot be trusted (:mod:`ccik._kernels.linalg.damped`).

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

    ``H`` (6, >= m) is overwritten (row j of H is column j of A^T), ``R`` (6, 6)
    receives the triangular factor, ``tau`` (6,) the reflector scales
    (``H_k = I - tau_k v_k v_k^T``; ``tau_k = 0`` for a zero column).
    """
    for j in range(6):
        for i in range(m):
            H[j, i] = A[j, i]
    _factor(H, m, m, R, tau)


@njit(cache=True)
def qr_of_damped_transpose(A, m, damping, H, R, tau):
    """The triangular factor ``R`` (6, 6) of the QR of ``[A[:, :m]^T; damping I]``, so
    ``R^T R = A A^T + damping^2 I`` without forming ``A A^T``. ``H`` (6, >= m + 6) is
    overwritten; the damping block's fill-in is banded, so reflector k spans rows
    ``k .. m + k`` only."""
    for j in range(6):
        for i in range(m):
            H[j, i] = A[j, i]
        for i in range(6):
            H[j, m + i] = damping if i == j else 0.0
    _factor(H, m, m + 6, R, tau)


@njit(cache=True)
def apply_qt_damped(H, tau, dense, b):
    """``b = Q^T b`` in place for the Q of :func:`qr_of_damped_transpose` with ``m =
    dense`` (``b`` of length dense + 6)."""
    for k in range(6):
        if tau[k] != 0.0:
            _reflect(H, k, tau[k], b, dense + k + 1)


@njit(cache=True, inline="always")
def _reflect(H, k, t, v, end):
    """``v[k:end] -= t (h . v) h`` for the reflector ``h = H[k, k:end]``."""
    acc = 0.0
    for i in range(k, end):
        acc += H[k, i] * v[i]
    f = t * acc
    for i in range(k, end):
        v[i] -= f * H[k, i]


@njit(cache=True)
def _factor(H, dense, rows, R, tau):
    """Householder QR of the (rows x 6) matrix stored transposed in ``H``: its first
    ``dense`` rows are full, row ``dense + i`` of the rest is zero left of column i, so
    reflector k spans rows ``k .. min(rows, dense + k + 1) - 1``."""
    for j in range(6):
        for i in range(6):
            R[j, i] = 0.0
    for k in range(6):
        end = min(rows, dense + k + 1)
        norm2 = 0.0
        for i in range(k, end):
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
            for i in range(k, end):
                acc += H[k, i] * H[j, i]
            f = t * acc
            for i in range(k, end):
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
        if tau[k] != 0.0:
            _reflect(H, k, tau[k], out, m)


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
