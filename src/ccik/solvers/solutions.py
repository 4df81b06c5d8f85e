"""Several solutions of one target: :func:`solve_all`.

A redundant robot reaches most targets in many ways, and even a non-redundant one in
several (micsolver returns several per pose). :func:`solve_all` solves the target from
the straight start and ``seeds - 1`` random starts (bending angles uniform in
[0, pi / 2] per segment, planes uniform, from ``seed``), keeps the successful answers,
merges those whose bending vectors ``w_i = kappa_i l_i (cos phi_i, sin phi_i)`` (and
lengths) agree to :data:`SAME_SOLUTION` (so the two descriptions of an arc, and any plane
of a straight segment, are one solution) and orders them by the sum of squared bending
angles, least first.

Where the task leaves the robot redundant (more unknowns than the task's equations: a
position for n >= 2, a pose for n >= 4) the solutions form a continuum, and every seed
finds its own point of it: the result is then a sample of that set (up to ``seeds``
answers), not a list of isolated solutions. Use a secondary objective
(:mod:`ccik.solvers.redundancy`) to pick one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ccik._validation import int_option
from ccik.robot import Robot
from ccik.solvers.options import SolveOptions, Task
from ccik.solvers.result import IKResult
from ccik.solvers.tracking import bending_vectors

if TYPE_CHECKING:
    from ccik.solvers.solver import Solver

SAME_SOLUTION = 1e-6
"""Answers whose bending vectors differ by less than this [rad] (and lengths by less
than this x the segment length) are one solution."""


def solve_all(robot: Robot | Solver, target: ArrayLike, seeds: int = 64, seed: int = 0, *,
              method: str = "auto", options: SolveOptions | None = None,
              task: Task | None = None) -> tuple[IKResult, ...]:
    """Distinct solutions of ``target`` for ``robot`` (or a :class:`ccik.Solver`),
    least bending first; empty if no start succeeded. ``method``, ``options`` and
    ``task`` as in :func:`ccik.solve` (for a robot)."""
    from ccik.solvers.solver import Solver

    solver = robot if isinstance(robot, Solver) else Solver(robot, method, options, task=task)
    seeds = int_option(seeds, "seeds", low=1)
    seed = int_option(seed, "seed", low=0)
    rob = solver.robot
    n = rob.n_segments
    TD = solver._one_target(target)
    rng = np.random.default_rng(seed)
    kappa0 = rng.uniform(0.0, np.pi / 2, (seeds, n)) / rob.lengths
    phi0 = rng.uniform(-np.pi, np.pi, (seeds, n))
    kappa0[0] = phi0[0] = 0.0
    batch = solver.solve_batch(np.repeat(TD[None], seeds, axis=0), kappa0, phi0)
    w = bending_vectors(batch.kappa, batch.phi, batch.lengths)
    order = np.argsort((w ** 2).sum(axis=(1, 2)), kind="stable")
    kept: list[int] = []
    for i in order:
        if not batch.success[i]:
            continue
        if any(np.abs(w[i] - w[j]).max() < SAME_SOLUTION
               and np.abs(batch.lengths[i] - batch.lengths[j]).max()
               < SAME_SOLUTION * rob.lengths.max() for j in kept):
            continue
        kept.append(int(i))
    return tuple(batch[i] for i in kept)
