"""Every experiment of one study's report: what each computes, and the report's view of
them.

:data:`EXPERIMENTS` names each experiment, how it is computed from a study and how its
outputs are written as JSON values and read back (:mod:`ccik.experiments.codec`).
``ccik study`` computes them once its chunks are complete and stores them
(:mod:`ccik.experiments.stored`); the report reads them (:func:`ccik.experiments.stored.
load_runs`) and never solves. :func:`compute` runs them all in memory (tests, scripts).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from ccik.experiments import codec
from ccik.experiments.ablations import VARIANTS, ablation
from ccik.experiments.harder_targets import harder_targets
from ccik.experiments.outcome import Outcome
from ccik.experiments.scales import SCALES, by_scale
from ccik.experiments.validation_case import ValidationCase, validation_case
from ccik.study.data import StudyData
from ccik.study.protocol import Protocol


@dataclass(frozen=True)
class LMRuns:
    """The experiments on lm (beyond the paper); a part is None when its outputs are not
    stored (the report leaves it out and says so)."""

    targets_per_n: int
    """Targets per n of each experiment."""
    ablation: dict[tuple[str, int], Outcome] | None
    """(variant label, n) -> outcome on the stored targets."""
    harder: dict[tuple[str, int], Outcome] | None
    """(method, n) -> outcome on fresh targets with theta ~ U(0, pi)."""
    scales: dict[tuple[float, int], Outcome] | None
    """(scale, n) -> lm's outcome on the stored targets in other length units."""


@dataclass(frozen=True)
class ReportRuns:
    """What the report shows beyond the stored results."""

    validation: ValidationCase | None
    """None when its outputs are not stored."""
    lm: LMRuns | None
    """None when the study has no lm."""
    absent: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    """Experiment name -> why its outputs are not shown (empty when every one is)."""


@dataclass(frozen=True)
class Experiment:
    """One experiment of the report: its stored name, what it needs, how it is computed,
    written and read."""

    name: str
    """File name (without suffix) of its outputs in ``DIR/experiments/``."""
    sections: str
    """What of the report it feeds (for the report's notice when it is missing)."""
    needs_lm: bool
    """Only studies with lm run it."""
    run: Callable[[StudyData], Any]
    encode: Callable[[Any], Any]
    decode: Callable[[Any], Any]


def targets_per_n(protocol: Protocol) -> int:
    """Targets per n of the live experiments: 2,000, or half a group for small studies."""
    return max(1, min(2000, protocol.trials // 2))


def _validation(data: StudyData) -> ValidationCase:
    p = data.protocol
    return validation_case(p.methods, p.options)


def _label(value: Any) -> str:
    labels = [v.label for v in VARIANTS]
    if value not in labels:
        raise ValueError(f"unknown ablation variant {value!r}; expected one of {labels}")
    return str(value)


def _scale(value: Any) -> float:
    if value not in SCALES:
        raise ValueError(f"unknown scale {value!r}; expected one of {list(SCALES)}")
    return float(value)


EXPERIMENTS = (
    Experiment("validation_case", "the mechanism figure, the validation case against the "
               "step factor and the claims of the validation case", False, _validation,
               codec.encode_case, codec.decode_case),
    Experiment("ablations", "lm's ablations (beyond the paper)", True,
               lambda d: ablation(d, targets_per_n(d.protocol)), codec.encode_outcomes,
               lambda v: codec.decode_outcomes(v, _label)),
    Experiment("harder_targets", "lm and the methods on harder targets", True,
               lambda d: harder_targets(d.protocol, targets_per_n(d.protocol)),
               codec.encode_outcomes, lambda v: codec.decode_outcomes(v, str)),
    Experiment("scales", "lm in other length units", True,
               lambda d: by_scale(d, targets_per_n(d.protocol)), codec.encode_outcomes,
               lambda v: codec.decode_outcomes(v, _scale)),
)
"""Every experiment, in the order they are computed."""


def planned(protocol: Protocol) -> tuple[Experiment, ...]:
    """The experiments of a study of ``protocol``."""
    return tuple(e for e in EXPERIMENTS if "lm" in protocol.methods or not e.needs_lm)


def assemble(protocol: Protocol, outputs: Mapping[str, Any],
             absent: Mapping[str, str] | None = None) -> ReportRuns:
    """The report's runs from the outputs of each experiment by name (``absent``: why
    the others are missing)."""
    lm = None
    if "lm" in protocol.methods:
        lm = LMRuns(targets_per_n(protocol), outputs.get("ablations"),
                    outputs.get("harder_targets"), outputs.get("scales"))
    return ReportRuns(outputs.get("validation_case"), lm, MappingProxyType(dict(absent or {})))


def compute(data: StudyData) -> ReportRuns:
    """Run every experiment of the report of ``data`` (in memory; nothing is stored)."""
    return assemble(data.protocol, {e.name: e.run(data) for e in planned(data.protocol)})
