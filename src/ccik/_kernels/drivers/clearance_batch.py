"""Batch driver of the clearance queries (:mod:`ccik._kernels.geometry.clearance`).

Configurations arrive as ``x`` (N, 3n) rows; the driver is serial and ``nogil`` over
``range(start, stop, step)``, run in chunks by :func:`ccik._threads.run_batch`.
"""

import math

import numpy as np
from numba import njit

from ccik._kernels.geometry.chain import chain_frames, frames_workspace
from ccik._kernels.geometry.clearance import (
    KIND,
    MESH,
    TRIANGLE,
    arc_obstacle,
    arc_world,
    mesh_depth,
    segment_frame,
)


@njit(cache=True, nogil=True)
def clearance_batch(x, n, radius, obstacles, tol, depth_tol, distance, segment, arc_length,
                    point, start, stop, step):
    """For each configuration and each obstacle row (M, N_OBSTACLE): the signed distance
    from the body (the tube of ``radius`` (n,) around every arc) into ``distance``
    (N, M), the segment and arc length of the closest backbone point into ``segment``,
    ``arc_length`` (N, M) and that point into ``point`` (N, M, 3). A tie goes to the
    segment nearer the base. A mesh's value is at its header's row (its triangles' rows
    are left at inf); where the backbone touches or enters a closed mesh it is minus how
    deep it goes (:func:`ccik._kernels.geometry.clearance.mesh_depth`, to ``depth_tol``)."""
    M = obstacles.shape[0]
    frame = np.empty((4, 3))
    for t in range(start, stop, step):
        Rs, ps, cache, Rseg, pseg = frames_workspace(n)
        chain_frames(x[t], n, Rs, ps, cache, Rseg, pseg)
        for j in range(M):
            distance[t, j] = math.inf
        for k in range(n):
            kappa = x[t, k]
            length = x[t, 2 * n + k]
            segment_frame(Rs[k], ps[k], x[t, n + k], frame)
            for j in range(M):
                kind = obstacles[j, KIND]
                if kind == TRIANGLE:
                    continue
                d, s = arc_obstacle(obstacles, j, frame, kappa, length, tol)
                if kind == MESH and d <= tol:
                    depth, s_deep = mesh_depth(obstacles, j, frame, kappa, length, depth_tol)
                    if depth > 0.0:
                        d, s = -depth, s_deep
                d -= radius[k]
                if d < distance[t, j]:
                    distance[t, j] = d
                    segment[t, j] = k
                    arc_length[t, j] = s
                    arc_world(frame, kappa, s, point[t, j])
