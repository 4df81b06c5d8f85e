"""Every experiment of one study's report, run once."""

from __future__ import annotations

from dataclasses import dataclass

from ccik.experiments.ablations import ablation
from ccik.experiments.harder_targets import harder_targets
from ccik.experiments.outcome import Outcome
from ccik.experiments.scales import by_scale
from ccik.experiments.validation_case import ValidationCase, validation_case
from ccik.study.data import StudyData
from ccik.study.protocol import Protocol


@dataclass(frozen=True)
class LMRuns:
    """The experiments on lm (beyond the paper)."""

    targets_per_n: int
    """Targets per n of each experiment."""
    ablation: dict[tuple[str, int], Outcome]
    """(variant label, n) -> outcome on the stored targets."""
    harder: dict[tuple[str, int], Outcome]
    """(method, n) -> outcome on fresh targets with theta ~ U(0, pi)."""
    scales: dict[tuple[float, int], Outcome]
    """(scale, n) -> lm's outcome on the stored targets in other length units."""


@dataclass(frozen=True)
class ReportRuns:
    """What the report shows beyond the stored results."""

    validation: ValidationCase
    lm: LMRuns | None
    """None when the study has no lm."""


def targets_per_n(protocol: Protocol) -> int:
    """Targets per n of the live experiments: 2,000, or half a group for small studies."""
    return max(1, min(2000, protocol.trials // 2))


def compute(data: StudyData) -> ReportRuns:
    """Run every experiment of the report of ``data``."""
    p = data.protocol
    case = validation_case(p.methods, p.options)
    if "lm" not in p.methods:
        return ReportRuns(case, None)
    count = targets_per_n(p)
    return ReportRuns(case, LMRuns(count, ablation(data, count), harder_targets(p, count),
                                   by_scale(data, count)))
