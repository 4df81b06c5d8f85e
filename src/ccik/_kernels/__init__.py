"""Compiled numba kernels: the one implementation of ccik's mathematics.

Every function here is ``numba.njit(cache=True)`` and works on small
float64 arrays passed in by the caller (no allocation in hot loops).
The NumPy-facing public API (``ccik.se3``, ``ccik.Robot``, ``ccik.solve``)
validates inputs and then calls these kernels; there is no second
implementation to keep in step.
"""

from __future__ import annotations

from pathlib import Path

from ccik._kernels import (
    canonical,
    chain,
    convergence,
    counter_rng,
    householder,
    jacobi_svd,
    kinematics_batch,
    limits,
    methods,
    params,
    pointers,
    polish,
    restarts,
    rigid_check,
    se3,
    se3_batch,
    segment,
    series,
    solve_batch,
    solve_flat,
    solver,
    steps,
    tasks,
    workspace,
)
from ccik._kernels.cache_guard import drop_stale

KERNEL_MODULES = [canonical, chain, convergence, counter_rng, householder, jacobi_svd,
                  kinematics_batch, limits, methods, params, pointers, polish, restarts,
                  rigid_check, se3, se3_batch, segment, series, solve_batch, solve_flat,
                  solver, steps, tasks, workspace]

drop_stale(Path(__file__).parent, KERNEL_MODULES)
