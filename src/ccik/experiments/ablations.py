"""What makes lm work: variants of the methods on the study's stored targets."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import ccik
from ccik.experiments.outcome import Outcome, solve_outcome
from ccik.study.data import StudyData


@dataclass(frozen=True)
class Variant:
    """A method with changed options, as tried while designing lm."""

    label: str
    method: str
    change: Callable[[ccik.SolveOptions], ccik.SolveOptions]
    """The variant's options from the study's."""
    idea: str


def _lm(**changes: Any) -> Callable[[ccik.SolveOptions], ccik.SolveOptions]:
    return lambda o: o.replace(lm=dataclasses.replace(o.lm, **changes))


def _beta(beta: float) -> Callable[[ccik.SolveOptions], ccik.SolveOptions]:
    return lambda o: o.replace(beta=beta)


VARIANTS = (
    Variant("lm (auto)", "lm", lambda o: o, "ccik's method with its defaults"),
    Variant("lm without restarts", "lm", _lm(patience=0), "seeded restarts off"),
    Variant("lm without the bending bound", "lm", _lm(bending_limit=math.inf),
            "segments may coil"),
    Variant("lm, damping floor 1e-6", "lm", _lm(floor=1e-6),
            "the floor usually recommended for rigid arms"),
    Variant("lm, Sugihara's scale 1", "lm", _lm(scale=1.0), "lambda = e_V^2 / 2 + 1e-12"),
    Variant("dls, full steps", "dls", _beta(1.0), "fixed damping 0.01, beta = 1"),
    Variant("jacobian, full steps", "jacobian", _beta(1.0), "Gauss-Newton, beta = 1"),
    Variant("vvl, full steps", "vvl", _beta(1.0), "beta = 1"),
    Variant("vvl, beta 0.3", "vvl", _beta(0.3),
            "the step at which vvl solves the validation case"),
)


def ablation(data: StudyData, count: int) -> dict[tuple[str, int], Outcome]:
    """Every variant on the first ``count`` stored targets of group 0 per n, at the
    study's smallest tolerance."""
    p = data.protocol
    base = p.options.replace(tol=min(p.tolerances), tols=())
    out = {}
    for n in p.segments:
        robot = p.robot(n)
        targets = data.targets(n, group=0, count=count)
        for v in VARIANTS:
            out[(v.label, n)] = solve_outcome(robot, targets, v.method, v.change(base))
    return out
