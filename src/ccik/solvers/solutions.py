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

import numpy as np

from ccik.solvers.bending import bending_vectors
from ccik.solvers.engine import Engine
from ccik.solvers.redundancy import Secondary, resolve_batch
from ccik.solvers.result import IKResult

SAME_SOLUTION = 1e-6
"""Answers whose bending vectors differ by less than this [rad] (and lengths by less
than this x the segment length) are one solution."""


def distinct_solutions(engine: Engine, secondary: Secondary | None, TD: np.ndarray,
                       seeds: int, seed: int) -> tuple[IKResult, ...]:
    """Distinct solutions of the target ``TD`` (4, 4) with ``engine`` (pursuing
    ``secondary``) from the straight start and ``seeds - 1`` random starts drawn from
    ``seed``, least bending first; empty if no start succeeded."""
    rob = engine.robot
    n = rob.n_segments
    rng = np.random.default_rng(seed)
    kappa0 = rng.uniform(0.0, np.pi / 2, (seeds, n)) / rob.lengths
    phi0 = rng.uniform(-np.pi, np.pi, (seeds, n))
    kappa0[0] = phi0[0] = 0.0
    targets = np.repeat(TD[None], seeds, axis=0)
    batch = engine.solve_batch(targets, kappa0, phi0, history=False, threads=None)
    if secondary is not None:
        batch = resolve_batch(engine, secondary, batch, targets)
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
