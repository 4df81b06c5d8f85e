"""Solving a small symmetric positive definite system in place (the damped normal
equations of lm's polish and of the several-target solve)."""

import math

from numba import njit


@njit(cache=True)
def cholesky_solve(A, b, out, m):
    """Solve ``A out = b`` for symmetric ``A`` (m, m) by Cholesky in place; False if
    ``A`` is not positive definite."""
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        A[j, j] = math.sqrt(s)
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / A[j, j]
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * out[k]
        out[i] = s / A[i, i]
    for i in range(m - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, m):
            s -= A[k, i] * out[k]
        out[i] = s / A[i, i]
    return True
