"""A sweep: the study over a grid of protocol fields, each grid point a normal study.

Layout::

    DIR/sweep.json                    the grid (base protocol and axes), the chunk size
    DIR/points/<point>/               one normal results directory per grid point
                                      (protocol.json, chunks/; ``ccik report`` reads it)
    DIR/report.md, DIR/*.png          written by :mod:`ccik.report.sweep`
    DIR/.lock                         held by the run writing the sweep

Every point of a sweep has the base protocol's seed, so points with the same target
range solve the same targets (beta and the vvl length ratio change only how they are
solved), and the two ranges draw the same uniform numbers, scaled. A rerun resumes every
point (each point's finished chunks are kept); a directory holding another grid is
refused, nothing touched.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console

from ccik._json import dataclass_fields, plain
from ccik._validation import real_option
from ccik.errors import InvalidOptionError, ProtocolMismatchError, StudyError
from ccik.solvers.options import VVLOptions, length_ratio_text
from ccik.study.executors import DaskExecutor, LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.runner import StudyRun, run_stores
from ccik.study.storage import (
    LOCK_FILE,
    ResultsStore,
    atomic_write,
    check_plan_size,
    prepare_directory,
    record_differences,
)

SWEEP_FILE = "sweep.json"
POINT_DIR = "points"

PAPER_METHODS = ("jacobian", "dls", "vvl")
"""The methods of a sweep's studies: the paper's three (its claims are about them)."""


def _base(groups: int, trials: int) -> Protocol:
    return Protocol(groups=groups, trials=trials, methods=PAPER_METHODS)


@dataclass(frozen=True)
class SweepPoint:
    """One grid point: its axis values and its study's protocol."""

    beta: float
    theta_range: tuple[float, float]
    length_ratio: float
    protocol: Protocol

    @property
    def name(self) -> str:
        """Directory name, e.g. ``beta0.5_theta0-1.571_ratio0.3333``."""
        lo, hi = self.theta_range
        return f"beta{self.beta:g}_theta{lo:.4g}-{hi:.4g}_ratio{self.length_ratio:.4g}"

    @property
    def label(self) -> str:
        """Human-readable, e.g. ``beta 0.5, theta ~ U(0, 1.571), vvl L/3``."""
        lo, hi = self.theta_range
        return (f"beta {self.beta:g}, theta ~ U({lo:.4g}, {hi:.4g}), vvl "
                f"{ratio_text(self.length_ratio)}")


ratio_text = length_ratio_text
"""``L/3`` for 1/3, else ``0.4 L`` (:func:`ccik.solvers.options.length_ratio_text`)."""


@dataclass(frozen=True)
class SweepGrid:
    """The full factorial grid beta x theta range x vvl length ratio around ``base``.

    Every other protocol field (segments, methods, trials, tolerances, limits, seed)
    is the base's.
    """

    base: Protocol = field(default_factory=lambda: _base(1, 300))
    betas: tuple[float, ...] = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
    """Step factors of the paper's methods."""
    theta_ranges: tuple[tuple[float, float], ...] = ((0.0, math.pi / 2), (0.0, math.pi))
    """Ranges of the target bending angles [rad]."""
    length_ratios: tuple[float, ...] = (0.25, 1.0 / 3.0, 0.5)
    """vvl's initial virtual lengths, as fractions of L."""

    def __post_init__(self) -> None:
        if not isinstance(self.base, Protocol):
            raise InvalidOptionError(f"base must be a ccik Protocol; got {self.base!r}")
        for name in ("betas", "theta_ranges", "length_ratios"):
            values = tuple(getattr(self, name))
            if not values:
                raise InvalidOptionError(f"{name} must not be empty")
            if len(set(values)) != len(values):
                raise InvalidOptionError(f"{name} must not repeat values; got {list(values)}")
            object.__setattr__(self, name, values)
        object.__setattr__(self, "theta_ranges",
                           tuple((float(lo), float(hi)) for lo, hi in self.theta_ranges))
        for b in self.betas:
            real_option(b, "betas entry", low=0.0, high=2.0)
        for r in self.length_ratios:
            real_option(r, "length_ratios entry", low=0.0)
        if self.base.robot_description is not None:
            raise InvalidOptionError("a sweep judges the paper's claims on the paper's robots; "
                                     "its base protocol must not hold a robot of one's own")
        if self.base.options.task != "pose":
            raise InvalidOptionError(f"a sweep judges the paper's claims, which are about "
                                     f"full poses; got task {self.base.options.task!r}")
        names: dict[str, SweepPoint] = {}
        for point in self.points:  # every point's protocol is valid, its directory its own
            other = names.setdefault(point.name, point)
            if other is not point:
                raise InvalidOptionError(
                    f"the grid points ({other.label}) and ({point.label}) would share the "
                    f"directory {point.name}: give values that differ in their first four "
                    "significant digits")

    @property
    def points(self) -> tuple[SweepPoint, ...]:
        """Every grid point, theta range outermost, then beta, then ratio."""
        out = []
        for theta in self.theta_ranges:
            for beta in self.betas:
                for ratio in self.length_ratios:
                    options = self.base.options.replace(
                        beta=beta, vvl=VVLOptions(length_ratio=ratio))
                    out.append(SweepPoint(beta, theta, ratio, self.base.replace(
                        theta_range=theta, options=options)))
        return tuple(out)

    @property
    def solves(self) -> int:
        """IK runs of the whole sweep."""
        return self.base.solves * len(self.points)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = plain(self)
        return out

    @classmethod
    def from_json(cls, data: Any) -> SweepGrid:
        values = dataclass_fields(data, cls, "sweep grid", required=True)
        values["base"] = Protocol.from_json(values["base"])
        values["theta_ranges"] = tuple(tuple(r) for r in values["theta_ranges"])
        return cls(**values)


SWEEP_PRESETS: dict[str, SweepGrid] = {
    "quick": SweepGrid(_base(groups=1, trials=300)),
    "full": SweepGrid(_base(groups=2, trials=2000)),
}
"""``quick``: 300 targets per (point, n), 36 points (too few targets to find 5-point
differences reliably: the report states its power); ``full``: 4,000 per (point, n),
2.6 million solves, 26 minutes on 2 cores, at least 89% power for a 5-point paired
difference at p < 0.01 where vvl and jacobian disagree on up to 68% of the targets (97%
at 50%; see :func:`ccik.study.stats.mcnemar_power`)."""


class SweepStore:
    """A sweep directory bound to one grid and chunk size."""

    def __init__(self, root: Path, grid: SweepGrid, chunk_trials: int) -> None:
        self.root = Path(root)
        self.grid = grid
        self.chunk_trials = chunk_trials

    def point_root(self, point: SweepPoint) -> Path:
        return self.root / POINT_DIR / point.name

    def stores(self) -> list[ResultsStore]:
        """One results store per grid point."""
        return [ResultsStore(self.point_root(p), p.protocol, self.chunk_trials)
                for p in self.grid.points]

    def _record(self) -> dict[str, Any]:
        return {"grid": self.grid.to_json(), "chunk_trials": self.chunk_trials}

    def open(self) -> None:
        """Create the sweep directory, or check that it holds this grid (else
        :class:`ProtocolMismatchError`, nothing touched). Call it holding :meth:`locked`."""
        path = self.root / SWEEP_FILE
        if path.exists():
            stored = load_sweep_record(path)
            if stored != self._record():
                raise ProtocolMismatchError(
                    f"{self.root} holds a sweep of another grid or chunk size "
                    f"({record_differences(stored, self._record())}); nothing was changed. "
                    f"Rerun with that sweep's options, or pass another --out.")
            return
        if any(entry.name != LOCK_FILE for entry in self.root.iterdir()):
            raise ProtocolMismatchError(f"{self.root} is not empty and holds no {SWEEP_FILE}; "
                                        "pass an empty or new --out directory")
        atomic_write(path, json.dumps(self._record(), indent=2).encode())


def load_sweep_record(path: Path) -> dict[str, Any]:
    """``sweep.json``'s record: ``grid`` (an object) and ``chunk_trials`` (an integer)."""
    if path.exists() and not path.is_file():  # a FIFO or device would hang or fail
        raise StudyError(f"{path} is not a regular file; move it away or choose another --out")
    try:
        stored = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:  # JSON, huge ints
        raise StudyError(f"{path} is unreadable ({exc}); move it away or choose another "
                         "--out") from exc
    chunk = stored.get("chunk_trials") if isinstance(stored, dict) else None
    if not (isinstance(stored, dict) and isinstance(stored.get("grid"), dict)
            and isinstance(chunk, int) and not isinstance(chunk, bool) and chunk >= 1):
        raise StudyError(f"{path} is not a ccik sweep record (expected an object with 'grid' "
                         f"and 'chunk_trials', an integer >= 1; got chunk_trials "
                         f"{chunk!r:.40}); move it away or choose another --out")
    record: dict[str, Any] = stored
    return record


def open_sweep(root: Path) -> SweepStore:
    """The store of a directory written by ``ccik sweep`` (for reports)."""
    path = Path(root) / SWEEP_FILE
    if not path.exists():
        raise StudyError(f"{root} is not a ccik sweep directory (no {SWEEP_FILE})")
    record = load_sweep_record(path)
    try:
        grid = SweepGrid.from_json(record["grid"])
    except (TypeError, ValueError, KeyError) as exc:
        raise StudyError(f"{path} holds a grid this ccik cannot read ({exc})") from exc
    try:
        check_plan_size(grid.base, record["chunk_trials"])
    except InvalidOptionError as exc:
        raise StudyError(f"{path}: {exc}; restore the file as ccik wrote it") from exc
    return SweepStore(Path(root), grid, record["chunk_trials"])


def run_sweep(store: SweepStore, executor: LocalExecutor | DaskExecutor,
              console: Console | None = None, show_progress: bool = True,
              finish: Callable[[list[StudyRun]], None] | None = None) -> list[StudyRun]:
    """Solve every missing chunk of every grid point (one executor, one progress bar);
    returns a record per point. ``finish`` runs while the points are still locked."""
    from filelock import FileLock

    prepare_directory(store.root)
    with FileLock(str(store.root / LOCK_FILE)):  # a second sweep waits, then checks the grid
        store.open()
        return run_stores(store.stores(), executor, "sweep", console, show_progress, finish)
