"""The paper's validation case (4 segments): the runs of Fig. "mechanism" and a beta sweep."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import ccik
from ccik import paper_case
from ccik.cli.demo import OPPOSITE_KAPPA0, OPPOSITE_PHI0
from ccik.solvers.options import PAPER_CONVENTIONS

BETAS = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
"""Step factors of the sensitivity table (the paper does not give its beta)."""


@dataclass(frozen=True)
class CaseRun:
    """One traced run of the validation case."""

    label: str
    method: str
    result: ccik.IKResult


def mechanism_runs(beta: float = 0.5) -> list[CaseRun]:
    """The runs of the mechanism figure: jacobian from the straight start, jacobian
    from the start bending away from the target, and vvl from the straight start."""
    robot, target = paper_case.robot(), paper_case.target()
    return [
        CaseRun("jacobian, straight start", "jacobian",
                ccik.solve(robot, target, "jacobian", beta=beta, history=True,
                           **PAPER_CONVENTIONS)),
        CaseRun("jacobian, start bending away", "jacobian",
                ccik.solve(robot, target, "jacobian", kappa0=OPPOSITE_KAPPA0,
                           phi0=OPPOSITE_PHI0, beta=beta, history=True, **PAPER_CONVENTIONS)),
        CaseRun("vvl, straight start, lengths L/3", "vvl",
                ccik.solve(robot, target, "vvl", beta=beta, history=True,
                           **PAPER_CONVENTIONS)),
    ]


def beta_sweep(methods: tuple[str, ...], betas: tuple[float, ...] = BETAS,
               ) -> dict[tuple[str, float], ccik.IKResult]:
    """Every method from the straight start at each beta (tol 1e-8, 500 iterations)."""
    robot, target = paper_case.robot(), paper_case.target()
    return {(m, b): ccik.solve(robot, target, m, beta=b, **PAPER_CONVENTIONS)
            for m in methods for b in betas}


def first_coiled(result: ccik.IKResult) -> int | None:
    """First iteration of a traced run at which some |kappa l| exceeds 2 pi."""
    assert result.history is not None
    bend = np.abs(result.history.kappa * result.history.lengths).max(axis=1)
    over = np.flatnonzero(bend > 2 * np.pi)
    return int(over[0]) if over.size else None


def perturbed_starts(method: str, beta: float = 0.5, count: int = 8,
                     size: float = 1e-12) -> list[ccik.IKResult]:
    """The straight start with its planes phi perturbed by ``size`` rad (seeded):
    shows how far the outcome of the validation case depends on rounding-level
    differences of the start."""
    robot, target = paper_case.robot(), paper_case.target()
    rng = np.random.default_rng(20251213)
    return [ccik.solve(robot, target, method, beta=beta, phi0=size * rng.standard_normal(4),
                       **PAPER_CONVENTIONS) for _ in range(count)]
