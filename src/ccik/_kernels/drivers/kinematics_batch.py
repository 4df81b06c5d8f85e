"""Batch drivers of the chain kernels for the NumPy-facing API.

Configurations arrive as ``x`` (N, 3n) = [kappa, phi, lengths] rows. Each driver is
serial and ``nogil``, and processes the configurations ``range(start, stop, step)``:
:func:`ccik._threads.run_batch` runs a batch over chunks on ccik's thread pool (a small
batch on the calling thread).
"""

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames, chain_jacobian, frames_workspace
from ccik._kernels.geometry.segment import segment_exp


@njit(cache=True, nogil=True)
def frames_batch(x, n, out, start, stop, step):
    """Write the frames T_1..T_n of each configuration into ``out`` (N, n, 4, 4)."""
    for t in range(start, stop, step):
        Rs, ps, cache, Rseg, pseg = frames_workspace(n)
        chain_frames(x[t], n, Rs, ps, cache, Rseg, pseg)
        for k in range(n):
            T = out[t, k]
            for i in range(3):
                for j in range(3):
                    T[i, j] = Rs[k + 1, i, j]
                T[i, 3] = ps[k + 1, i]
                T[3, i] = 0.0
            T[3, 3] = 1.0


@njit(cache=True, nogil=True)
def jacobian_batch(x, n, n_cols, out, start, stop, step):
    """Write the spatial Jacobian (6, n_cols) of each configuration into ``out``."""
    for t in range(start, stop, step):
        Rs, ps, cache, Rseg, pseg = frames_workspace(n)
        local = np.empty((3, 6))
        glob = np.empty(6)
        chain_frames(x[t], n, Rs, ps, cache, Rseg, pseg)
        chain_jacobian(x[t], n, Rs, ps, cache, n_cols, out[t], local, glob)


@njit(cache=True, nogil=True)
def backbone_batch(x, n, n_points, out, start, stop, step):
    """Write ``n_points`` points along each arc into ``out`` (N, n, n_points, 3).

    Point j of segment k is at arc length ``j / (n_points - 1) * l_k`` from the
    segment's base, in the base (world) frame of the robot.
    """
    for t in range(start, stop, step):
        Rs, ps, cache, Rseg, pseg = frames_workspace(n)
        chain_frames(x[t], n, Rs, ps, cache, Rseg, pseg)
        for k in range(n):
            kappa = x[t, k]
            phi = x[t, n + k]
            length = x[t, 2 * n + k]
            for j in range(n_points):
                s = length * j / (n_points - 1)
                segment_exp(kappa, phi, s, Rseg, pseg, cache[k])
                for i in range(3):
                    out[t, k, j, i] = ps[k, i] + (Rs[k, i, 0] * pseg[0]
                                                  + Rs[k, i, 1] * pseg[1]
                                                  + Rs[k, i, 2] * pseg[2])
