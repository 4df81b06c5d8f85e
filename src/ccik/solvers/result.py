"""Frozen results of IK runs: one target (:class:`IKResult`) or a batch (:class:`BatchResult`)."""

from __future__ import annotations

import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NamedTuple, SupportsIndex

import numpy as np
from numpy.typing import NDArray

from ccik._kernels.solve import loop as _loop
from ccik.solvers.status import Status

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

COIL_ANGLE: float = _loop.COIL_ANGLE
"""A segment whose bending angle |kappa l| exceeds this (a full turn, 2 pi, and 1e-12 of it
for rounding) has coiled onto itself."""


def frozen(arr: np.ndarray) -> np.ndarray:
    """``arr`` made read-only (results never alias the solver's buffers)."""
    arr.flags.writeable = False
    return arr


class Step(NamedTuple):
    """The lean result of :meth:`ccik.Solver.step`: the answer and what a controller
    checks."""

    kappa: FloatArray
    """(n,) curvatures [1/length] (read-only)."""
    phi: FloatArray
    """(n,) bending-plane angles [rad] (read-only)."""
    lengths: FloatArray
    """(n,) segment lengths [length] (read-only)."""
    success: bool
    """The answer meets the success criterion."""
    iterations: int
    """Steps the solve took."""
    position_error: float
    """Tip position error [length]."""
    rotation_error: float
    """Rotation (or pointing) error [rad]; 0 for the position task."""


@dataclass(frozen=True)
class IKHistory:
    """Per-iteration trace of one run: row k is the state after k steps."""

    kappa: FloatArray
    """(K + 1, n) curvatures [1/length]."""
    phi: FloatArray
    """(K + 1, n) bending-plane angles [rad]."""
    lengths: FloatArray
    """(K + 1, n) (virtual) segment lengths."""
    error: FloatArray
    """(K + 1,) pose error e_V."""


@dataclass(frozen=True)
class IKResult:
    """Outcome of :func:`ccik.solve` for one target."""

    method: str
    """Name of the method that produced it."""
    kappa: FloatArray
    """(n,) final curvatures [1/length]."""
    phi: FloatArray
    """(n,) final bending-plane angles [rad]."""
    lengths: FloatArray
    """(n,) final segment lengths: L, except the unknown lengths of extensible segments
    (vvl's virtual lengths are its iterates'; the answer takes the robot's L back)."""
    success: bool
    """The returned configuration meets the success criterion (see ``criterion``)."""
    status: Status
    """How the run ended."""
    iterations: int
    """Number of steps taken."""
    error: float
    """Pose error e_V of the returned configuration, lengths in units of the robot's
    ``length_unit`` (dimensionless; the paper's e_V for unit segments)."""
    length_error: float
    """``max |l - L|`` of the method's final iterate [length]: 0 unless the method varies
    the lengths (vvl's virtual lengths, which the answer replaces by L)."""
    position_error: float
    """``|p_D - p_e|``, distance of the tip from the target position [length]."""
    rotation_error: float
    """Angle of ``R_D R_e^T``, the tip's rotation from the target [rad]."""
    criterion: str
    """``"tip"`` (position and rotation tolerances) or ``"twist"`` (the paper's e_V)."""
    tol: float
    """Relative tolerance of the success criterion."""
    position_tol: float | None
    """Tip criterion: success needs ``position_error < position_tol`` [length]
    (and ``length_error`` below it); None for the twist criterion."""
    rotation_tol: float | None
    """Tip criterion: success needs ``rotation_error < rotation_tol`` [rad]."""
    first_hit: Mapping[float, int | None]
    """Per recorded tolerance: first iteration meeting the success criterion, or None."""
    pose_first_hit: Mapping[float, int | None]
    """Per recorded tolerance: first iteration with ``e_V < tol`` (the paper's criterion)."""
    max_bending: float
    """Final ``max |kappa_i l_i|`` [rad]."""
    coiled: bool
    """Some final ``|kappa_i l_i| > 2 pi``: the deadlock the paper describes."""
    history: IKHistory | None
    """Per-iteration trace when ``history=True`` was asked, else None."""
    actuators: FloatArray | None = None
    """Actuator lengths (n, count) of the solution [length] when the robot has tendons
    or bellows (:meth:`ccik.Robot.actuator_lengths`), else None."""
    physical: bool = True
    """The method ended on the robot's own lengths: ``length_error`` below the success
    criterion's length bound. False only when vvl stopped with virtual lengths away from
    L; the returned configuration is then the robot at vvl's curvatures and planes (its
    lengths L, within its limits), and every error above is that configuration's."""
    projected: bool = False
    """The target's rotation was not orthonormal to 1e-9 but within 1e-5 (rounded to a
    few decimals, or float32) and was replaced by the nearest rotation (the polar factor
    of its SVD) before solving; the errors are measured to that rotation."""
    clearance: float | None = None
    """With a scene: the smallest signed distance from the body to an obstacle [length]
    (:meth:`ccik.Robot.clearance`, exact), at least the ``margin`` of every answer the
    solver returns from a clear start; None without a scene."""

    @classmethod
    def trusted(cls, fields: dict[str, Any]) -> IKResult:
        """An IKResult of every field (``fields`` becomes its ``__dict__``), built without
        the frozen ``__init__``'s per-field ``object.__setattr__`` (a solver's hot path;
        the fields are already checked)."""
        obj = object.__new__(cls)
        object.__setattr__(obj, "__dict__", fields)
        return obj


@dataclass(frozen=True)
class BatchHistory:
    """Per-iteration traces of a batch; rows after a target's last step are NaN."""

    kappa: FloatArray
    """(N, max_iter + 1, n)."""
    phi: FloatArray
    """(N, max_iter + 1, n)."""
    lengths: FloatArray
    """(N, max_iter + 1, n)."""
    error: FloatArray
    """(N, max_iter + 1)."""


@dataclass(frozen=True)
class BatchResult:
    """Outcome of :func:`ccik.solve_batch`: arrays over N targets (the fields of
    :class:`IKResult`, one row per target)."""

    method: str
    criterion: str
    """``"tip"`` or ``"twist"``, as in :class:`IKResult`."""
    tol: float
    tols: tuple[float, ...]
    """Recorded tolerances: the columns of ``first_hit`` and ``pose_first_hit``."""
    position_tol: float | None
    """Tip criterion's position tolerance [length], None for the twist criterion."""
    rotation_tol: float | None
    """Tip criterion's rotation tolerance [rad], None for the twist criterion."""
    kappa: FloatArray
    """(N, n) final curvatures."""
    phi: FloatArray
    """(N, n) final bending-plane angles."""
    lengths: FloatArray
    """(N, n) final lengths."""
    success: BoolArray
    """(N,) success criterion met by the final configuration."""
    status: IntArray
    """(N,) :class:`Status` codes (integers, for array work: ``batch.status == Status.CONVERGED``;
    :meth:`status_names` or ``batch[i].status`` give the names)."""
    iterations: IntArray
    """(N,) steps taken."""
    error: FloatArray
    """(N,) e_V of the returned configurations (dimensionless)."""
    length_error: FloatArray
    """(N,) max |l - L| [length]."""
    position_error: FloatArray
    """(N,) tip position errors [length]."""
    rotation_error: FloatArray
    """(N,) tip rotation errors [rad]."""
    max_bending: FloatArray
    """(N,) final max |kappa_i l_i| [rad]."""
    coiled: BoolArray
    """(N,) some final |kappa_i l_i| > 2 pi."""
    first_hit: IntArray
    """(N, len(tols)) first iteration meeting the success criterion, -1 if never."""
    pose_first_hit: IntArray
    """(N, len(tols)) first iteration with e_V < tol, -1 if never."""
    physical: BoolArray
    """(N,) the method ended on the robot's own lengths (see :attr:`IKResult.physical`)."""
    history: BatchHistory | None = None
    actuators: FloatArray | None = None
    """(N, n, count) actuator lengths of the solutions [length], or None."""
    projected: BoolArray | None = None
    """(N,) which targets had a near-rotation projected onto the nearest rotation (see
    :attr:`IKResult.projected`); None when not recorded (a tracked path's rows)."""
    clearance: FloatArray | None = None
    """(N,) with a scene: the smallest signed distance from the body to an obstacle
    [length] (see :attr:`IKResult.clearance`); None without a scene."""

    def __len__(self) -> int:
        return int(self.success.shape[0])

    @property
    def success_rate(self) -> float:
        """Fraction of targets solved."""
        return float(np.mean(self.success)) if len(self) else math.nan

    def status_names(self) -> list[str]:
        """The :class:`Status` name of every target (``"CONVERGED"``, ...)."""
        return [Status(int(code)).name for code in self.status]

    def __repr__(self) -> str:
        """A summary (the arrays are fields; ``repr`` of a large batch would be huge)."""
        N = len(self)
        n = self.kappa.shape[1] if self.kappa.ndim == 2 else 0
        median = (f"{np.median(self.iterations[self.success]):g}" if self.success.any()
                  else "-")
        rate = f" ({self.success_rate:.2%})" if N else ""  # no rate of no targets
        return (f"BatchResult(method={self.method!r}, targets={N}, segments={n}, "
                f"solved={int(self.success.sum())}{rate}, "
                f"median_iterations_solved={median}, criterion={self.criterion!r}, "
                f"tol={self.tol:g}, history={self.history is not None})")

    def __getitem__(self, index: SupportsIndex) -> IKResult:
        """The :class:`IKResult` of target ``index``."""
        i = operator.index(index)
        n_targets = len(self)
        if not -n_targets <= i < n_targets:
            raise IndexError(f"target index {i} out of range for a batch of {n_targets}")
        i = i % n_targets
        hist = None
        if self.history is not None:
            k = int(self.iterations[i]) + 1
            hist = IKHistory(frozen(self.history.kappa[i, :k].copy()),
                             frozen(self.history.phi[i, :k].copy()),
                             frozen(self.history.lengths[i, :k].copy()),
                             frozen(self.history.error[i, :k].copy()))
        return IKResult(
            method=self.method,
            kappa=frozen(self.kappa[i].copy()),
            phi=frozen(self.phi[i].copy()),
            lengths=frozen(self.lengths[i].copy()),
            success=bool(self.success[i]),
            status=Status(int(self.status[i])),
            iterations=int(self.iterations[i]),
            error=float(self.error[i]),
            length_error=float(self.length_error[i]),
            position_error=float(self.position_error[i]),
            rotation_error=float(self.rotation_error[i]),
            criterion=self.criterion,
            tol=self.tol,
            position_tol=self.position_tol,
            rotation_tol=self.rotation_tol,
            first_hit=hits_mapping(self.tols, self.first_hit[i]),
            pose_first_hit=hits_mapping(self.tols, self.pose_first_hit[i]),
            max_bending=float(self.max_bending[i]),
            coiled=bool(self.coiled[i]),
            history=hist,
            actuators=None if self.actuators is None else frozen(self.actuators[i].copy()),
            physical=bool(self.physical[i]),
            projected=False if self.projected is None else bool(self.projected[i]),
            clearance=None if self.clearance is None else float(self.clearance[i]),
        )


def hits_mapping(tols: tuple[float, ...],
                 row: IntArray | list[int]) -> Mapping[float, int | None]:
    """Read-only ``{tol: first iteration or None}`` from a row of first hits (-1 = never)."""
    hits = {t: (int(h) if h >= 0 else None) for t, h in zip(tols, row, strict=True)}
    return MappingProxyType(hits)
