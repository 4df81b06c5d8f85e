"""Runs from starts perturbed at rounding level: is one run's outcome that of the starts
around it?

The paper's validation case is chaotic at rounding level: vvl from the straight start
with lengths L/3 at beta 0.5 converges in 86 iterations, and from starts that differ
from it by one part in 10^12 mostly does not. A claim about it is therefore judged on
:data:`RUNS` runs from perturbed starts, not on the one run.

The perturbation is relative: every number of the start is multiplied by
``1 + SIZE * z`` with ``z`` standard normal (seeded, so the runs are the same on every
machine and in every study). The zeros of the straight start stay exact zeros, which
keeps the paper's rest configuration exactly straight with equal planes; vvl's virtual
start lengths (``vvl.length_ratio * L``, which ``ccik.solve`` sets from the option) all
take one common factor. The jacobian's straight start, whose lengths are fixed at L,
has no number to perturb.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

import ccik

RUNS = 64
"""Perturbed runs behind a verdict: a share's 95% interval is then at most 25 points
wide."""
SIZE = 1e-12
"""Relative size of the perturbation (about 4,500 units in the last place)."""
SEED = 20251214
"""Seed of the perturbations."""


def perturbed_runs(robot: ccik.Robot, target: NDArray[np.float64], method: str,
                   options: ccik.SolveOptions, kappa0: NDArray[np.float64] | None = None,
                   phi0: NDArray[np.float64] | None = None, runs: int = RUNS,
                   history: bool = False) -> tuple[ccik.IKResult, ...]:
    """``runs`` solves of ``target`` by ``method`` from the start (``kappa0``, ``phi0``;
    None: straight) and vvl's start lengths, each number times ``1 + SIZE * z``
    (``history``: with their traces, whose first rows are the starts)."""
    n = robot.n_segments
    kappa = np.zeros(n) if kappa0 is None else np.asarray(kappa0, dtype=float)
    phi = np.zeros(n) if phi0 is None else np.asarray(phi0, dtype=float)
    ratio = options.vvl.length_ratio
    rng = np.random.default_rng(SEED)
    out = []
    for _ in range(runs):
        z = SIZE * rng.standard_normal(2 * n + 1)
        moved = options.replace(vvl=dataclasses.replace(options.vvl,
                                                         length_ratio=ratio * (1.0 + z[2 * n])))
        out.append(ccik.solve(robot, target, method, moved, kappa0=kappa * (1.0 + z[:n]),
                              phi0=phi * (1.0 + z[n:2 * n]), history=history))
    return tuple(out)
