"""Thin SVD of the small 6 x m Jacobian by one-sided (Hestenes) Jacobi.

One-sided Jacobi is SVD-quality: it orthogonalises the rows of a matrix by
plane rotations, so singular values come out with high relative accuracy
and an exactly zero singular value stays at rounding level (a pseudo-inverse
through ``J J^T`` would square the condition number instead).

Two entry points:

* :func:`jacobi_pinv_solve`: ``M^+ b`` for a small square M (the triangular
  factor of the Jacobian, or the reduced augmented VVL matrix), carrying
  ``b`` through the rotations instead of accumulating them.
* :func:`thin_svd`: the full thin SVD of a p x m matrix, used for robots of
  one or two segments, whose 6 x 2n Jacobian has more rows than columns.
  With m >= p it rotates the p rows (``W = Q A``, left vectors ``Q_k``,
  right vectors ``W_k / s_k``); with m < p it rotates the m rows of ``A^T``
  (``W = Q A^T``, left vectors ``W_k / s_k``, right vectors ``Q_k``), so
  that no row is forced to vanish. Output in canonical form: ``Ut`` (r, p)
  unit left vectors as rows, ``s`` (r,), ``Vt`` (r, m), r = min(p, m),
  unsorted.
"""

import math

from numba import njit

EPS = 2.220446049250313e-16
MAX_SWEEPS = 40
# Rows whose squared norm is below TINY_REL times the squared Frobenius norm
# are left alone: they are below any pseudo-inverse cutoff >= 1e-17.
TINY_REL = 1e-36


@njit(cache=True)
def orthogonalize_rows(W, Q, n_rows, n_cols, n_q, norms):
    """Rotate rows of ``W`` (n_rows, n_cols) until mutually orthogonal.

    The same rotations are applied to the rows of ``Q`` (n_rows, n_q).
    ``norms`` (n_rows,) is scratch. Returns the number of sweeps used.
    """
    total = 0.0
    for i in range(n_rows):
        for k in range(n_cols):
            total += W[i, k] * W[i, k]
    tiny = TINY_REL * total
    tol = n_cols * EPS
    tol2 = tol * tol
    sweeps = 0
    for sweep in range(MAX_SWEEPS):
        sweeps = sweep + 1
        for i in range(n_rows):
            acc = 0.0
            for k in range(n_cols):
                acc += W[i, k] * W[i, k]
            norms[i] = acc
        rotated = False
        for i in range(n_rows - 1):
            for j in range(i + 1, n_rows):
                a = norms[i]
                b = norms[j]
                if a <= tiny or b <= tiny:
                    continue
                g = 0.0
                for k in range(n_cols):
                    g += W[i, k] * W[j, k]
                if g * g <= tol2 * a * b:
                    continue
                rotated = True
                zeta = (b - a) / (2.0 * g)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for k in range(n_cols):
                    wi = W[i, k]
                    wj = W[j, k]
                    W[i, k] = c * wi - s * wj
                    W[j, k] = s * wi + c * wj
                for k in range(n_q):
                    qi = Q[i, k]
                    qj = Q[j, k]
                    Q[i, k] = c * qi - s * qj
                    Q[j, k] = s * qi + c * qj
                norms[i] = a - t * g
                norms[j] = b + t * g
        if not rotated:
            break
    return sweeps


@njit(cache=True)
def set_identity(Q, size):
    """Reset ``Q[:size, :size]`` to the identity (cold start)."""
    for i in range(size):
        for k in range(size):
            Q[i, k] = 1.0 if i == k else 0.0


@njit(cache=True)
def thin_svd(A, p, m, Q, W, norms, Ut, s, Vt):
    """Thin SVD of ``A`` (p, m) into ``Ut`` (r, p), ``s`` (r,), ``Vt`` (r, m).

    ``Q`` must hold the identity (see :func:`set_identity`) and receives the
    accumulated rotation: (p, p) if m >= p, else (m, m). ``W`` is scratch,
    (p, m) if m >= p, else (m, p); ``norms`` scratch of length >= r.
    Returns r = min(p, m).
    """
    if m >= p:
        for i in range(p):
            for k in range(m):
                acc = 0.0
                for q in range(p):
                    acc += Q[i, q] * A[q, k]
                W[i, k] = acc
        orthogonalize_rows(W, Q, p, m, p, norms)
        for i in range(p):
            acc = 0.0
            for k in range(m):
                acc += W[i, k] * W[i, k]
            sk = math.sqrt(acc)
            s[i] = sk
            inv = 1.0 / sk if sk > 0.0 else 0.0
            for k in range(m):
                Vt[i, k] = W[i, k] * inv
            for k in range(p):
                Ut[i, k] = Q[i, k]
        return p
    for i in range(m):
        for k in range(p):
            acc = 0.0
            for q in range(m):
                acc += Q[i, q] * A[k, q]
            W[i, k] = acc
    orthogonalize_rows(W, Q, m, p, m, norms)
    for i in range(m):
        acc = 0.0
        for k in range(p):
            acc += W[i, k] * W[i, k]
        sk = math.sqrt(acc)
        s[i] = sk
        inv = 1.0 / sk if sk > 0.0 else 0.0
        for k in range(p):
            Ut[i, k] = W[i, k] * inv
        for k in range(m):
            Vt[i, k] = Q[i, k]
    return m


@njit(cache=True)
def jacobi_rows_with_rhs(M, p, rhs, W, c, norms):
    """Orthogonalise the rows of ``W = G M`` (M square, p x p), carrying ``c = G rhs``.

    The rotations G are applied to ``c`` (p, 1) instead of being accumulated.
    On return ``norms[k] = |W_k|^2`` (the squared singular values of M) and
    ``M^+ rhs = sum_{s_k > cut} W_k c_k / s_k^2`` (:func:`truncated_solve`).
    """
    for i in range(p):
        c[i, 0] = rhs[i]
        for k in range(p):
            W[i, k] = M[i, k]
    orthogonalize_rows(W, c, p, p, 1, norms)
    for i in range(p):
        acc = 0.0
        for k in range(p):
            acc += W[i, k] * W[i, k]
        norms[i] = acc


@njit(cache=True)
def truncated_solve(W, c, norms, p, cut, out):
    """``out = sum_{s_k > cut} W_k c_k / s_k^2`` after :func:`jacobi_rows_with_rhs`."""
    cut2 = cut * cut
    for k in range(p):
        out[k] = 0.0
    for i in range(p):
        if norms[i] > cut2:
            f = c[i, 0] / norms[i]
            for k in range(p):
                out[k] += f * W[i, k]


@njit(cache=True)
def jacobi_pinv_solve(M, p, rhs, rcond, W, c, norms, out):
    """``out = M^+ rhs`` for a square ``M`` (p, p), with NumPy's rank rule.

    ``W`` (p, p), ``c`` (p, 1), ``norms`` (p,) are scratch.
    """
    jacobi_rows_with_rhs(M, p, rhs, W, c, norms)
    smax2 = 0.0
    for i in range(p):
        smax2 = max(smax2, norms[i])
    truncated_solve(W, c, norms, p, rcond * math.sqrt(smax2), out)
