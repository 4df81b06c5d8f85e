"""``solve``, ``solve_batch`` and ``solve_all``: the IK entry points, thin wrappers of
:class:`ccik.Solver` for one call."""

from __future__ import annotations

from numpy.typing import ArrayLike

from ccik.robot import Robot
from ccik.scene import Scene
from ccik.solvers.methods import DEFAULT_METHOD
from ccik.solvers.options import SolveOptions, Task
from ccik.solvers.result import BatchResult, IKResult
from ccik.solvers.solver import Solver


def solve(robot: Robot, target: ArrayLike, method: str = DEFAULT_METHOD,
          options: SolveOptions | None = None, *, task: Task | None = None,
          kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
          history: bool = False, scene: Scene | None = None) -> IKResult:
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
    scene : a :class:`ccik.Scene`: the whole body keeps ``options.margin`` from its
        obstacles (lm only; :class:`ccik.Solver`), and the result reports its
        ``clearance``.

    The kernel works in lengths divided by ``robot.length_unit``, so the run does not
    depend on the unit in which the robot is described; lengths in the result are in
    the robot's unit, curvatures in its inverse. Non-convergence is reported in the
    result (``status``), never raised. A target out of reach returns the closest
    configuration found (in the task's measure, within the robot's limits) with
    ``success=False`` and the remaining errors.
    """
    return Solver(robot, method, options, task=task, scene=scene).solve(
        target, kappa0, phi0, history=history)


def solve_batch(robot: Robot, targets: ArrayLike, method: str = DEFAULT_METHOD,
                options: SolveOptions | None = None, *, task: Task | None = None,
                kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
                history: bool = False, threads: int | None = None,
                scene: Scene | None = None) -> BatchResult:
    """Solve the IK of ``robot`` for N targets in parallel.

    ``targets`` is (N, 4, 4) (for the ``"position"`` task also (N, 3)); ``kappa0``,
    ``phi0`` are (n,) shared or (N, n) per target. ``threads`` caps the threads of
    this call (default: every core, numba's ``NUMBA_NUM_THREADS``; fewer than 4
    targets are solved on the calling thread). Other arguments as in :func:`solve`. A
    target's result is bitwise identical to :func:`solve` on it alone, whatever N, its
    position and the thread count. History costs O(N * max_iter) memory. ``scene`` as in
    :func:`solve`.
    """
    return Solver(robot, method, options, task=task, scene=scene).solve_batch(
        targets, kappa0, phi0, history=history, threads=threads)


def solve_all(robot: Robot | Solver, target: ArrayLike, seeds: int = 64, seed: int = 0, *,
              method: str = DEFAULT_METHOD, options: SolveOptions | None = None,
              task: Task | None = None, scene: Scene | None = None) -> tuple[IKResult, ...]:
    """Distinct solutions of ``target`` for ``robot`` (or a :class:`ccik.Solver`),
    least bending first; empty if no start succeeded (:meth:`Solver.solve_all`).
    ``method``, ``options``, ``task`` and ``scene`` as in :func:`solve` (for a robot)."""
    solver = robot if isinstance(robot, Solver) else Solver(robot, method, options, task=task,
                                                            scene=scene)
    return solver.solve_all(target, seeds, seed=seed)
