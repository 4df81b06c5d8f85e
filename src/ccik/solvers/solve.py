"""``solve`` and ``solve_batch``: the IK entry points, both running the same compiled kernel."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike

from ccik._jit import announce_compilation
from ccik._kernels.drivers.solve_batch import Outputs, Problem, solve_parallel, solve_serial
from ccik._kernels.solve.params import Settings
from ccik._validation import int_option, segment_array
from ccik.errors import InputTypeError, InvalidOptionError, ShapeError
from ccik.robot import Robot
from ccik.solvers.methods import Method
from ccik.solvers.options import SolveOptions, Task
from ccik.solvers.result import COIL_ANGLE, BatchHistory, BatchResult, IKResult, frozen
from ccik.solvers.status import Status

DEFAULT_METHOD = "auto"

# Work items per thread in the parallel kernel (load balancing).
ITEMS_PER_THREAD = 16


def solve(robot: Robot, target: ArrayLike, method: str = DEFAULT_METHOD,
          options: SolveOptions | None = None, *, task: Task | None = None,
          kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
          history: bool = False) -> IKResult:
    """Solve the IK of ``robot`` for one target.

    Parameters
    ----------
    robot : the :class:`ccik.Robot`.
    target : (4, 4) rigid transform T_D in the robot's base frame, translation in the
        robot's length unit; for the ``"position"`` task also a point (3,), and for
        ``"pointing"`` the direction is T_D's z axis (see :func:`ccik.pointing_target`).
    method : a registered method name (``ccik.method_names()``): ``"auto"`` (the
        recommended method, currently ``"lm"``), or the paper's ``"jacobian"``,
        ``"dls"`` and ``"vvl"``.
    options : a :class:`ccik.SolveOptions` (default ``SolveOptions()``: ccik's
        defaults; ``SolveOptions.paper()`` for the paper's conventions).
    task : ``"pose"``, ``"position"`` or ``"pointing"``; shorthand for
        ``options.replace(task=task)`` (default: ``options.task``, ``"pose"``).
    kappa0, phi0 : (n,) start [1/length, rad], e.g. the previous solution to warm-start
        a path; default the straight configuration (zeros).
    history : record the configuration and e_V of every iteration.

    The kernel works in lengths divided by ``robot.length_unit``, so the run does not
    depend on the unit in which the robot is described; lengths in the result are in
    the robot's unit, curvatures in its inverse. Non-convergence is reported in the
    result (``status``), never raised. A target out of reach returns the closest
    configuration found (in the task's measure, within the robot's limits) with
    ``success=False`` and the remaining errors.
    """
    from ccik.solvers.solver import Solver

    return Solver(robot, method, options, task=task).solve(target, kappa0, phi0,
                                                           history=history)


def solve_batch(robot: Robot, targets: ArrayLike, method: str = DEFAULT_METHOD,
                options: SolveOptions | None = None, *, task: Task | None = None,
                kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
                history: bool = False, threads: int | None = None) -> BatchResult:
    """Solve the IK of ``robot`` for N targets in parallel.

    ``targets`` is (N, 4, 4) (for the ``"position"`` task also (N, 3)); ``kappa0``,
    ``phi0`` are (n,) shared or (N, n) per target. ``threads`` caps numba's threads for
    this call (default: all of numba's). Other arguments as in :func:`solve`. A
    target's result is bitwise identical to :func:`solve` on it alone, whatever N, its
    position and the thread count. History costs O(N * max_iter) memory.
    """
    from ccik.solvers.solver import Solver

    return Solver(robot, method, options, task=task).solve_batch(
        targets, kappa0, phi0, history=history, threads=threads)


_POINT_SHAPES = {"pose": ("", ""), "pointing": ("", ""), "position": (" or (3,)", " or (N, 3)")}


def start_configurations(robot: Robot, n_targets: int, uses_virtual_lengths: bool,
                         options: SolveOptions, kappa0: ArrayLike | None,
                         phi0: ArrayLike | None) -> np.ndarray:
    """Start configurations ``x0`` (N, 3n); lengths at ``vvl.length_ratio * L`` for
    methods with virtual lengths, else at L."""
    n = robot.n_segments
    x0 = np.zeros((n_targets, 3 * n))
    for name, value, col in (("kappa0", kappa0, 0), ("phi0", phi0, n)):
        if value is None:
            continue
        arr = segment_array(value, name, n)
        if arr.shape not in ((n,), (n_targets, n)):
            raise ShapeError(f"{name} must have shape ({n},) or ({n_targets}, {n}); "
                             f"got shape {arr.shape}")
        x0[:, col:col + n] = arr
    ratio = options.vvl.length_ratio if uses_virtual_lengths else 1.0
    x0[:, 2 * n:] = ratio * robot.lengths
    return x0


def batch_with_settings(robot: Robot, TD: np.ndarray, method: Method,
                        opts: SolveOptions, settings: Settings, kappa0: ArrayLike | None,
                        phi0: ArrayLike | None, history: bool,
                        threads: int | None) -> BatchResult:
    """Check the run's arguments, run the kernel on every target of ``TD`` (targets as
    transforms, :func:`ccik.solvers.targets.as_targets`) with ``settings``
    (``opts.kernel_settings(robot, method)``), return the batch result."""
    if TD.ndim != 3:
        raise ShapeError(f"targets must have shape (N, 4, 4){_POINT_SHAPES[opts.task][1]}; "
                         f"got shape {TD.shape}")
    if threads is not None:
        threads = int_option(threads, "threads", low=1)
    if not isinstance(history, bool | np.bool_):
        raise InputTypeError(f"history must be True or False; got {history!r}")
    n = robot.n_segments
    N = TD.shape[0]
    T = len(opts.recorded_tols)
    if history:
        _check_history_memory(N, opts.max_iter, n)
    problem = Problem(robot.lengths, np.ascontiguousarray(TD),
                      start_configurations(robot, N, method.uses_virtual_lengths, opts,
                                           kappa0, phi0))
    out = Outputs(np.empty((N, 3 * n)), np.empty((N, T), dtype=np.int64),
                  np.empty((N, T), dtype=np.int64),
                  np.empty((N, opts.max_iter + 1, 3 * n + 1)) if history
                  else np.empty((1, 0, 3 * n + 1)),
                  np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64), np.empty((N, 4)))
    if N == 1:
        announce_compilation(solve_serial, "the IK solver")
        solve_serial(problem, settings, out)
    elif N > 1:
        announce_compilation(solve_parallel, "the parallel IK solver")
        previous = numba.get_num_threads()
        limit = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
        use = previous if threads is None else min(threads, limit)
        numba.set_num_threads(use)
        try:
            solve_parallel(problem, settings, out, min(N, use * ITEMS_PER_THREAD))
        finally:
            numba.set_num_threads(previous)
    return batch_result(robot, method.name, opts, out, history)


def batch_result(robot: Robot, method: str, opts: SolveOptions, out: Outputs,
                 history: bool) -> BatchResult:
    """The frozen :class:`BatchResult` of the kernel's outputs ``out``."""
    n = robot.n_segments
    x = out.x
    kappa, phi, lengths = x[:, :n], x[:, n:2 * n], x[:, 2 * n:]
    max_bending = np.abs(kappa * lengths).max(axis=1) if len(x) else np.empty(0)
    batch_history = None
    if history:
        h = out.history
        batch_history = BatchHistory(frozen(h[:, :, :n]), frozen(h[:, :, n:2 * n]),
                                     frozen(h[:, :, 2 * n:3 * n]), frozen(h[:, :, 3 * n]))
    position_tol, rotation_tol = opts.success_tolerances(robot)
    m = out.measures
    return BatchResult(
        method=method, criterion=opts.criterion, tol=opts.tol, tols=opts.recorded_tols,
        position_tol=position_tol, rotation_tol=rotation_tol,
        kappa=frozen(kappa), phi=frozen(phi), lengths=frozen(lengths),
        success=frozen(out.status == Status.CONVERGED), status=frozen(out.status),
        iterations=frozen(out.iterations), error=frozen(m[:, 0].copy()),
        length_error=frozen(m[:, 1].copy()), position_error=frozen(m[:, 2].copy()),
        rotation_error=frozen(m[:, 3].copy()), max_bending=frozen(max_bending),
        coiled=frozen(max_bending > COIL_ANGLE), first_hit=frozen(out.first_hit),
        pose_first_hit=frozen(out.pose_first_hit), history=batch_history,
        actuators=None if robot.routing is None
        else frozen(robot.routing.lengths(kappa, phi, lengths)))


def _check_history_memory(N: int, max_iter: int, n: int) -> None:
    """Refuse a history larger than the machine's memory, saying how large it would be."""
    import os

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
