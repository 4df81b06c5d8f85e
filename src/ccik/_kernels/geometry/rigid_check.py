"""Deviation of 4x4 matrices from rigid transforms, for input validation."""

import math

from numba import njit


@njit(cache=True)
def rigid_deviation(T, out):
    """Per matrix: ``out[t] = [non-finite, |last row - e4|, |R^T R - I|, |det R - 1|]`` (max norms).

    ``T`` (N, 4, 4), ``out`` (N, 4). A non-finite matrix gets ``out[t, 0] = 1``
    and NaN deviations.
    """
    for t in range(T.shape[0]):
        M = T[t]
        finite = True
        for i in range(4):
            for j in range(4):
                if not math.isfinite(M[i, j]):
                    finite = False
        if not finite:
            out[t, 0] = 1.0
            out[t, 1] = math.nan
            out[t, 2] = math.nan
            out[t, 3] = math.nan
            continue
        out[t, 0] = 0.0
        row = max(abs(M[3, 0]), abs(M[3, 1]), abs(M[3, 2]), abs(M[3, 3] - 1.0))
        orth = 0.0
        for i in range(3):
            for j in range(3):
                acc = M[0, i] * M[0, j] + M[1, i] * M[1, j] + M[2, i] * M[2, j]
                if i == j:
                    acc -= 1.0
                orth = max(orth, abs(acc))
        det = (M[0, 0] * (M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1])
               - M[0, 1] * (M[1, 0] * M[2, 2] - M[1, 2] * M[2, 0])
               + M[0, 2] * (M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]))
        out[t, 1] = row
        out[t, 2] = orth
        out[t, 3] = abs(det - 1.0)
