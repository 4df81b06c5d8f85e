"""The solve engine: the one place between Python and the compiled IK kernel.

An :class:`Engine` is one robot, one method and one set of options, checked once. It
builds what the kernel is told (:func:`kernel_settings`: the problem, the options and
the method), owns the buffers of one solve (two flat buffers, so a call unboxes two
arrays: :mod:`ccik._kernels.drivers.solve_flat`), runs the kernel on one target or on a
batch (the same compiled entry, in chunks on ccik's thread pool: :mod:`ccik._threads`),
and builds the frozen results from the kernel's outputs, whose measures are named once,
in :data:`MEASURES`.

:class:`ccik.Solver`, :func:`ccik.solve`, :func:`ccik.solve_batch`, tracking,
redundancy resolution and :func:`ccik.solve_all` use this interface only; nothing else
touches the kernel's buffers. An engine keeps one solve's buffers, so it serves one
thread at a time.
"""

from __future__ import annotations

import os
from collections import namedtuple
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ccik._jit import compiling
from ccik._kernels.drivers import solve_flat as _flat
from ccik._kernels.geometry.clearance import N_OBSTACLE
from ccik._kernels.solve import convergence as _bounds
from ccik._kernels.solve import params as _layout
from ccik._kernels.solve.variants import Variant, describe
from ccik._kernels.solve.variants import variant as needed_variant
from ccik._kernels.solve.workspace import workspace_size
from ccik._threads import SOLVES_SERIAL_BELOW, run_batch
from ccik._validation import (
    MAX_START_BENDING,
    RIGID_TOLERANCE,
    bending_within_range,
    int_option,
    project_rotations,
    segment_array,
)
from ccik.errors import InputTypeError, InvalidOptionError, InvalidTransformError, ShapeError
from ccik.robot import MAX_TARGET_DISTANCE, Robot
from ccik.scene import Scene
from ccik.solvers.methods import Method
from ccik.solvers.options import TASKS, SolveOptions
from ccik.solvers.result import (
    COIL_ANGLE,
    BatchHistory,
    BatchResult,
    IKResult,
    Step,
    frozen,
    hits_mapping,
)
from ccik.solvers.status import Status
from ccik.solvers.targets import as_targets

Outputs = namedtuple("Outputs",
                     "x first_hit pose_first_hit history status iterations measures")
"""Arrays filled per target: ``x`` (N, 3n); ``first_hit``, ``pose_first_hit`` (N, T);
``history`` (N, max_iter + 1, 3n + 1) or (N, 0, 3n + 1) for none; ``status``,
``iterations`` (N,); ``measures`` (N, 4) = [e_V, length, position, rotation errors]."""

MEASURES = ("error", "length_error", "position_error", "rotation_error")
"""The result measures in the kernel's order (a row of ``Outputs.measures``; the flat
buffer's measures add the largest bending angle |kappa_i l_i| after them)."""
_ERROR, _LENGTH, _POSITION, _ROTATION, _BENDING = range(5)

START_GIVEN = _flat.START_GIVEN
"""Start mode: from the start configuration set last (:meth:`Engine.set_start`)."""
START_STRAIGHT = _flat.START_STRAIGHT
"""Start mode: straight (zero curvatures and planes, the method's start lengths)."""
START_WARM = _flat.START_WARM
"""Start mode: from the previous answer (a path's warm start)."""

# looked up once: a control loop's every tick passes here
_solve_flat = _flat.solve_flat
_I_START, _I_STATUS, _NOT_RIGID = _flat.I_START, _flat.I_STATUS, _flat.NOT_RIGID
_FLOAT64 = np.dtype(np.float64)
_STATUS = {int(s): s for s in Status}
CONVERGED = int(Status.CONVERGED)
_COLLISION = int(Status.COLLISION)
"""The status code of a success, as a plain int (cheaper to compare than the enum)."""
_IDENTITY = np.eye(4)
_COMPILED: set[Variant] = set()
"""The solver's variants called in this process (compiled or loaded from the cache)."""
_POINT_SHAPES = {"pose": ("", ""), "pointing": ("", ""), "position": (" or (3,)", " or (N, 3)")}


def kernel_settings(robot: Robot, options: SolveOptions, method: Method,
                    scene: Scene | None = None) -> _layout.Settings:
    """What the kernel is told about a solve: the method's id, the options and the
    robot's facts (its length unit, whether it is limited, whether lengths are free) in
    the ``PARAM_*`` layout, the convergence thresholds, the robot's limit arrays and the
    scene's obstacles (kernel units; a scene makes the solve limited: its clearance is
    kept with the limits)."""
    method.check(robot)
    obstacles = np.zeros((0, N_OBSTACLE)) if scene is None else scene.kernel_rows(
        robot.length_unit)
    if len(obstacles) and method.name != "lm":
        raise InvalidOptionError(
            f"method {method.name!r} does not keep clearance from a scene (the paper's "
            f"methods have no constraints); use method 'lm' (or 'auto')")
    p = np.zeros(_layout.N_PARAMS)
    # the options
    p[_layout.PARAM_MAX_ITER] = options.max_iter
    p[_layout.PARAM_BETA] = options.beta
    p[_layout.PARAM_RCOND] = options.rcond
    p[_layout.PARAM_DAMPING] = options.dls.damping
    p[_layout.PARAM_MAIN_TOL] = options.recorded_tols.index(options.tol)
    p[_layout.PARAM_BEST] = float(options.best_iterate)
    p[_layout.PARAM_CANONICAL] = float(options.canonical)
    p[_layout.PARAM_COIL_SUCCESS] = float(options.coiled_success)
    p[_layout.PARAM_LM_SEED] = options.lm.seed
    p[_layout.PARAM_LM_PATIENCE] = options.lm.patience
    p[_layout.PARAM_LM_BENDING_LIMIT] = options.lm.bending_limit
    p[_layout.PARAM_LM_SCALE] = options.lm.scale
    p[_layout.PARAM_LM_FLOOR] = options.lm.floor
    p[_layout.PARAM_LM_RESTART_RANGE] = options.lm.restart_range
    p[_layout.PARAM_LM_POLISH] = options.lm.polish
    p[_layout.PARAM_TASK] = TASKS[options.task]
    p[_layout.PARAM_WEIGHT_ROTATION] = options.rotation_weight
    p[_layout.PARAM_WEIGHT_POSITION] = options.position_weight
    # the problem: the robot's facts
    p[_layout.PARAM_LENGTH_UNIT] = robot.length_unit
    p[_layout.PARAM_LIMITED] = float(robot.has_limits or len(obstacles) > 0)
    p[_layout.PARAM_FREE_LENGTHS] = float(bool(robot.extensible.any()))
    p[_layout.PARAM_MARGIN] = options.margin / robot.length_unit
    seg, matrix, bounds, gram = robot.kernel_limits
    return _layout.Settings(method.kernel_id, p, options.thresholds(robot), seg, matrix,
                            bounds, gram, obstacles)


class Prepared(NamedTuple):
    """What every engine of one robot, method and options shares, built once
    (:func:`prepared`): the kernel's settings, the flat buffers filled with them (each
    engine copies them), and the facts the results report. Shared: read only."""

    settings: _layout.Settings
    start_lengths: np.ndarray
    success_tolerances: tuple[float | None, float | None]
    length_bound: float
    farthest: float
    workspace: int
    variant: Variant
    at: _flat.FlatLayout
    fbuf: np.ndarray
    ibuf: np.ndarray
    hit_maps: dict[tuple[int, ...], tuple[Mapping[float, int | None],
                                          Mapping[float, int | None]]]


_PREPARED: dict[tuple[int, int, int, int],
                tuple[Robot, Method, SolveOptions, Scene | None, Prepared]] = {}
_PREPARED_MAX = 64


def prepared(robot: Robot, method: Method, options: SolveOptions,
             scene: Scene | None = None) -> Prepared:
    """The :class:`Prepared` part of an engine for ``robot``, ``method`` and ``options``:
    built on first use and kept for the same three objects (robots, methods and options
    are immutable; the cache holds them, so their ids stay theirs), so that
    :func:`ccik.solve`, which builds an engine per call, checks and lays out a problem
    once, not at every call. Raises if the method cannot solve the robot."""
    key = (id(robot), id(method), id(options), id(scene))
    found = _PREPARED.get(key)
    if found is not None and found[0] is robot and found[1] is method \
            and found[2] is options and found[3] is scene:
        return found[4]
    ready = _prepare(robot, method, options, scene)
    if len(_PREPARED) >= _PREPARED_MAX:
        _PREPARED.clear()
    _PREPARED[key] = (robot, method, options, scene, ready)
    return ready


def _prepare(robot: Robot, method: Method, options: SolveOptions,
             scene: Scene | None) -> Prepared:
    settings = kernel_settings(robot, options, method, scene)
    n = robot.n_segments
    start_lengths = (options.vvl.length_ratio if method.uses_virtual_lengths
                     else 1.0) * robot.lengths
    method_id, params, thresholds, seg, matrix, bounds, gram, obstacles = settings
    T = thresholds.shape[0]
    K = matrix.shape[0]
    M = obstacles.shape[0]
    at = _flat.layout(n, T, K, M)
    workspace = workspace_size(method_id, n, bool(params[_layout.PARAM_FREE_LENGTHS]), K, M)
    f = np.zeros(at.workspace + workspace)
    for start, part in ((0, params), (at.thresholds, thresholds), (at.segments, seg),
                        (at.matrix, matrix), (at.bounds, bounds), (at.gram, gram),
                        (at.obstacles, obstacles), (at.lengths, robot.lengths),
                        (at.straight, start_lengths)):
        f[start:start + part.size] = part.ravel()
    f[at.check] = RIGID_TOLERANCE
    farthest = MAX_TARGET_DISTANCE * robot.total_length
    f[at.check + 5] = farthest
    i = np.zeros(_flat.I_HITS + 2 * T, dtype=np.int64)
    i[_flat.I_METHOD], i[_flat.I_N], i[_flat.I_T], i[_flat.I_K] = method_id, n, T, K
    i[_flat.I_M] = M
    length_bound = float(thresholds[int(params[_layout.PARAM_MAIN_TOL]),
                                    _bounds.BOUND_LENGTHS])
    return Prepared(settings, start_lengths, options.success_tolerances(robot),
                    length_bound, farthest, workspace, needed_variant(settings), at, f, i,
                    {})


class Engine:
    """The kernel's buffers, calls and results for one robot, method and options.

    ``method`` is a registered :class:`~ccik.solvers.methods.Method`; ``options`` are
    taken as given (their task set). Raises if the method cannot solve the robot.
    ``variant`` forces a compiled variant of the solver other than the one the settings
    need (:mod:`ccik._kernels.solve.variants`; tests and benchmarks: the general
    ``(True, True)`` solves everything). ``scene``: the :class:`ccik.Scene` whose
    clearance (``options.margin``) every answer keeps (lm only).
    """

    def __init__(self, robot: Robot, method: Method, options: SolveOptions,
                 variant: Variant | None = None, scene: Scene | None = None) -> None:
        self.robot = robot
        self.method = method
        self.options = options
        self.scene = None if scene is None or len(scene) == 0 else scene
        """The scene whose clearance every answer keeps, or None."""
        ready = prepared(robot, method, options, self.scene)
        self.settings = ready.settings
        self.n = n = robot.n_segments
        self.start_lengths = ready.start_lengths
        """Lengths (n,) every straight start takes: ``vvl.length_ratio * L`` for methods
        with virtual lengths, else L (shared between engines: read only)."""
        self.tols = options.recorded_tols
        self.position_tol, self.rotation_tol = ready.success_tolerances
        self.length_bound = ready.length_bound
        """The success criterion's bound on ``max |l - L|`` [length]."""
        self.workspace = ready.workspace
        """The length of one solve's workspace (the buffer's last part)."""
        self.farthest = ready.farthest
        """The farthest target coordinate from the base the solver takes [length]."""
        self._point = options.task == "position"
        self._compiled = False
        self._hit_maps = ready.hit_maps
        needed = ready.variant
        if variant is not None and any(need and not given
                                       for need, given in zip(needed, variant, strict=True)):
            raise ValueError(f"variant {variant} leaves out what these settings need "
                             f"({needed})")
        self.variant = needed if variant is None else variant
        """The compiled variant this engine runs (:mod:`ccik._kernels.solve.variants`)."""
        f = ready.fbuf.copy()
        i = ready.ibuf.copy()
        at = ready.at
        self._fbuf, self._ibuf = f, i
        self._target = f[at.target:at.target + 16].reshape(4, 4)
        self._start = f[at.start:at.start + 3 * n]
        self._x = f[at.x:at.x + 3 * n]
        self._measures = f[at.measures:at.measures + len(MEASURES) + 1]
        self._hits = i[_flat.I_HITS:]
        self._T = ready.settings.thresholds.shape[0]
        self._projected = False  # the target in the buffer had its rotation projected
        self._start[2 * n:] = self.start_lengths

    # -- one target: the flat buffers --------------------------------------------------

    def one_target(self, target: ArrayLike) -> np.ndarray:
        """``target`` checked as one target of the task: a (4, 4) float array."""
        TD = as_targets(target, "target", self.options.task, 2)
        if TD.shape != (4, 4):
            extra = " or (3,)" if self._point else ""
            raise ShapeError(f"target must have shape (4, 4){extra}; got shape {TD.shape} "
                             f"(use solve_batch for several targets)")
        self.within_reach(TD[None], "target")
        self._projected = bool(project_rotations(TD))
        return TD

    def within_reach(self, TD: np.ndarray, name: str) -> None:
        """Refuse targets (N, 4, 4) with a coordinate farther than :attr:`farthest` from
        the base, naming the first."""
        far = np.abs(TD[:, :3, 3]).max(axis=1) > self.farthest if len(TD) else np.empty(0)
        if far.any():
            i = int(np.argmax(far))
            at = f"{name}[{i}]" if name == "targets" else name
            raise InvalidTransformError(
                f"{at} lies {np.abs(TD[i, :3, 3]).max():.3g} from the base, more than "
                f"{MAX_TARGET_DISTANCE:g} robot lengths ({self.farthest:.3g}): the solver's "
                f"errors would not be meaningful in double precision; check the target's "
                f"unit (the robot's lengths are {self.robot.lengths.tolist()})")

    def put_target(self, target: ArrayLike) -> None:
        """Copy one target into the buffer (a point (3,) for the position task)."""
        if isinstance(target, np.ndarray) and target.dtype is _FLOAT64:
            if target.shape == (4, 4):  # checked by the kernel (see run)
                self._target[...] = target
                self._projected = False
                return
            if target.shape == (3,) and self._point:
                self._target[...] = _IDENTITY
                self._target[:3, 3] = target
                self._projected = False
                return
        self._target[...] = self.one_target(target)

    def set_start(self, kappa0: ArrayLike | None, phi0: ArrayLike | None) -> None:
        """The start of :data:`START_GIVEN`: ``kappa0``, ``phi0`` (n,) [1/length, rad]
        (None: zeros), at the method's start lengths; checked."""
        n = self.n
        for name, value, col in (("kappa0", kappa0, 0), ("phi0", phi0, n)):
            if value is None:
                self._start[col:col + n] = 0.0
                continue
            arr = segment_array(value, name, n)
            if arr.shape != (n,):
                raise ShapeError(f"{name} must have shape ({n},); got shape {arr.shape}")
            self._start[col:col + n] = arr
        self._start[2 * n:] = self.start_lengths
        if kappa0 is not None:
            bending_within_range(self._start[:n], self.start_lengths, "kappa0",
                                 MAX_START_BENDING)

    def start(self) -> np.ndarray:
        """A copy of the start configuration (3n,) of :data:`START_GIVEN`."""
        return self._start.copy()

    def remember(self, x: ArrayLike) -> None:
        """Make the configuration ``x`` (3n,) the answer :data:`START_WARM` starts from."""
        self._x[:] = x

    def run(self, mode: int) -> int:
        """Solve the target in the buffer from the start mode ``mode``
        (:data:`START_GIVEN`, :data:`START_STRAIGHT`, :data:`START_WARM`); returns the
        status code. A target that is not a rigid transform raises, saying why."""
        ibuf = self._ibuf
        ibuf[_I_START] = mode
        limited, paper, scene = self.variant
        if self._compiled:
            _solve_flat(self._fbuf, ibuf, limited, paper, scene)
        else:
            self._compile(self._fbuf, ibuf)
        code: int = ibuf.item(_I_STATUS)
        if code == _NOT_RIGID:  # raises, saying what is wrong, or projects a near-rotation
            self._target[...] = self.one_target(self._target.copy())
            _solve_flat(self._fbuf, ibuf, limited, paper, scene)
            code = ibuf.item(_I_STATUS)
            if code == _NOT_RIGID:  # pragma: no cover - the checks above refuse it
                raise ShapeError("target must be a finite rigid transform")
        return code

    def _compile(self, fbuf: np.ndarray, ibuf: np.ndarray) -> None:
        """The first call of this engine's variant: announced when it compiles."""
        args = (fbuf, ibuf, *self.variant)
        if self.variant in _COMPILED:  # by another engine of this process
            _solve_flat(*args)
        else:
            with compiling(_solve_flat, f"the IK solver: {describe(self.variant)}", args):
                _solve_flat(*args)
            _COMPILED.add(self.variant)
        self._compiled = True

    def solve_from(self, kappa: np.ndarray, phi: np.ndarray) -> IKResult:
        """The target in the buffer solved from ``kappa``, ``phi`` (n,), unchecked."""
        n = self.n
        self._start[:n] = kappa
        self._start[n:2 * n] = phi
        self._start[2 * n:] = self.start_lengths
        return self.result(self.run(START_GIVEN))

    def target_in_buffer(self) -> np.ndarray:
        """The target (4, 4) in the buffer (a view: the next :meth:`put_target` changes it)."""
        return self._target

    def load(self, x: np.ndarray, first_hit: np.ndarray, pose_first_hit: np.ndarray,
             iterations: int, measures: np.ndarray) -> None:
        """Make a converged answer found outside :meth:`run` (redundancy resolution) the
        last run's: ``x`` (3n,), its first hits (T,) each, iterations and the
        :data:`MEASURES` (4,); :meth:`result` then builds it, and it is the next warm start."""
        n = self.n
        T = self._T
        self._x[:] = x
        self._hits[:T] = first_hit
        self._hits[T:2 * T] = pose_first_hit
        self._ibuf[_flat.I_ITERATIONS] = iterations
        self._measures[:_BENDING] = measures
        self._measures[_BENDING] = float(np.abs(x[:n] * x[2 * n:]).max())

    def answer(self) -> np.ndarray:
        """A read-only copy of the last answer ``[kappa, phi, lengths]`` (3n,)."""
        x = self._x.copy()
        x.setflags(write=False)
        return x

    def step(self, code: int) -> Step:
        """The lean :class:`~ccik.solvers.result.Step` of the last run (status ``code``)."""
        x = self._x.copy()  # as answer(), inlined: a control loop's every tick
        x.setflags(write=False)
        n = self.n
        m = self._measures.tolist()
        return Step(x[:n], x[n:2 * n], x[2 * n:], code == CONVERGED,
                    self._ibuf.item(_flat.I_ITERATIONS), m[_POSITION], m[_ROTATION])

    def result(self, code: int) -> IKResult:
        """The frozen :class:`ccik.IKResult` of the last run (status ``code``)."""
        x = self.answer()
        n = self.n
        kappa, phi, lengths = x[:n], x[n:2 * n], x[2 * n:]
        error, length_error, position_error, rotation_error, bending = self._measures.tolist()
        first_hit, pose_first_hit = self._hit_mappings()
        routing = self.robot.routing
        actuators = None
        if routing is not None:
            actuators = routing.lengths(kappa, phi, lengths)
            actuators.flags.writeable = False
        clearance = None
        if self.scene is not None:
            clearance = float(self.robot.clearance(kappa, phi, lengths,
                                                   scene=self.scene).min())
            if code == CONVERGED and clearance < self.options.margin:  # never: kept
                code = _COLLISION  # pragma: no cover - the kernel converges only clear
        return IKResult.trusted({
            "method": self.method.name, "kappa": kappa, "phi": phi, "lengths": lengths,
            "success": code == CONVERGED, "status": _STATUS[code],
            "iterations": self._ibuf.item(_flat.I_ITERATIONS), "error": error,
            "length_error": length_error, "position_error": position_error,
            "rotation_error": rotation_error, "criterion": self.options.criterion,
            "tol": self.options.tol, "position_tol": self.position_tol,
            "rotation_tol": self.rotation_tol,
            "first_hit": first_hit, "pose_first_hit": pose_first_hit,
            "max_bending": bending, "coiled": bending > COIL_ANGLE, "history": None,
            "actuators": actuators, "physical": length_error < self.length_bound,
            "projected": self._projected, "clearance": clearance})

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
            found = self._hit_maps[key] = (hits_mapping(self.tols, list(key[:T])),
                                           hits_mapping(self.tols, list(key[T:])))
        return found

    # -- many targets ------------------------------------------------------------------

    def targets(self, targets: ArrayLike) -> np.ndarray:
        """``targets`` checked as N targets of the task: (N, 4, 4) float, near-rotations
        projected onto rotations (:meth:`checked_targets`)."""
        return self.checked_targets(targets)[0]

    def checked_targets(self, targets: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(TD, projected)``: ``targets`` checked as N targets of the task, (N, 4, 4)
        float, and (N,) which had a near-rotation projected onto the nearest rotation."""
        TD = as_targets(targets, "targets", self.options.task, 3)
        if TD.ndim != 3:
            raise ShapeError(f"targets must have shape (N, 4, 4)"
                             f"{_POINT_SHAPES[self.options.task][1]}; got shape {TD.shape}")
        self.within_reach(TD, "targets")
        projected = project_rotations(TD)
        projected.flags.writeable = False
        return TD, projected

    def starts(self, n_targets: int, kappa0: ArrayLike | None,
               phi0: ArrayLike | None) -> np.ndarray:
        """Start configurations (N, 3n) from ``kappa0``, ``phi0`` ((n,) shared or (N, n);
        None: zeros), at the method's start lengths; checked."""
        n = self.n
        x0 = np.zeros((n_targets, 3 * n))
        for name, value, col in (("kappa0", kappa0, 0), ("phi0", phi0, n)):
            if value is None:
                continue
            arr = segment_array(value, name, n)
            if arr.shape not in ((n,), (n_targets, n)):
                raise ShapeError(f"{name} must have shape ({n},) or ({n_targets}, {n}); "
                                 f"got shape {arr.shape}")
            x0[:, col:col + n] = arr
        x0[:, 2 * n:] = self.start_lengths
        if kappa0 is not None:
            bending_within_range(x0[:, :n], self.start_lengths, "kappa0", MAX_START_BENDING)
        return x0

    def outputs(self, n_targets: int, history: bool = False) -> Outputs:
        """Empty kernel outputs for ``n_targets`` targets."""
        n, T = self.n, self._T
        N = n_targets
        return Outputs(np.empty((N, 3 * n)), np.empty((N, T), dtype=np.int64),
                       np.empty((N, T), dtype=np.int64),
                       np.empty((N, self.options.max_iter + 1, 3 * n + 1)) if history
                       else np.empty((N, 0, 3 * n + 1)),
                       np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64),
                       np.empty((N, len(MEASURES))))

    def solve_batch(self, TD: np.ndarray, kappa0: ArrayLike | None, phi0: ArrayLike | None,
                    history: bool, threads: int | None,
                    projected: np.ndarray | None = None) -> BatchResult:
        """Solve every target of ``TD`` (:meth:`targets`) on ccik's thread pool (at most
        ``threads``; a small batch on the calling thread: :mod:`ccik._threads`); the
        batch result."""
        if threads is not None:
            threads = int_option(threads, "threads", low=1)
        if not isinstance(history, bool | np.bool_):
            raise InputTypeError(f"history must be True or False; got {history!r}")
        N = TD.shape[0]
        if history:
            _check_history_memory(N, self.options.max_iter, self.n)
        n, T = self.n, self._T
        H = self.options.max_iter + 1 if history else 0
        (tg, s0, xo, me, hi, f_end), (fh, ph, st, it, i_end) = _flat.batch_offsets(N, n, T, H)
        bf = np.empty(f_end)
        bi = np.empty(i_end, dtype=np.int64)
        bf[tg:s0] = np.ascontiguousarray(TD).ravel()
        bf[s0:xo] = self.starts(N, kappa0, phi0).ravel()
        out = Outputs(bf[xo:me].reshape(N, 3 * n), bi[fh:ph].reshape(N, T),
                      bi[ph:st].reshape(N, T), bf[hi:f_end].reshape(N, H, 3 * n + 1),
                      bi[st:it], bi[it:i_end], bf[me:hi].reshape(N, len(MEASURES)))
        ibuf = self._ibuf.copy()
        ibuf[_flat.I_BATCH] = N
        ibuf[_flat.I_HISTORY] = H
        ibuf[_flat.I_BATCH_F] = bf.ctypes.data
        ibuf[_flat.I_BATCH_I] = bi.ctypes.data
        fbuf = self._fbuf
        limited, paper, scene = self.variant

        def chunk(start: int, stop: int, step: int) -> None:
            mine = ibuf.copy()
            mine[_flat.I_FROM], mine[_flat.I_TO], mine[_flat.I_STEP] = start, stop, step
            _solve_flat(fbuf, mine, limited, paper, scene)

        if not self._compiled:
            empty = ibuf.copy()
            empty[_flat.I_FROM], empty[_flat.I_TO], empty[_flat.I_STEP] = 0, 0, 1
            self._compile(fbuf, empty)
        if N:
            run_batch(chunk, (), N, threads, "the IK solver", SOLVES_SERIAL_BELOW,
                      round_robin=True)
        return self.batch_result(out, bool(history), projected)

    def rows(self, n_targets: int) -> ResultRows:
        """An empty batch of ``n_targets`` rows filled one by one (a path's answers)."""
        return ResultRows(self, self.outputs(n_targets))

    def batch_result(self, out: Outputs, history: bool = False,
                     projected: np.ndarray | None = None) -> BatchResult:
        """The frozen :class:`ccik.BatchResult` of the kernel's outputs ``out``
        (``projected``: (N,) targets whose rotation was projected, if known)."""
        n = self.n
        x = out.x
        kappa, phi, lengths = x[:, :n], x[:, n:2 * n], x[:, 2 * n:]
        max_bending = np.abs(kappa * lengths).max(axis=1) if len(x) else np.empty(0)
        batch_history = None
        if history:
            h = out.history
            batch_history = BatchHistory(frozen(h[:, :, :n]), frozen(h[:, :, n:2 * n]),
                                         frozen(h[:, :, 2 * n:3 * n]), frozen(h[:, :, 3 * n]))
        measures = {name: frozen(out.measures[:, k].copy()) for k, name in enumerate(MEASURES)}
        opts = self.options
        routing = self.robot.routing
        status = out.status
        clearance = None
        if self.scene is not None:
            clearance = self.robot.clearance(kappa, phi, lengths, scene=self.scene).min(
                axis=-1) if len(x) else np.empty(0)
            kept = (status != CONVERGED) | (clearance >= opts.margin)
            if not kept.all():  # pragma: no cover - the kernel converges only clear
                status = np.where(kept, status, _COLLISION)
            clearance = frozen(np.ascontiguousarray(clearance))
        return BatchResult(
            method=self.method.name, criterion=opts.criterion, tol=opts.tol,
            tols=self.tols, position_tol=self.position_tol, rotation_tol=self.rotation_tol,
            kappa=frozen(kappa), phi=frozen(phi), lengths=frozen(lengths),
            success=frozen(status == Status.CONVERGED), status=frozen(status),
            iterations=frozen(out.iterations), **measures, max_bending=frozen(max_bending),
            coiled=frozen(max_bending > COIL_ANGLE), first_hit=frozen(out.first_hit),
            pose_first_hit=frozen(out.pose_first_hit),
            physical=frozen(measures["length_error"] < self.length_bound),
            history=batch_history, projected=projected,
            actuators=None if routing is None
            else frozen(routing.lengths(kappa, phi, lengths)), clearance=clearance)


class ResultRows:
    """Rows of a batch result filled one at a time: from the engine's last run
    (:meth:`take`) or from a result (:meth:`put`); :meth:`result` freezes them."""

    def __init__(self, engine: Engine, out: Outputs) -> None:
        self._engine = engine
        self._out = out

    @property
    def x(self) -> np.ndarray:
        """The configurations (N, 3n) filled so far (read-only view)."""
        view: np.ndarray = self._out.x.view()
        view.flags.writeable = False
        return view

    def take(self, k: int, code: int) -> None:
        """Row k from the engine's last run (status ``code``), without building a result."""
        e, out, T = self._engine, self._out, self._engine._T
        out.x[k] = e._x
        out.first_hit[k] = e._hits[:T]
        out.pose_first_hit[k] = e._hits[T:2 * T]
        out.status[k] = code
        out.iterations[k] = e._ibuf[_flat.I_ITERATIONS]
        out.measures[k] = e._measures[:len(MEASURES)]

    def put(self, k: int, result: IKResult) -> None:
        """Row k from ``result``."""
        out, n = self._out, self._engine.n
        out.x[k, :n] = result.kappa
        out.x[k, n:2 * n] = result.phi
        out.x[k, 2 * n:] = result.lengths
        tols = self._engine.tols
        out.first_hit[k] = [-1 if (h := result.first_hit[t]) is None else h for t in tols]
        out.pose_first_hit[k] = [-1 if (h := result.pose_first_hit[t]) is None else h
                                 for t in tols]
        out.status[k] = int(result.status)
        out.iterations[k] = result.iterations
        out.measures[k] = [getattr(result, name) for name in MEASURES]

    def result(self) -> BatchResult:
        """The frozen batch result of the rows."""
        return self._engine.batch_result(self._out)


def _check_history_memory(N: int, max_iter: int, n: int) -> None:
    """Refuse a history larger than the machine's memory, saying how large it would be."""
    need = 8 * N * (max_iter + 1) * (3 * n + 1)
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return
    if need > total:
        raise InvalidOptionError(
            f"history=True for {N:,} target(s) of {n} segment(s) with max_iter {max_iter:,} "
            f"needs {need / 2**30:,.1f} GiB (8 bytes x targets x (max_iter + 1) x (3n + 1)); "
            f"this machine has {total / 2**30:,.1f} GiB. Lower max_iter, solve fewer targets "
            f"at a time, or drop history")
