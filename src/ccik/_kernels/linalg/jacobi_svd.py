"""Thin SVD of the small 6 x m Jacobian by one-sided (Hestenes) Jacobi.

One-sided Jacobi is SVD-quality: it orthogonalises the rows of a matrix by
plane rotations, so singular values come out with high relative accuracy
and an exactly zero singular value stays at rounding level (a pseudo-inverse
through ``J J^T`` would square the condition number instead).

Two entry points:

* :func:`factor_rows` and :func:`transpose_pinv_apply`: ``(U^T)^+ b`` for a
  small square upper-triangular U (the R of a QR of the Jacobian, or the
  reduced augmented VVL matrix), from the row-orthogonalised U.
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

import numpy as np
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

    Each sweep visits every pair once in tournament (round-robin) order:
    the pairs of a round are disjoint, so their rotations are independent
    and the processor overlaps their square roots and divisions.
    """
    total = 0.0
    for i in range(n_rows):
        for k in range(n_cols):
            total += W[i, k] * W[i, k]
    tiny = TINY_REL * total
    tol = n_cols * EPS
    tol2 = tol * tol
    slots = n_rows + (n_rows % 2)  # an odd count gets a "bye" slot
    half = slots // 2
    last = slots - 1
    pair_i = np.empty(half, np.int64)
    pair_j = np.empty(half, np.int64)
    cs = np.empty(half)
    sn = np.empty(half)
    shift = np.empty(half)
    active = np.empty(half, np.bool_)
    sweeps = 0
    for sweep in range(MAX_SWEEPS):
        sweeps = sweep + 1
        for i in range(n_rows):
            acc = 0.0
            for k in range(n_cols):
                acc += W[i, k] * W[i, k]
            norms[i] = acc
        rotated = False
        for r in range(last):
            pair_i[0] = last
            pair_j[0] = r
            for k in range(1, half):
                pair_i[k] = (r + k) % last
                pair_j[k] = (r - k + last) % last
            for q in range(half):
                i = pair_i[q]
                j = pair_j[q]
                active[q] = False
                if i >= n_rows or j >= n_rows:
                    continue
                a = norms[i]
                b = norms[j]
                if a <= tiny or b <= tiny:
                    continue
                g = 0.0
                for k in range(n_cols):
                    g += W[i, k] * W[j, k]
                if g * g <= tol2 * a * b:
                    continue
                zeta = (b - a) / (2.0 * g)
                t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                cs[q] = c
                sn[q] = c * t
                shift[q] = t * g
                active[q] = True
            for q in range(half):
                if not active[q]:
                    continue
                rotated = True
                i = pair_i[q]
                j = pair_j[q]
                c = cs[q]
                s = sn[q]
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
                norms[i] -= shift[q]
                norms[j] += shift[q]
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
def factor_rows(U, p, W, G, norms):
    """One-sided Jacobi of the square ``U`` (p, p): ``W = G U`` with orthogonal rows.

    ``G`` (p, p) receives the accumulated rotation; on return ``norms[k]`` is
    ``|W_k|^2``, the squared singular values of U. Triangular matrices (the R
    of a QR) are already close to row-orthogonal, so few sweeps are needed.
    """
    for i in range(p):
        for k in range(p):
            W[i, k] = U[i, k]
            G[i, k] = 1.0 if i == k else 0.0
    orthogonalize_rows(W, G, p, p, p, norms)
    for i in range(p):
        acc = 0.0
        for k in range(p):
            acc += W[i, k] * W[i, k]
        norms[i] = acc


@njit(cache=True)
def transpose_pinv_apply(W, G, norms, p, rhs, cut, c, out):
    """``out = (U^T)^+ rhs`` after :func:`factor_rows`, singular values ``<= cut`` as 0.

    ``U^T = W^T G`` with W's rows orthogonal, so ``(U^T)^+ = G^T D^+ W``,
    ``D = diag(|W_k|^2)``. ``c`` (p,) is scratch.
    """
    cut2 = cut * cut
    for k in range(p):
        if norms[k] > cut2:
            acc = 0.0
            for i in range(p):
                acc += W[k, i] * rhs[i]
            c[k] = acc / norms[k]
        else:
            c[k] = 0.0
    for i in range(p):
        acc = 0.0
        for k in range(p):
            acc += G[k, i] * c[k]
        out[i] = acc


@njit(cache=True)
def largest_singular_value(norms, p):
    """``max_k sqrt(norms[k])``."""
    smax2 = 0.0
    for k in range(p):
        smax2 = max(smax2, norms[k])
    return math.sqrt(smax2)
