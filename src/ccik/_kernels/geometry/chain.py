"""Kinematics of the chain of n segments: frames, forward kinematics and the
spatial Jacobian ``J_new = [J_kappa J_phi J_l]``.

A configuration is ``x = [kappa_1..kappa_n, phi_1..phi_n, l_1..l_n]``.
Frames are ``T_0 = I`` and ``T_i = T_{i-1} exp(V_i)``; ``T_n`` is the end
effector. Column ``a`` of segment i of the spatial Jacobian is
``Ad(T_{i-1}) dexp(V_i) dV_i/da`` (see :mod:`ccik._kernels.geometry.segment`).
"""

import numpy as np
from numba import njit

from ccik._kernels.geometry.se3 import adjoint_apply
from ccik._kernels.geometry.segment import N_CACHE, segment_columns, segment_exp


@njit(cache=True)
def frames_workspace(n):
    """Scratch of :func:`chain_frames`: ``(Rs (n+1, 3, 3), ps (n+1, 3), cache (n, 5),
    Rseg (3, 3), pseg (3,))``."""
    return (np.empty((n + 1, 3, 3)), np.empty((n + 1, 3)), np.empty((n, N_CACHE)),
            np.empty((3, 3)), np.empty(3))


@njit(cache=True)
def chain_frames(x, n, Rs, ps, cache, Rseg, pseg):
    """Fill the frames ``Rs`` (n+1, 3, 3), ``ps`` (n+1, 3) of configuration ``x``.

    ``cache`` (n, 5) receives the per-segment coefficients used by
    :func:`chain_jacobian`; ``Rseg`` (3, 3), ``pseg`` (3,) are scratch.
    """
    for i in range(3):
        for j in range(3):
            Rs[0, i, j] = 1.0 if i == j else 0.0
        ps[0, i] = 0.0
    for k in range(n):
        segment_exp(x[k], x[n + k], x[2 * n + k], Rseg, pseg, cache[k])
        for i in range(3):
            r0 = Rs[k, i, 0]
            r1 = Rs[k, i, 1]
            r2 = Rs[k, i, 2]
            for j in range(3):
                Rs[k + 1, i, j] = r0 * Rseg[0, j] + r1 * Rseg[1, j] + r2 * Rseg[2, j]
            ps[k + 1, i] = ps[k, i] + r0 * pseg[0] + r1 * pseg[1] + r2 * pseg[2]


@njit(cache=True)
def chain_jacobian(x, n, Rs, ps, cache, n_cols, J, local, glob):
    """Fill ``J`` (6, >= n_cols) with the spatial Jacobian at ``x``.

    ``n_cols`` is 2n (kappa, phi) or 3n (with the virtual-length columns).
    Frames and cache must come from :func:`chain_frames` at the same ``x``.
    ``local`` (3, 6) and ``glob`` (6,) are scratch.
    """
    for k in range(n):
        segment_columns(x[k], x[2 * n + k], cache[k], local[0], local[1], local[2])
        for q in range(n_cols // n):
            adjoint_apply(Rs[k], ps[k], local[q], glob)
            col = q * n + k
            for r in range(6):
                J[r, col] = glob[r]
