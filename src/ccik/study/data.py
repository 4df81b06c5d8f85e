"""The stored rows of a study, as per-(n, method) NumPy arrays (for experiments,
figures and claims)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from ccik.study.protocol import Protocol
from ccik.study.sampling import targets_from_joints
from ccik.study.schema import HIT_COLUMNS
from ccik.study.storage import ResultsStore, open_existing

COLUMNS = ["n_segments", "method", "group", "trial", "target_theta", "target_phi",
           "target_lengths", "success", "iterations", "coiled", "max_bending", "within_limits",
           *HIT_COLUMNS.values()]
"""The stored columns that :class:`Runs` holds (see :mod:`ccik.study.schema`)."""


@dataclass(frozen=True)
class Runs:
    """Every trial of one (n, method), aligned across methods by (group, trial)."""

    n_segments: int
    method: str
    group: np.ndarray
    trial: np.ndarray
    theta: np.ndarray
    """(trials, n) target bending angles [rad]."""
    phi: np.ndarray
    """(trials, n) target planes [rad]."""
    lengths: np.ndarray
    """(trials, n) target segment lengths [length]."""
    within_limits: np.ndarray
    """(trials,) the returned configuration lies within the robot's limits."""
    iterations: np.ndarray
    coiled: np.ndarray
    max_bending: np.ndarray
    first_hit: np.ndarray
    """(trials, tolerances) ccik's criterion, -1 = never."""
    pose_first_hit: np.ndarray
    """(trials, tolerances) the paper's pose-only criterion."""

    def solved(self, limit: int, tol_index: int, criterion: str = "success") -> np.ndarray:
        """Boolean (trials,): met tolerance ``tol_index`` within ``limit`` iterations."""
        hits = self.first_hit if criterion == "success" else self.pose_first_hit
        h = hits[:, tol_index]
        return (h >= 0) & (h <= limit)


class StudyData:
    """A results directory, loaded once.

    :attr:`protocol` is the protocol of the stored rows: the study's
    (``store.protocol``) with ``segments`` cut to the n that have a stored chunk, so
    everything built from it covers what is stored; :attr:`absent_segments` names the n
    of a partial study that have none yet.
    """

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.store: ResultsStore = open_existing(self.root)

    @cached_property
    def table(self) -> pa.Table:
        return self.store.read(columns=COLUMNS)

    @cached_property
    def stored_segments(self) -> tuple[int, ...]:
        """The n of the study with at least one stored chunk, in the protocol's order."""
        present = set(pc.unique(self.table["n_segments"]).to_pylist())
        return tuple(n for n in self.store.protocol.segments if n in present)

    @cached_property
    def absent_segments(self) -> tuple[int, ...]:
        """The n of the study without any stored chunk (empty unless it is partial)."""
        return tuple(n for n in self.store.protocol.segments if n not in self.stored_segments)

    @cached_property
    def protocol(self) -> Protocol:
        """The study's protocol over the stored n only (see the class)."""
        planned = self.store.protocol
        if not self.absent_segments:
            return planned
        return planned.replace(segments=self.stored_segments)

    @cached_property
    def missing(self) -> tuple[str, ...]:
        """Names of the planned chunks that are absent or fail their checks (empty for a
        complete study): what a report built from :attr:`table` lacks."""
        return tuple(k.name for k in self.store.missing())

    @cached_property
    def _runs(self) -> dict[tuple[int, str], Runs]:
        out = {}
        t = self.table
        n_tols = len(self.protocol.tolerances)
        for n in self.protocol.segments:
            for method in self.protocol.methods:
                mask = pc.and_(pc.equal(t["n_segments"], n), pc.equal(t["method"], method))
                sub = t.filter(mask)
                if sub.num_rows == 0:
                    continue
                order = np.lexsort((sub["trial"].to_numpy(), sub["group"].to_numpy()))
                sub = sub.take(pa.array(order))

                def lists(name: str, width: int, table: pa.Table = sub) -> np.ndarray:
                    flat = table[name].combine_chunks().flatten().to_numpy(zero_copy_only=False)
                    return np.asarray(flat).reshape(-1, width)

                out[(n, method)] = Runs(
                    n, method, sub["group"].to_numpy(), sub["trial"].to_numpy(),
                    lists("target_theta", n), lists("target_phi", n), lists("target_lengths", n),
                    sub["within_limits"].to_numpy(zero_copy_only=False),
                    sub["iterations"].to_numpy(), sub["coiled"].to_numpy(zero_copy_only=False),
                    sub["max_bending"].to_numpy(), lists("first_hit", n_tols),
                    lists("pose_first_hit", n_tols))
        return out

    def runs(self, n: int, method: str) -> Runs:
        """The trials of (n, method)."""
        return self._runs[(n, method)]

    def has(self, n: int, method: str) -> bool:
        return (n, method) in self._runs

    def tol_index(self, tol: float) -> int:
        return list(self.protocol.tolerances).index(tol)

    def targets(self, n: int, group: int | None = None,
                count: int | None = None) -> np.ndarray:
        """Target poses (trials, 4, 4) of the n-segment trials (of one group, the
        first ``count``), rebuilt from the stored joint values by the study's FK."""
        runs = self.runs(n, self.protocol.methods[0])
        pick = np.arange(runs.trial.size) if group is None else np.flatnonzero(runs.group
                                                                               == group)
        pick = pick[:count]
        robot = self.protocol.robot(n)
        return targets_from_joints(robot, runs.theta[pick], runs.phi[pick],
                                   runs.lengths[pick] if robot.extensible.any() else None)

    def target_tips(self, n: int) -> np.ndarray:
        """Tip positions (trials, 3) of every n-segment target."""
        return np.asarray(self.targets(n)[:, :3, 3])
