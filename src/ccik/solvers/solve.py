"""``solve`` and ``solve_batch``: the IK entry points, both running the same compiled kernel."""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
from numpy.typing import ArrayLike

from ccik._jit import announce_compilation
from ccik._kernels.solve_batch import solve_parallel, solve_serial
from ccik._validation import int_option, segment_array, transforms
from ccik.errors import InputTypeError, ShapeError
from ccik.robot import Robot
from ccik.solvers.options import (
    DEFAULT_BENDING_LIMIT,
    DEFAULT_BEST_ITERATE,
    DEFAULT_BETA,
    DEFAULT_CANONICAL,
    DEFAULT_CRITERION,
    DEFAULT_DAMPING,
    DEFAULT_LENGTH_RATIO,
    DEFAULT_LM_FLOOR,
    DEFAULT_LM_SCALE,
    DEFAULT_MAX_ITER,
    DEFAULT_PATIENCE,
    DEFAULT_RCOND,
    DEFAULT_RESTART_RANGE,
    DEFAULT_SEED,
    DEFAULT_TOL,
    SolveOptions,
    solve_options,
)
from ccik.solvers.result import (
    COIL_ANGLE,
    BatchHistory,
    BatchResult,
    IKHistory,
    IKResult,
    frozen,
    hits_mapping,
)
from ccik.solvers.status import Status

DEFAULT_METHOD = "auto"

# Work items per thread in the parallel kernel (load balancing).
ITEMS_PER_THREAD = 16


def solve(robot: Robot, target: ArrayLike, method: str = DEFAULT_METHOD, *,
          kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
          beta: float = DEFAULT_BETA, damping: float = DEFAULT_DAMPING,
          length_ratio: float = DEFAULT_LENGTH_RATIO, max_iter: int = DEFAULT_MAX_ITER,
          tol: float = DEFAULT_TOL, tols: Sequence[float] | None = None,
          history: bool = False, rcond: float = DEFAULT_RCOND, seed: int = DEFAULT_SEED,
          patience: int = DEFAULT_PATIENCE, bending_limit: float = DEFAULT_BENDING_LIMIT,
          lm_scale: float = DEFAULT_LM_SCALE, lm_floor: float = DEFAULT_LM_FLOOR,
          restart_range: float = DEFAULT_RESTART_RANGE, criterion: str = DEFAULT_CRITERION,
          position_tol: float | None = None, rotation_tol: float | None = None,
          best_iterate: bool = DEFAULT_BEST_ITERATE,
          canonical: bool = DEFAULT_CANONICAL) -> IKResult:
    """Solve the IK of ``robot`` for one target pose.

    Parameters
    ----------
    robot : the :class:`ccik.Robot`.
    target : (4, 4) rigid transform T_D in the robot's base frame.
    method : a registered method name (``ccik.method_names()``): ``"auto"`` (the
        recommended method, currently ``"lm"``), or the paper's ``"jacobian"``,
        ``"dls"`` and ``"vvl"``.
    kappa0, phi0 : (n,) start; default the straight configuration (zeros).
    beta : step factor in (0, 2]; ``x += beta dx``. The paper does not state
        its value; 0.5 is ccik's default.
    damping : DLS damping lambda >= 0 (the paper's 0.01).
    length_ratio : VVL only, virtual lengths start at ``length_ratio * L``
        (the paper's "about one third").
    max_iter : maximum number of steps (>= 0).
    tol : relative success tolerance. With ``criterion="tip"`` (the default) a
        run succeeds when the tip's position error is below ``position_tol``
        (default ``tol * robot.total_length``, in the robot's length unit), its
        rotation error below ``rotation_tol`` (default ``tol``, rad) and, for
        methods with virtual lengths, ``max |l - L|`` below ``position_tol``.
        With ``criterion="twist"`` (the paper's, used by the study) it succeeds
        when ``e_V < tol`` and ``max |l - L| < tol * robot.length_unit``, e_V
        measuring lengths in units of ``robot.length_unit``.
    tols : further tolerances to record (relative, like ``tol``; with the tip
        criterion both bounds scale by ``tols[k] / tol``); the recorded set is
        ``tols`` plus ``tol``, and the run stops when every one is met or at
        ``max_iter``.
    history : record the configuration and e_V of every iteration.
    rcond : pseudo-inverse cutoff, NumPy's: singular values
        ``<= rcond * max`` count as zero.
    seed, patience, bending_limit, lm_scale, lm_floor, restart_range : ``lm``
        only. It takes full steps ``J^T (J J^T + lambda I)^-1 V_D`` (``beta`` is
        not used) with ``lambda = lm_scale * e_V^2 / 2 + lm_floor``, keeps every
        ``|kappa_i l_i| <= bending_limit`` [rad], and restarts from a random
        configuration (bending angles uniform in ``[-restart_range,
        restart_range]``, planes uniform, drawn from ``seed`` and the restart
        number) when e_V has not halved in ``patience`` iterations (0: never);
        restarts count as iterations.
    criterion, position_tol, rotation_tol : see ``tol``.
    best_iterate : a run that does not succeed returns the iterate closest to
        success (largest ratio of an error to its tolerance smallest), not the
        last one (which may follow a restart or a divergence).
    canonical : return every segment with ``kappa >= 0`` and ``phi`` in
        (-pi, pi] (``(kappa, phi)`` and ``(-kappa, phi + pi)`` are the same arc;
        a straight segment keeps its plane, wrapped); ``False`` returns the raw
        iterate. ``history`` always holds the raw iterates.

    The kernel works in lengths divided by ``robot.length_unit``, so the run
    does not depend on the unit in which the robot is described. Lengths in
    the result are in the robot's unit, curvatures in its inverse.
    Non-convergence is reported in the result (``status``), never raised.
    """
    TD = transforms(target, "target")
    if TD.shape != (4, 4):
        raise ShapeError(f"target must have shape (4, 4); got shape {TD.shape} "
                         "(use solve_batch for several targets)")
    opts = solve_options(method, beta=beta, damping=damping, length_ratio=length_ratio,
                         max_iter=max_iter, tol=tol, tols=tols, rcond=rcond, seed=seed,
                         patience=patience, bending_limit=bending_limit, lm_scale=lm_scale,
                         lm_floor=lm_floor, restart_range=restart_range, criterion=criterion,
                         position_tol=position_tol, rotation_tol=rotation_tol,
                         best_iterate=best_iterate, canonical=canonical)
    out = _execute(robot, TD[None], opts, kappa0, phi0, history, threads=None)
    x, first_hit, pose_first_hit, hist, status, iterations, measures = out
    n = robot.n_segments
    position_tol, rotation_tol = opts.success_tolerances(robot)
    kappa, phi, lengths = x[0, :n], x[0, n:2 * n], x[0, 2 * n:]
    max_bending = float(np.abs(kappa * lengths).max())
    trace = None
    if history:
        k = int(iterations[0]) + 1
        h = hist[0, :k]
        trace = IKHistory(frozen(h[:, :n]), frozen(h[:, n:2 * n]), frozen(h[:, 2 * n:3 * n]),
                          frozen(h[:, 3 * n]))
    return IKResult(
        method=opts.method.name, kappa=frozen(kappa), phi=frozen(phi), lengths=frozen(lengths),
        success=bool(status[0] == Status.CONVERGED), status=Status(int(status[0])),
        iterations=int(iterations[0]), error=float(measures[0, 0]),
        length_error=float(measures[0, 1]), position_error=float(measures[0, 2]),
        rotation_error=float(measures[0, 3]), criterion=opts.criterion, tol=opts.tol,
        position_tol=position_tol, rotation_tol=rotation_tol,
        first_hit=hits_mapping(opts.tols, first_hit[0]),
        pose_first_hit=hits_mapping(opts.tols, pose_first_hit[0]),
        max_bending=max_bending, coiled=max_bending > COIL_ANGLE, history=trace)


def solve_batch(robot: Robot, targets: ArrayLike, method: str = DEFAULT_METHOD, *,
                kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
                beta: float = DEFAULT_BETA, damping: float = DEFAULT_DAMPING,
                length_ratio: float = DEFAULT_LENGTH_RATIO, max_iter: int = DEFAULT_MAX_ITER,
                tol: float = DEFAULT_TOL, tols: Sequence[float] | None = None,
                history: bool = False, rcond: float = DEFAULT_RCOND,
                seed: int = DEFAULT_SEED, patience: int = DEFAULT_PATIENCE,
                bending_limit: float = DEFAULT_BENDING_LIMIT, lm_scale: float = DEFAULT_LM_SCALE,
                lm_floor: float = DEFAULT_LM_FLOOR, restart_range: float = DEFAULT_RESTART_RANGE,
                criterion: str = DEFAULT_CRITERION, position_tol: float | None = None,
                rotation_tol: float | None = None, best_iterate: bool = DEFAULT_BEST_ITERATE,
                canonical: bool = DEFAULT_CANONICAL, threads: int | None = None) -> BatchResult:
    """Solve the IK of ``robot`` for N targets in parallel.

    ``targets`` is (N, 4, 4); ``kappa0``, ``phi0`` are (n,) shared or (N, n)
    per target. ``threads`` caps numba's threads for this call (default: all
    of numba's). Other options as in :func:`solve`. A target's result is
    bitwise identical to :func:`solve` on it alone, whatever N, its position
    and the thread count. History costs O(N * max_iter) memory.
    """
    TD = transforms(targets, "targets")
    if TD.ndim != 3:
        raise ShapeError(f"targets must have shape (N, 4, 4); got shape {TD.shape}")
    opts = solve_options(method, beta=beta, damping=damping, length_ratio=length_ratio,
                         max_iter=max_iter, tol=tol, tols=tols, rcond=rcond, seed=seed,
                         patience=patience, bending_limit=bending_limit, lm_scale=lm_scale,
                         lm_floor=lm_floor, restart_range=restart_range, criterion=criterion,
                         position_tol=position_tol, rotation_tol=rotation_tol,
                         best_iterate=best_iterate, canonical=canonical)
    if threads is not None:
        threads = int_option(threads, "threads", low=1)
    out = _execute(robot, TD, opts, kappa0, phi0, history, threads)
    return _batch_result(robot, opts, history, *out)


def start_configurations(robot: Robot, n_targets: int, opts: SolveOptions,
                         kappa0: ArrayLike | None, phi0: ArrayLike | None) -> np.ndarray:
    """Start configurations ``x0`` (N, 3n); lengths at ``length_ratio * L`` for VVL-type methods."""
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
    ratio = opts.length_ratio if opts.method.uses_virtual_lengths else 1.0
    x0[:, 2 * n:] = ratio * robot.lengths
    return x0


KernelOutputs = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                      np.ndarray]


def _execute(robot: Robot, targets: np.ndarray, opts: SolveOptions,
             kappa0: ArrayLike | None, phi0: ArrayLike | None, history: bool,
             threads: int | None) -> KernelOutputs:
    """Run the kernel; returns ``(x, first_hit, pose_first_hit, history, status,
    iterations, measures)`` arrays over the N targets (``measures`` (N, 4): e_V,
    length, position and rotation errors)."""
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot must be a ccik.Robot; got {type(robot).__name__}")
    if not isinstance(history, bool | np.bool_):
        raise InputTypeError(f"history must be True or False; got {history!r}")
    n = robot.n_segments
    N = targets.shape[0]
    T = len(opts.tols)
    x0 = start_configurations(robot, N, opts, kappa0, phi0)
    x = np.empty((N, 3 * n))
    first_hit = np.empty((N, T), dtype=np.int64)
    pose_first_hit = np.empty((N, T), dtype=np.int64)
    hist = np.empty((N, opts.max_iter + 1, 3 * n + 1)) if history else np.empty((1, 0, 3 * n + 1))
    status = np.empty(N, dtype=np.int64)
    iterations = np.empty(N, dtype=np.int64)
    measures = np.empty((N, 4))
    args = (opts.method.kernel_id, robot.lengths, np.ascontiguousarray(targets), x0,
            opts.beta, opts.damping, opts.rcond, opts.max_iter, opts.thresholds(robot),
            x, first_hit, pose_first_hit, hist, status, iterations, measures,
            opts.params_array(robot))
    if N == 1:
        announce_compilation(solve_serial, "the IK solver")
        solve_serial(*args)
    elif N > 1:
        announce_compilation(solve_parallel, "the parallel IK solver")
        previous = numba.get_num_threads()
        limit = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
        use = previous if threads is None else min(threads, limit)
        numba.set_num_threads(use)
        try:
            solve_parallel(*args, min(N, use * ITEMS_PER_THREAD))
        finally:
            numba.set_num_threads(previous)
    return x, first_hit, pose_first_hit, hist, status, iterations, measures


def _batch_result(robot: Robot, opts: SolveOptions, history: bool, x: np.ndarray,
                  first_hit: np.ndarray, pose_first_hit: np.ndarray, hist: np.ndarray,
                  status: np.ndarray, iterations: np.ndarray,
                  measures: np.ndarray) -> BatchResult:
    n = robot.n_segments
    position_tol, rotation_tol = opts.success_tolerances(robot)
    kappa, phi, lengths = x[:, :n], x[:, n:2 * n], x[:, 2 * n:]
    max_bending = np.abs(kappa * lengths).max(axis=1) if len(x) else np.empty(0)
    batch_history = None
    if history:
        batch_history = BatchHistory(frozen(hist[:, :, :n]), frozen(hist[:, :, n:2 * n]),
                                     frozen(hist[:, :, 2 * n:3 * n]), frozen(hist[:, :, 3 * n]))
    return BatchResult(
        method=opts.method.name, criterion=opts.criterion, tol=opts.tol, tols=opts.tols,
        position_tol=position_tol, rotation_tol=rotation_tol,
        kappa=frozen(kappa), phi=frozen(phi), lengths=frozen(lengths),
        success=frozen(status == Status.CONVERGED), status=frozen(status),
        iterations=frozen(iterations), error=frozen(measures[:, 0].copy()),
        length_error=frozen(measures[:, 1].copy()),
        position_error=frozen(measures[:, 2].copy()),
        rotation_error=frozen(measures[:, 3].copy()),
        max_bending=frozen(max_bending), coiled=frozen(max_bending > COIL_ANGLE),
        first_hit=frozen(first_hit), pose_first_hit=frozen(pose_first_hit),
        history=batch_history)
