"""Update rules of the paper's methods.

With ``A = [J_kappa J_phi]`` (6 x 2n), ``B = J_l`` (6 x n), ``V`` the error
twist and ``d = L - l``, the steps (before the factor beta) are

* benchmark Jacobian: ``dy = A^+ V``;
* DLS: ``dy = A^T (A A^T + lambda^2 I)^-1 V``;
* VVL: ``[dy; dl] = J_a^+ [V; d]`` with ``J_a = [[A, B], [0, I]]``;

where ``X^+`` is the Moore-Penrose pseudo-inverse with NumPy's rule
(``np.linalg.pinv``): singular values ``<= rcond * max(s)`` count as zero.

Wide Jacobians (n >= 3, 2n >= 6): a Householder QR ``A^T = Q R`` reduces
every step to the 6 x 6 factor R. When a rigorous bound certifies that
the matrix is far from NumPy's cutoff (condition number <= 1e10, five
orders of magnitude away), the pseudo-inverse keeps every singular value
and equals the minimum-norm solution, computed from R directly:
``A^+ V = Q R^-T V`` and, for VVL, ``dl = d``, ``dy = Q R^-T (V - B d)``
(the virtual lengths then return to L geometrically, at rate 1 - beta).
Otherwise the rank is decided by a Jacobi SVD of a small square matrix
with exactly the same singular values: ``R^T`` (6 x 6), since
``A = R^T Q^T``; for VVL ``G = [[R^T, B], [0, I]]`` ((6 + n) square), since
``J_a = G diag(Q^T, I)`` and so ``J_a^+ = diag(Q, I) G^+``. DLS with
lambda > 0 needs no rank decision: ``R^T R + lambda^2 I`` is factorised by
Givens rotations without forming ``R^T R``.

Tall Jacobians (n <= 2): a thin SVD of A (or of J_a for VVL) directly.
"""

import math

from numba import njit

from ccik._kernels.householder import (
    apply_q,
    inverse_upper,
    qr_of_transpose,
    solve_upper,
    solve_upper_transpose,
    tikhonov_factor,
)
from ccik._kernels.jacobi_svd import jacobi_pinv_solve

# Certified condition-number bound below which the QR solution is used.
QR_COND_LIMIT = 1e10


@njit(cache=True)
def cutoff(s, r, rcond):
    """``rcond * max(s[:r])``: singular values at or below it count as zero."""
    smax = 0.0
    for k in range(r):
        if s[k] > smax:
            smax = s[k]
    return rcond * smax


@njit(cache=True)
def _dot_row(Ut, k, rhs, p):
    acc = 0.0
    for i in range(p):
        acc += Ut[k, i] * rhs[i]
    return acc


@njit(cache=True)
def pinv_apply(Ut, s, Vt, r, p, m, rhs, cut, out):
    """``out[:m] = A^+ rhs`` for A (p, m) given by its thin SVD; s <= cut count as 0."""
    for j in range(m):
        out[j] = 0.0
    for k in range(r):
        if s[k] > cut:
            coef = _dot_row(Ut, k, rhs, p) / s[k]
            for j in range(m):
                out[j] += coef * Vt[k, j]


@njit(cache=True)
def dls_apply(Ut, s, Vt, r, m, rhs, damping, out):
    """``out[:m] = A^T (A A^T + damping^2 I)^-1 rhs`` for A (6, m) given by its thin SVD."""
    lam2 = damping * damping
    for j in range(m):
        out[j] = 0.0
    for k in range(r):
        sk = s[k]
        coef = _dot_row(Ut, k, rhs, 6) * sk / (sk * sk + lam2)
        for j in range(m):
            out[j] += coef * Vt[k, j]


@njit(cache=True)
def wide_step(method_is_vvl, use_damping, J, m, n, V, d, damping, rcond, ws6, wsg,
              dy, dl):
    """Step of a method for a wide Jacobian (m = 2n >= 6); see the module doc.

    ``J`` (6, 2n or 3n) holds ``[A B]``. ``ws6`` is a tuple of scratch
    ``(H (6, m), R, Rinv, Rh (6, 6), tau, w, z (6,), C6 (6, 1), W6 (6, 6))``;
    ``wsg`` of ``(G, Wg (6+n, 6+n), cg (6+n, 1), rhs_g, out_g, norms_g (6+n,))``
    (VVL only). Writes ``dy`` (m,) and, for VVL, ``dl`` (n,).
    Returns True if the certified QR solution was used.
    """
    H, R, Rinv, Rh, tau, w, z, C6, W6 = ws6
    qr_of_transpose(J, m, H, R, tau)
    if use_damping:
        tikhonov_factor(R, damping, Rh, w)
        solve_upper_transpose(Rh, V, w)
        solve_upper(Rh, w, z)
        for i in range(6):
            acc = 0.0
            for j in range(i, 6):
                acc += R[i, j] * z[j]
            w[i] = acc
        apply_q(H, tau, m, w, dy)
        return True

    inv_f = inverse_upper(R, Rinv)
    cond = math.inf
    a2 = 0.0
    for i in range(6):
        for j in range(m):
            a2 += J[i, j] * J[i, j]
    if not math.isfinite(inv_f):
        pass
    elif method_is_vvl:
        # J_a = [[R^T, B], [0, I]] P has right inverse X = [[R^-T, -R^-T B], [0, I]],
        # so sigma_min(J_a) >= 1/|X|_F; sigma_max(J_a) <= |J_a|_F.
        x2 = float(n)
        b2 = 0.0
        for j in range(n):
            for i in range(6):
                acc = 0.0
                for k in range(i + 1):
                    acc += Rinv[k, i] * J[k, m + j]
                x2 += acc * acc
                b2 += J[i, m + j] * J[i, m + j]
        for i in range(6):
            for k in range(i, 6):
                x2 += Rinv[i, k] * Rinv[i, k]
        cond = math.sqrt(x2 * (a2 + b2 + n))
    else:
        cond = inv_f * math.sqrt(a2)

    if cond <= QR_COND_LIMIT:
        for i in range(6):
            acc = V[i]
            if method_is_vvl:
                for j in range(n):
                    acc -= J[i, m + j] * d[j]
            z[i] = acc
        for i in range(6):
            acc = 0.0
            for k in range(i + 1):
                acc += Rinv[k, i] * z[k]
            w[i] = acc
        apply_q(H, tau, m, w, dy)
        if method_is_vvl:
            for j in range(n):
                dl[j] = d[j]
        return True

    if not method_is_vvl:
        for i in range(6):
            for k in range(6):
                Rh[i, k] = R[k, i]  # R^T
        jacobi_pinv_solve(Rh, 6, V, rcond, W6, C6, z, w)
        apply_q(H, tau, m, w, dy)
        return False

    G, Wg, cg, rhs_g, out_g, norms_g = wsg
    p = 6 + n
    for i in range(p):
        for k in range(p):
            G[i, k] = 0.0
    for i in range(6):
        for k in range(6):
            G[i, k] = R[k, i]
        for j in range(n):
            G[i, 6 + j] = J[i, m + j]
        rhs_g[i] = V[i]
    for j in range(n):
        G[6 + j, 6 + j] = 1.0
        rhs_g[6 + j] = d[j]
    jacobi_pinv_solve(G, p, rhs_g, rcond, Wg, cg, norms_g, out_g)
    for i in range(6):
        w[i] = out_g[i]
    apply_q(H, tau, m, w, dy)
    for j in range(n):
        dl[j] = out_g[6 + j]
    return False
