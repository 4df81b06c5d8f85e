"""Batch drivers of the SE(3) kernels for :mod:`ccik.se3` (inputs flattened to N rows).

Each driver is serial and ``nogil``, and processes the rows ``range(start, stop, step)``
(:func:`ccik._threads.run_batch` chunks a batch over ccik's thread pool).
"""

import numpy as np
from numba import njit

from ccik._kernels.geometry.se3 import (
    ad_matrix,
    adjoint_matrix,
    dexp_matrix,
    error_twist,
    se3_exp,
    se3_log,
)


@njit(cache=True, nogil=True)
def exp_batch(xi, out, start, stop, step):
    """``out[t] = exp(hat(xi[t]))`` as 4x4, xi (N, 6), out (N, 4, 4)."""
    for t in range(start, stop, step):
        T = out[t]
        se3_exp(xi[t], T[:3, :3], T[:3, 3])
        T[3, 0] = 0.0
        T[3, 1] = 0.0
        T[3, 2] = 0.0
        T[3, 3] = 1.0


@njit(cache=True, nogil=True)
def log_batch(T, out, start, stop, step):
    """``out[t] = vee(log(T[t]))``, T (N, 4, 4), out (N, 6)."""
    for t in range(start, stop, step):
        R = np.ascontiguousarray(T[t, :3, :3])
        p = np.ascontiguousarray(T[t, :3, 3])
        se3_log(R, p, out[t])


@njit(cache=True, nogil=True)
def adjoint_batch(T, out, start, stop, step):
    """``out[t] = Ad(T[t])`` (6, 6)."""
    for t in range(start, stop, step):
        R = np.ascontiguousarray(T[t, :3, :3])
        p = np.ascontiguousarray(T[t, :3, 3])
        adjoint_matrix(R, p, out[t])


@njit(cache=True, nogil=True)
def ad_batch(xi, out, start, stop, step):
    """``out[t] = ad(xi[t])`` (6, 6)."""
    for t in range(start, stop, step):
        ad_matrix(xi[t], out[t])


@njit(cache=True, nogil=True)
def dexp_batch(xi, out, start, stop, step):
    """``out[t] = dexp(xi[t])``, the SE(3) left Jacobian (6, 6)."""
    for t in range(start, stop, step):
        ad = np.empty((6, 6))
        ad_k = np.empty((6, 6))
        tmp = np.empty((6, 6))
        dexp_matrix(xi[t], ad, ad_k, tmp, out[t])


@njit(cache=True, nogil=True)
def pose_error_batch(TD, Te, out, start, stop, step):
    """``out[t] = |log(TD[t] Te[t]^-1)|`` (the paper's e_V), TD, Te (N, 4, 4)."""
    for t in range(start, stop, step):
        RD = np.ascontiguousarray(TD[t, :3, :3])
        pD = np.ascontiguousarray(TD[t, :3, 3])
        Re = np.ascontiguousarray(Te[t, :3, :3])
        pe = np.ascontiguousarray(Te[t, :3, 3])
        M = np.empty((3, 3))
        xi = np.empty(6)
        error_twist(RD, pD, Re, pe, M, xi)
        acc = 0.0
        for k in range(6):
            acc += xi[k] * xi[k]
        out[t] = np.sqrt(acc)
