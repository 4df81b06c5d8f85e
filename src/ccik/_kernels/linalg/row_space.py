"""The component of a vector in the null space of a small wide matrix (<= 6 rows).

Redundancy resolution (:mod:`ccik._kernels.solve.nullspace`) steps along ``(I - J^+ J) g``:
``g`` less its projection onto the row space of ``J``. The row space's orthonormal basis
comes from a QR of ``J^T`` by modified Gram-Schmidt with a second orthogonalisation
pass ("twice is enough": the basis is orthonormal to rounding whatever the conditioning);
a row whose remainder after both passes is at most :data:`RANK_CUT` times the largest
row norm depends on the rows before it and is dropped (the position task's three zero
rows, the pointing task's rank-2 rotation rows), so the rank is the numerical one.
"""

import math

from numba import njit

RANK_CUT = 1e-9
"""A row whose remainder is at most this fraction of the largest row norm counts as
dependent."""


@njit(cache=True)
def null_space_component(A, rows, m, g, out, Q):
    """``out = g - Q_r Q_r^T g`` (m,) for an orthonormal basis ``Q_r`` of the row space
    of ``A[:rows, :m]``, built in ``Q`` (>= rows, >= m); returns the rank r (m: no null
    space, ``out`` is then about 0)."""
    scale = 0.0
    for i in range(rows):
        acc = 0.0
        for j in range(m):
            acc += A[i, j] * A[i, j]
        scale = max(scale, acc)
    cut = RANK_CUT * math.sqrt(scale)
    rank = 0
    for i in range(rows):
        for j in range(m):
            Q[rank, j] = A[i, j]
        for _ in range(2):
            for k in range(rank):
                dot = 0.0
                for j in range(m):
                    dot += Q[k, j] * Q[rank, j]
                for j in range(m):
                    Q[rank, j] -= dot * Q[k, j]
        acc = 0.0
        for j in range(m):
            acc += Q[rank, j] * Q[rank, j]
        norm = math.sqrt(acc)
        if norm > cut and norm > 0.0:
            inv = 1.0 / norm
            for j in range(m):
                Q[rank, j] *= inv
            rank += 1
            if rank == m:
                break
    for j in range(m):
        out[j] = g[j]
    for k in range(rank):
        dot = 0.0
        for j in range(m):
            dot += Q[k, j] * g[j]
        for j in range(m):
            out[j] -= dot * Q[k, j]
    return rank
