"""``ccik.Solver``: a robot, a method and options checked once, with one solve's buffers kept.

The plain functions :func:`ccik.solve` and :func:`ccik.solve_batch` build one per call;
a control loop keeps one and calls :meth:`Solver.solve` or :meth:`Solver.step` at every
tick, which costs microseconds beyond the kernel's own work: the solve engine
(:mod:`ccik.solvers.engine`) prepares the settings, the buffers and the result's constant
fields once, and a call copies the target into a buffer and runs the same compiled solve
as every batch, so the answers are bitwise those of :func:`ccik.solve_batch`.
"""

from __future__ import annotations

import threading

import numpy as np
from numpy.typing import ArrayLike

from ccik._validation import int_option
from ccik.errors import ConcurrentUseError, InputTypeError, InvalidOptionError
from ccik.robot import Robot
from ccik.scene import Scene
from ccik.solvers.engine import CONVERGED, START_GIVEN, START_STRAIGHT, START_WARM, Engine
from ccik.solvers.methods import DEFAULT_METHOD, get_method
from ccik.solvers.options import DEFAULT_OPTIONS, SolveOptions, Task
from ccik.solvers.redundancy import Secondary, check_secondary, resolve, resolve_batch
from ccik.solvers.result import BatchResult, IKResult, Step
from ccik.solvers.solutions import distinct_solutions
from ccik.solvers.tracking import TrackResult, track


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
    scene : a :class:`ccik.Scene` whose obstacles the whole body keeps clear of by
        ``options.margin`` (lm only): every answer is clear or says it is not (lm's free
        phases step through the scene, their answers kept only when clear; its clear
        phases keep every iterate clear, from starts drawn clear), and results report
        their ``clearance``; or None.

    Everything is validated here, once; a bad robot, method, option or objective raises
    a :class:`ccik.CcikError` subclass. The solver keeps the buffers of one solve, so
    it serves one thread at a time: a call while another thread's call is solving raises
    :class:`ccik.ConcurrentUseError` (one solver per thread).
    """

    def __init__(self, robot: Robot, method: str = DEFAULT_METHOD,
                 options: SolveOptions | None = None, *, task: Task | None = None,
                 secondary: Secondary | None = None, scene: Scene | None = None) -> None:
        if not isinstance(robot, Robot):
            raise InputTypeError(f"robot must be a ccik.Robot; got {type(robot).__name__}")
        opts = DEFAULT_OPTIONS if options is None else options
        if not isinstance(opts, SolveOptions):
            raise InputTypeError(f"options must be a ccik.SolveOptions or None; got "
                                 f"{type(options).__name__}")
        opts = opts if task is None else opts.replace(task=task)
        if scene is not None and not isinstance(scene, Scene):
            raise InputTypeError(f"scene must be a ccik.Scene or None; got "
                                 f"{type(scene).__name__}")
        self._engine = Engine(robot, get_method(method), opts, scene=scene)
        self._secondary = check_secondary(secondary, robot)
        if self._secondary is not None and self._engine.scene is not None:
            raise InvalidOptionError("a secondary objective with a scene is not supported "
                                     "yet (its null-space steps do not keep clearance)")
        self._has_answer: bool = False
        self._busy = threading.Lock()  # held while solving: a second thread is refused

    @property
    def robot(self) -> Robot:
        return self._engine.robot

    @property
    def method(self) -> str:
        """The method's registered name (``"auto"`` resolves to ``"lm"``)."""
        return self._engine.method.name

    @property
    def options(self) -> SolveOptions:
        """The options, with the task set."""
        return self._engine.options

    @property
    def task(self) -> Task:
        return self._engine.options.task

    @property
    def secondary(self) -> Secondary | None:
        return self._secondary

    @property
    def scene(self) -> Scene | None:
        """The scene every answer keeps clear of (None: free space)."""
        return self._engine.scene

    def __repr__(self) -> str:
        return (f"Solver({self.robot!r}, method={self.method!r}, task={self.task!r}, "
                f"secondary={self._secondary!r})")

    # -- one target -------------------------------------------------------------------

    def target(self, target: ArrayLike) -> np.ndarray:
        """``target`` checked as one target of the task: a (4, 4) float array (a point
        (3,) for the position task becomes a transform)."""
        return self._engine.one_target(target)

    def solve(self, target: ArrayLike, kappa0: ArrayLike | None = None,
              phi0: ArrayLike | None = None, *, history: bool = False) -> IKResult:
        """Solve one target from ``kappa0``, ``phi0`` (n,) [1/length, rad] (default
        straight); as :func:`ccik.solve`, whose arguments and result it shares."""
        busy = self._enter()
        try:
            return self._solve(target, kappa0, phi0, history)
        finally:
            busy.release()

    def _solve(self, target: ArrayLike, kappa0: ArrayLike | None, phi0: ArrayLike | None,
               history: bool) -> IKResult:
        engine = self._engine
        if history is not False:
            if not isinstance(history, bool | np.bool_):
                raise InputTypeError(f"history must be True or False; got {history!r}")
            if history:
                return self._solve_batch(engine.one_target(target)[None], kappa0, phi0,
                                         True, None)[0]
        engine.put_target(target)
        if kappa0 is None and phi0 is None:
            mode = START_STRAIGHT
        else:
            engine.set_start(kappa0, phi0)
            mode = START_GIVEN
        result = engine.result(engine.run(mode))
        self._has_answer = True
        if self._secondary is not None and result.success:
            result = resolve(engine, self._secondary, result)
        return result

    def step(self, target: ArrayLike) -> Step:
        """Solve one target warm-started from this solver's previous answer (straight
        before the first): the call of a control loop following a path, returning the
        lean :class:`Step` (what a controller needs, in microseconds; :meth:`solve` gives
        the full :class:`ccik.IKResult`). lm restarts only if the warm start stalls;
        :meth:`track` solves a path known in advance without branch jumps."""
        busy = self._busy
        if not busy.acquire(False):
            raise ConcurrentUseError(_CONCURRENT)
        try:
            engine = self._engine
            engine.put_target(target)
            code = engine.run(START_WARM if self._has_answer else START_GIVEN)
            self._has_answer = True
            if self._secondary is not None and code == CONVERGED:
                # the resolved answer's own measures (the buffers hold the last trial's)
                r = resolve(engine, self._secondary, engine.result(code))
                return Step(r.kappa, r.phi, r.lengths, r.success, r.iterations,
                            r.position_error, r.rotation_error)
            return engine.step(code)
        finally:
            busy.release()

    def reset(self) -> None:
        """Forget the previous answer: the next :meth:`step` starts straight."""
        busy = self._enter()
        try:
            self._has_answer = False
            self._engine.set_start(None, None)
        finally:
            busy.release()

    # -- many targets -----------------------------------------------------------------

    def solve_batch(self, targets: ArrayLike, kappa0: ArrayLike | None = None,
                    phi0: ArrayLike | None = None, *, history: bool = False,
                    threads: int | None = None) -> BatchResult:
        """Solve N independent targets in parallel; as :func:`ccik.solve_batch`."""
        busy = self._enter()
        try:
            return self._solve_batch(targets, kappa0, phi0, history, threads)
        finally:
            busy.release()

    def _solve_batch(self, targets: ArrayLike, kappa0: ArrayLike | None,
                     phi0: ArrayLike | None, history: bool,
                     threads: int | None) -> BatchResult:
        engine = self._engine
        TD, projected = engine.checked_targets(targets)
        result = engine.solve_batch(TD, kappa0, phi0, history, threads, projected)
        if self._secondary is not None:
            result = resolve_batch(engine, self._secondary, result, TD)
        return result

    def track(self, targets: ArrayLike, kappa0: ArrayLike | None = None,
              phi0: ArrayLike | None = None) -> TrackResult:
        """Solve a path of targets in order, each warm-started from the previous answer
        (:mod:`ccik.solvers.tracking`); the next :meth:`step` starts from its last answer."""
        busy = self._enter()
        try:
            result = track(self._engine, self._secondary, targets, kappa0, phi0)
            batch = result.batch
            self._engine.remember(np.concatenate([batch.kappa[-1], batch.phi[-1],
                                                  batch.lengths[-1]]))
            self._has_answer = True
            return result
        finally:
            busy.release()

    def solve_all(self, target: ArrayLike, seeds: int = 64, *,
                  seed: int = 0) -> tuple[IKResult, ...]:
        """Distinct solutions of one target from ``seeds`` starts (the straight one and
        random ones drawn from ``seed``), least bending first: :mod:`ccik.solvers.solutions`."""
        busy = self._enter()
        try:
            return distinct_solutions(self._engine, self._secondary, self.target(target),
                                      int_option(seeds, "seeds", low=1, high=1_000_000),
                                      int_option(seed, "seed", low=0))
        finally:
            busy.release()

    def _enter(self) -> threading.Lock:
        """The solver's lock, taken; :class:`ccik.ConcurrentUseError` if another thread
        holds it."""
        if not self._busy.acquire(False):
            raise ConcurrentUseError(_CONCURRENT)
        return self._busy


_CONCURRENT = ("this ccik.Solver is solving in another thread; a solver keeps one solve's "
               "buffers, so use one solver per thread (they are cheap to build)")
