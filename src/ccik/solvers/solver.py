"""``ccik.Solver``: a robot, a method and options checked once, with one solve's buffers kept.

The plain functions :func:`ccik.solve` and :func:`ccik.solve_batch` build one per call;
a control loop keeps one and calls :meth:`Solver.solve` or :meth:`Solver.step` at every
tick, which costs microseconds beyond the kernel's own work (the settings, the buffers
and the result's constant fields are prepared once; a call copies the target into a
buffer and runs :func:`ccik._kernels.drivers.solve_flat.solve_flat`, the same compiled solve as
every batch, so the answers are bitwise those of :func:`ccik.solve_batch`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ccik._jit import announce_compilation
from ccik._kernels.drivers import solve_flat as _flat
from ccik._kernels.solve import params as _layout
from ccik._kernels.solve.workspace import workspace_size
from ccik._validation import RIGID_TOLERANCE, segment_array, transforms
from ccik.errors import InputTypeError, ShapeError
from ccik.robot import Robot
from ccik.solvers.methods import get_method
from ccik.solvers.options import DEFAULT_OPTIONS, SolveOptions, Task
from ccik.solvers.result import COIL_ANGLE, BatchResult, FloatArray, IKResult, hits_mapping
from ccik.solvers.status import Status

if TYPE_CHECKING:
    from ccik.solvers.redundancy import Secondary
    from ccik.solvers.tracking import TrackResult

_STATUS = {int(s): s for s in Status}


class Step(NamedTuple):
    """The lean result of :meth:`Solver.step`: the answer and what a controller checks."""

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


class Solver:
    """Inverse kinematics of one robot with one method and one set of options.

    Parameters
    ----------
    robot : the :class:`ccik.Robot`.
    method : a registered method name (default ``"auto"``, ccik's ``"lm"``).
    options : a :class:`ccik.SolveOptions` (default ``SolveOptions()``).
    task : ``"pose"``, ``"position"`` or ``"pointing"``; shorthand for
        ``options.replace(task=task)``.
    secondary : a redundancy objective (:class:`ccik.LeastBending` or
        :class:`ccik.NearestTo`) pursued in the null space of the task after every
        successful solve, or None.

    Everything is validated here, once; a bad robot, method, option or objective raises
    a :class:`ccik.CCIKError` subclass. The solver keeps the buffers of one solve, so
    it is not safe to share between threads (one solver per thread).
    """

    def __init__(self, robot: Robot, method: str = "auto", options: SolveOptions | None = None,
                 *, task: Task | None = None, secondary: Secondary | None = None) -> None:
        if not isinstance(robot, Robot):
            raise InputTypeError(f"robot must be a ccik.Robot; got {type(robot).__name__}")
        opts = DEFAULT_OPTIONS if options is None else options
        if not isinstance(opts, SolveOptions):
            raise InputTypeError(f"options must be a ccik.SolveOptions or None; got "
                                 f"{type(options).__name__}")
        self._robot = robot
        self._method = get_method(method)
        self._options = opts if task is None else opts.replace(task=task)
        self._settings = self._options.kernel_settings(robot, self._method)
        from ccik.solvers.redundancy import check_secondary

        self._secondary = check_secondary(secondary, robot)
        self._has_answer: bool = False
        self._compiled: bool = False
        self._build_buffers()

    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def method(self) -> str:
        """The method's registered name (``"auto"`` resolves to ``"lm"``)."""
        return self._method.name

    @property
    def options(self) -> SolveOptions:
        """The options, with the task set."""
        return self._options

    @property
    def task(self) -> Task:
        return self._options.task

    @property
    def secondary(self) -> Secondary | None:
        return self._secondary

    def __repr__(self) -> str:
        return (f"Solver({self._robot!r}, method={self.method!r}, task={self.task!r}, "
                f"secondary={self._secondary!r})")

    # -- one target -------------------------------------------------------------------

    def solve(self, target: ArrayLike, kappa0: ArrayLike | None = None,
              phi0: ArrayLike | None = None, *, history: bool = False) -> IKResult:
        """Solve one target from ``kappa0``, ``phi0`` (n,) [1/length, rad] (default
        straight); as :func:`ccik.solve`, whose arguments and result it shares."""
        if history is not False:
            if not isinstance(history, bool | np.bool_):
                raise InputTypeError(f"history must be True or False; got {history!r}")
            if history:
                return self.solve_batch(self._one_target(target)[None], kappa0, phi0,
                                        history=True)[0]
        if kappa0 is None and phi0 is None:
            return self._run(target, _flat.START_STRAIGHT)
        self._set_start(kappa0, phi0)
        return self._run(target, _flat.START_GIVEN)

    def step(self, target: ArrayLike) -> Step:
        """Solve one target warm-started from this solver's previous answer (straight
        before the first): the call of a control loop following a path, returning the
        lean :class:`Step` (what a controller needs, in microseconds; :meth:`solve` gives
        the full :class:`ccik.IKResult`). lm restarts only if the warm start stalls;
        :meth:`track` solves a path known in advance without branch jumps."""
        self._put_target(target)
        code = self._call(_flat.START_WARM if self._has_answer else _flat.START_GIVEN)
        self._has_answer = True
        if self._secondary is not None and code == Status.CONVERGED:
            from ccik.solvers.redundancy import resolve

            resolve(self, self._result(code))
        x = self._x.copy()
        x.setflags(write=False)
        n = self._n
        m = self._measures.tolist()
        return Step(x[:n], x[n:2 * n], x[2 * n:], code == Status.CONVERGED,
                    self._ibuf.item(_flat.I_ITERATIONS), m[2], m[3])

    def _step_result(self, target: ArrayLike) -> IKResult:
        """:meth:`step` with the full result (paths: :mod:`ccik.solvers.tracking`)."""
        return self._run(target, _flat.START_WARM if self._has_answer else _flat.START_GIVEN)

    def reset(self) -> None:
        """Forget the previous answer: the next :meth:`step` starts straight."""
        self._has_answer = False
        self._set_start(None, None)

    # -- many targets -----------------------------------------------------------------

    def solve_batch(self, targets: ArrayLike, kappa0: ArrayLike | None = None,
                    phi0: ArrayLike | None = None, *, history: bool = False,
                    threads: int | None = None) -> BatchResult:
        """Solve N independent targets in parallel; as :func:`ccik.solve_batch`."""
        from ccik.solvers.solve import batch_with_settings
        from ccik.solvers.targets import as_targets

        TD = as_targets(targets, "targets", self.task, 3)
        result = batch_with_settings(self._robot, TD, self._method, self._options,
                                     self._settings, kappa0, phi0, history, threads)
        if self._secondary is not None:
            from ccik.solvers.redundancy import resolve_batch

            result = resolve_batch(self, result, TD)
        return result

    def track(self, targets: ArrayLike, kappa0: ArrayLike | None = None,
              phi0: ArrayLike | None = None) -> TrackResult:
        """Solve a path of targets in order, each warm-started from the previous answer
        (:mod:`ccik.solvers.tracking`)."""
        from ccik.solvers.tracking import track

        return track(self, targets, kappa0, phi0)

    def solve_all(self, target: ArrayLike, seeds: int = 64, *,
                  seed: int = 0) -> tuple[IKResult, ...]:
        """Distinct solutions of one target from ``seeds`` starts
        (:mod:`ccik.solvers.solutions`)."""
        from ccik.solvers.solutions import solve_all

        return solve_all(self, target, seeds, seed)

    # -- internals ----------------------------------------------------------------------

    def _build_buffers(self) -> None:
        robot, opts = self._robot, self._options
        method_id, params, thresholds, seg, matrix, bounds, gram = self._settings
        n = robot.n_segments
        T = thresholds.shape[0]
        K = matrix.shape[0]
        (th, sg, mx, bd, gr, ln, tg, st, xo, ms, ck, sl, ws) = _flat.flat_offsets(n, T, K)
        free = bool(params[_layout.PARAM_FREE_LENGTHS])
        f = np.zeros(ws + workspace_size(method_id, n, free, K))
        f[:th] = params
        f[th:sg] = thresholds.ravel()
        f[sg:mx] = seg.ravel()
        f[mx:bd] = matrix.ravel()
        f[bd:gr] = bounds.ravel()
        f[gr:ln] = gram.ravel()
        f[ln:tg] = robot.lengths
        f[ck] = RIGID_TOLERANCE
        i = np.zeros(_flat.I_HITS + 2 * T, dtype=np.int64)
        i[_flat.I_METHOD] = method_id
        i[_flat.I_N] = n
        i[_flat.I_T] = T
        i[_flat.I_K] = K
        self._fbuf, self._ibuf = f, i
        self._target = f[tg:st].reshape(4, 4)
        self._start = f[st:xo]
        self._x = f[xo:ms]
        self._measures = f[ms:ms + 5]
        self._hits = i[_flat.I_HITS:]
        self._n, self._T = n, T
        self._start_lengths = (opts.vvl.length_ratio if self._method.uses_virtual_lengths
                               else 1.0) * robot.lengths
        f[sl:ws] = self._start_lengths
        self._set_start(None, None)
        self._has_answer = False
        self._compiled = False
        self._position_tol, self._rotation_tol = opts.success_tolerances(robot)
        self._tols = opts.recorded_tols
        self._hit_maps: dict[tuple[int, ...], tuple[Mapping[float, int | None],
                                                     Mapping[float, int | None]]] = {}
        self._point = opts.task == "position"

    def _set_start(self, kappa0: ArrayLike | None, phi0: ArrayLike | None) -> None:
        n = self._n
        for name, value, col in (("kappa0", kappa0, 0), ("phi0", phi0, n)):
            if value is None:
                self._start[col:col + n] = 0.0
                continue
            arr = segment_array(value, name, n)
            if arr.shape != (n,):
                raise ShapeError(f"{name} must have shape ({n},); got shape {arr.shape}")
            self._start[col:col + n] = arr
        self._start[2 * n:] = self._start_lengths

    def _put_target(self, target: ArrayLike) -> None:
        """Copy one target into the buffer (a point for the position task)."""
        if isinstance(target, np.ndarray) and target.dtype == np.float64:
            if target.shape == (4, 4):
                self._target[...] = target
                return
            if target.shape == (3,) and self._point:
                self._target[...] = _IDENTITY
                self._target[:3, 3] = target
                return
        self._target[...] = self._one_target(target)

    def _one_target(self, target: ArrayLike) -> np.ndarray:
        from ccik.solvers.targets import as_targets

        TD = as_targets(target, "target", self.task, 2)
        if TD.shape != (4, 4):
            extra = " or (3,)" if self._point else ""
            raise ShapeError(f"target must have shape (4, 4){extra}; got shape {TD.shape} "
                             f"(use solve_batch for several targets)")
        return TD

    def _run(self, target: ArrayLike, start: int) -> IKResult:
        self._put_target(target)
        result = self._kernel(start)
        if self._secondary is not None and result.success:
            from ccik.solvers.redundancy import resolve

            result = resolve(self, result)
        return result

    def _solve_from(self, kappa: np.ndarray, phi: np.ndarray) -> IKResult:
        """The target in the buffer solved from ``kappa``, ``phi`` (no secondary)."""
        n = self._n
        self._start[:n] = kappa
        self._start[n:2 * n] = phi
        self._start[2 * n:] = self._start_lengths
        return self._kernel(_flat.START_GIVEN)

    def _remember(self, result: IKResult) -> None:
        """Make ``result`` the answer the next :meth:`step` starts from."""
        n = self._n
        self._x[:n] = result.kappa
        self._x[n:2 * n] = result.phi
        self._x[2 * n:] = result.lengths
        self._has_answer = True

    def _remember_configuration(self, x: np.ndarray) -> None:
        """Make the configuration ``x`` (3n,) the answer the next :meth:`step` starts
        from."""
        self._x[:] = x
        self._has_answer = True

    def _kernel(self, start: int) -> IKResult:
        code = self._call(start)
        self._has_answer = True
        return self._result(code)

    def _call(self, start: int) -> int:
        """Run the kernel on the buffers from the start mode ``start``
        (:data:`ccik._kernels.drivers.solve_flat.START_GIVEN` and the others); returns the
        status code."""
        ibuf = self._ibuf
        ibuf[_flat.I_START] = start
        if not self._compiled:
            announce_compilation(_flat.solve_flat, "the IK solver")
            self._compiled = True
        _flat.solve_flat(self._fbuf, ibuf)
        code: int = ibuf.item(_flat.I_STATUS)
        if code == _flat.NOT_RIGID:
            transforms(self._target.copy(), "target")  # raises, saying what is wrong
            raise ShapeError("target must be a finite rigid transform")  # pragma: no cover
        return code

    def _hit_mappings(self) -> tuple[Mapping[float, int | None], Mapping[float, int | None]]:
        """The read-only first-hit mappings ``(first_hit, pose_first_hit)`` of the buffer,
        shared between results (they are immutable; a control loop meets few distinct
        rows)."""
        key = tuple(self._hits.tolist())
        found = self._hit_maps.get(key)
        if found is None:
            if len(self._hit_maps) > 4096:
                self._hit_maps.clear()
            T = self._T
            found = self._hit_maps[key] = (hits_mapping(self._tols, list(key[:T])),
                                           hits_mapping(self._tols, list(key[T:])))
        return found

    def _result(self, code: int) -> IKResult:
        n = self._n
        x = self._x.copy()
        x.setflags(write=False)
        kappa, phi, lengths = x[:n], x[n:2 * n], x[2 * n:]
        error, length_error, position_error, rotation_error, bending = self._measures.tolist()
        first_hit, pose_first_hit = self._hit_mappings()
        routing = self._robot.routing
        actuators = None
        if routing is not None:
            actuators = routing.lengths(kappa, phi, lengths)
            actuators.flags.writeable = False
        return IKResult.trusted({
            "method": self._method.name, "kappa": kappa, "phi": phi, "lengths": lengths,
            "success": code == Status.CONVERGED, "status": _STATUS[code],
            "iterations": self._ibuf.item(_flat.I_ITERATIONS), "error": error,
            "length_error": length_error, "position_error": position_error,
            "rotation_error": rotation_error, "criterion": self._options.criterion,
            "tol": self._options.tol, "position_tol": self._position_tol,
            "rotation_tol": self._rotation_tol,
            "first_hit": first_hit, "pose_first_hit": pose_first_hit,
            "max_bending": bending, "coiled": bending > COIL_ANGLE, "history": None,
            "actuators": actuators})


_IDENTITY = np.eye(4)
