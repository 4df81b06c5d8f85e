"""Compiled numba kernels: the one implementation of ccik's mathematics.

Every function here is ``numba.njit(cache=True)`` and works on small
float64 arrays passed in by the caller (no allocation in hot loops).
The NumPy-facing public API (``ccik.se3``, ``ccik.Robot``, ``ccik.solve``)
validates inputs and then calls these kernels; there is no second
implementation to keep in step.

Folders, bottom up (each imports only those before it):

- ``linalg/``: Householder QR, the one-sided Jacobi SVD, the damped least-squares step;
- ``geometry/``: SO(3)/SE(3) series and maps, the CC segment, the chain's frames and
  Jacobian, the canonical form, the rigidity check;
- ``solve/``: one IK solve: the loop (``loop.py``), the methods' steps, lm's rule and
  a map of its parts (``lm.py``), tasks, convergence, limits, restarts, lm's polish,
  the settings layout and the workspace;
- ``drivers/``: entries for Python: the IK solver for one target or a batch through flat
  buffers, and batched FK/Jacobian and SE(3), each serial and nogil over a range of
  items (batches run them in chunks on ccik's thread pool, :mod:`ccik._threads`).

``pointers.py`` (views without reference counts) and ``cache_guard.py`` (stale disk
cache) serve them all.
"""

from __future__ import annotations

from pathlib import Path

from ccik._kernels import pointers
from ccik._kernels.cache_guard import drop_stale
from ccik._kernels.drivers import kinematics_batch, se3_batch, solve_flat
from ccik._kernels.geometry import canonical, chain, rigid_check, se3, segment, series
from ccik._kernels.linalg import damped, householder, jacobi_svd
from ccik._kernels.solve import (
    convergence,
    counter_rng,
    limits,
    lm,
    loop,
    methods,
    params,
    polish,
    restarts,
    steps,
    tasks,
    workspace,
)

KERNEL_MODULES = [canonical, chain, convergence, counter_rng, damped, householder, jacobi_svd,
                  kinematics_batch, limits, lm, loop, methods, params, pointers, polish, restarts,
                  rigid_check, se3, se3_batch, segment, series, solve_flat,
                  steps, tasks, workspace]

drop_stale(Path(__file__).parent, KERNEL_MODULES)
