"""The paper's validation case (4 segments): the runs of Fig. "mechanism", each with the
runs from starts perturbed at rounding level around it that its claim is judged on, a
beta sweep and the straight start with its planes perturbed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import ccik
from ccik import paper_case
from ccik.experiments.perturbation import perturbed_runs
from ccik.solvers.options import length_ratio_text
from ccik.solvers.result import COIL_ANGLE

BETAS = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
"""Step factors of the sensitivity table (the paper does not give its beta)."""


@dataclass(frozen=True)
class CaseRun:
    """One traced run of the validation case."""

    label: str
    method: str
    result: ccik.IKResult
    around: tuple[ccik.IKResult, ...] = ()
    """The runs from starts perturbed by 1e-12 relative around this run's
    (:mod:`ccik.experiments.perturbation`); empty for the jacobian's straight start,
    which has no number to perturb."""


@dataclass(frozen=True)
class ValidationCase:
    """Every run of the validation case that the report shows."""

    beta: float
    """The study's step factor (the mechanism runs and perturbed starts use it)."""
    mechanism: tuple[CaseRun, ...]
    """Jacobian from the straight start, from the start bending away, VVL (each with
    the runs around it)."""
    sweep: dict[tuple[str, float], ccik.IKResult]
    """(method, beta) -> the run from the straight start."""
    perturbed: dict[str, tuple[ccik.IKResult, ...]]
    """method -> runs from the straight start with planes perturbed by 1e-12 rad."""


def traced_run(method: str, options: ccik.SolveOptions, kappa0: np.ndarray | None = None,
               phi0: np.ndarray | None = None) -> ccik.IKResult:
    """The validation target solved by ``method`` with its history."""
    return ccik.solve(paper_case.robot(), paper_case.target(), method, options, kappa0=kappa0,
                      phi0=phi0, history=True)


def mechanism_runs(options: ccik.SolveOptions) -> tuple[CaseRun, ...]:
    """The runs of the mechanism figure: jacobian from the straight start, jacobian from
    the start bending away from the target, and vvl from the straight start; the last
    two with the runs from the perturbed starts around theirs."""
    robot, target = paper_case.robot(), paper_case.target()
    away = paper_case.OPPOSITE_KAPPA0, paper_case.OPPOSITE_PHI0
    return (
        CaseRun("jacobian, straight start", "jacobian", traced_run("jacobian", options)),
        CaseRun("jacobian, start bending away", "jacobian",
                traced_run("jacobian", options, *away),
                perturbed_runs(robot, target, "jacobian", options, *away)),
        CaseRun(f"vvl, straight start, lengths {length_ratio_text(options.vvl.length_ratio)}",
                "vvl", traced_run("vvl", options),
                perturbed_runs(robot, target, "vvl", options)),
    )


def beta_sweep(methods: tuple[str, ...], options: ccik.SolveOptions,
               betas: tuple[float, ...] = BETAS) -> dict[tuple[str, float], ccik.IKResult]:
    """Every method from the straight start at each beta."""
    robot, target = paper_case.robot(), paper_case.target()
    return {(m, b): ccik.solve(robot, target, m, options.replace(beta=b))
            for m in methods for b in betas}


def perturbed_starts(method: str, options: ccik.SolveOptions, count: int = 8,
                     size: float = 1e-12) -> tuple[ccik.IKResult, ...]:
    """The straight start with its planes phi perturbed by ``size`` rad (seeded; an
    absolute change, which makes the exactly singular straight start nearly singular):
    how far the outcome depends on the pseudo-inverse's cutoff."""
    robot, target = paper_case.robot(), paper_case.target()
    rng = np.random.default_rng(20251213)
    return tuple(ccik.solve(robot, target, method, options,
                            phi0=size * rng.standard_normal(4)) for _ in range(count))


def validation_case(methods: tuple[str, ...], options: ccik.SolveOptions) -> ValidationCase:
    """Every run of the validation case, with the study's ``options`` (tol 1e-8, at most
    ``options.max_iter`` iterations)."""
    case_options = options.replace(tol=1e-8, tols=())
    return ValidationCase(options.beta, mechanism_runs(case_options),
                          beta_sweep(methods, case_options),
                          {m: perturbed_starts(m, case_options) for m in methods})


def first_coiled(result: ccik.IKResult) -> int | None:
    """First iteration of a traced run at which some |kappa l| exceeds the coil angle."""
    assert result.history is not None
    bend = np.abs(result.history.kappa * result.history.lengths).max(axis=1)
    over = np.flatnonzero(bend > COIL_ANGLE)
    return int(over[0]) if over.size else None
