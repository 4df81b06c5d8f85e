"""Targets for the ends of any segments at once: hold the middle of the robot somewhere
while the tip works, or make the body pass a point.

:func:`solve_ends` takes :class:`EndTarget` s, each a point, a pointing target or a
pose for the end of one segment (0-based; the last is the tip) with a weight, and solves
them together by Levenberg-Marquardt on their stacked residuals, with lm's damping,
restarts and bending limit, every iterate within the robot's limits and, with a
scene, clear of its obstacles (:mod:`ccik._kernels.solve.ends`). Targets that can all
be met are met to the tolerances of :class:`ccik.SolveOptions`; targets that conflict
are traded by their weights (the answer minimises the weighted sum of squared residuals
locally), and the result says each one's errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._jit import compiling
from ccik._kernels.solve import ends as _kernel
from ccik._kernels.solve.limits import LimitArrays
from ccik._kernels.solve.workspace import LimitScratch
from ccik._validation import as_float_array, check_finite, int_option, project_rotations
from ccik.errors import InputTypeError, InvalidOptionError, ShapeError
from ccik.robot import Robot
from ccik.scene import Scene
from ccik.solvers.engine import kernel_settings
from ccik.solvers.methods import get_method
from ccik.solvers.options import TASKS, SolveOptions
from ccik.solvers.status import Status
from ccik.solvers.targets import as_targets

FloatArray = NDArray[np.float64]
EndTask = Literal["pose", "position", "pointing"]


@dataclass(frozen=True)
class EndTarget:
    """A target for the end of segment ``segment`` (0-based; ``n - 1`` is the tip).

    ``target``: a point (3,) or a (4, 4) transform in the robot's base frame and length
    unit; ``task``: ``"position"`` (the end at the point), ``"pointing"`` (at the point,
    its z axis along the transform's) or ``"pose"``; default ``"position"`` for a point
    and ``"pose"`` for a transform. ``weight`` (> 0) scales its residual's rows: where
    targets conflict, a heavier one is kept closer."""

    segment: int
    target: ArrayLike
    task: EndTask | None = None
    weight: float = 1.0


@dataclass(frozen=True)
class EndsResult:
    """The answer of :func:`solve_ends` (arrays read-only)."""

    kappa: FloatArray
    """(n,) curvatures [1/length]."""
    phi: FloatArray
    """(n,) bending-plane angles [rad]."""
    lengths: FloatArray
    """(n,) segment lengths (the robot's) [length]."""
    success: bool
    """Every target within the tolerances."""
    status: Status
    """``CONVERGED`` or ``MAX_ITERATIONS``."""
    iterations: int
    """Steps taken (a restart counts as one)."""
    restarts: int
    """Restarts taken."""
    position_errors: FloatArray
    """(K,) each target's distance from its end [length]."""
    rotation_errors: FloatArray
    """(K,) each target's rotation error (pose), pointing angle (pointing) or 0 [rad]."""
    clearance: float | None = None
    """With a scene: the body's smallest signed distance to it (the exact query,
    :meth:`ccik.Robot.clearance`), at least ``options.margin`` unless the status is
    ``COLLISION`` [length]; None without one."""


def _end_target(item: object, k: int, n: int) -> tuple[int, int, float, np.ndarray]:
    """``(segment, task id, weight, transform)`` of ``targets[k]``, checked."""
    where = f"targets[{k}]"
    if not isinstance(item, EndTarget):
        raise InputTypeError(f"{where} must be a ccik.EndTarget; got {type(item).__name__}")
    segment = int_option(item.segment, f"{where}.segment", low=0, high=n - 1,
                         why=f" (the robot has {n} segments, 0-based)")
    weight = item.weight
    if isinstance(weight, bool) or not isinstance(weight, int | float | np.floating) or not (
            np.isfinite(weight) and weight > 0):
        raise InvalidOptionError(f"{where}.weight must be a finite number > 0; got "
                                 f"{weight!r}")
    arr = as_float_array(item.target, f"{where}.target")
    task = item.task if item.task is not None else ("position" if arr.shape == (3,) else
                                                    "pose")
    if task not in TASKS:
        raise InvalidOptionError(f"{where}.task must be 'pose', 'position' or 'pointing'; "
                                 f"got {task!r}")
    check_finite(arr, f"{where}.target")
    T = as_targets(arr, f"{where}.target", task, 2)
    T = np.array(T, dtype=float)
    project_rotations(T)
    return segment, TASKS[task], float(weight), T


def solve_ends(robot: Robot, targets: Sequence[EndTarget], options: SolveOptions | None = None,
               *, kappa0: ArrayLike | None = None, phi0: ArrayLike | None = None,
               scene: Scene | None = None) -> EndsResult:
    """Solve several segment-end targets at once (see the module's doc).

    ``robot``: an inextensible :class:`ccik.Robot` (its limits are kept). ``targets``: one
    or more :class:`EndTarget` (any segments, several per segment allowed). ``options``:
    a :class:`ccik.SolveOptions` for ``max_iter``, the success tolerances (each target's
    position within ``position_tol`` (default ``tol`` times the robot's length) and its
    rotation or pointing angle within ``rotation_tol`` (default ``tol``)) and lm's options
    (``options.lm``); its ``task`` and weights are the targets' own here. ``kappa0``,
    ``phi0`` (n,): the start (default straight). ``scene``: a :class:`ccik.Scene` whose
    obstacles every iterate keeps ``options.margin`` from (the result adds its
    ``clearance``; a start that no restart makes clear ends with ``COLLISION``)."""
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot must be a ccik.Robot; got {type(robot).__name__}")
    if robot.extensible.any():
        raise InvalidOptionError("solve_ends takes inextensible robots only (its unknowns are "
                                 "the curvatures and planes at the robot's lengths)")
    options = SolveOptions() if options is None else options
    if not isinstance(options, SolveOptions):
        raise InputTypeError(f"options must be a ccik.SolveOptions; got "
                             f"{type(options).__name__}")
    if isinstance(targets, EndTarget):
        targets = [targets]
    items = list(targets)
    if not items:
        raise InvalidOptionError("targets must hold at least one ccik.EndTarget")
    n = robot.n_segments
    parsed = [_end_target(item, k, n) for k, item in enumerate(items)]
    u = robot.length_unit
    if scene is not None and not isinstance(scene, Scene):
        raise InputTypeError(f"scene must be a ccik.Scene or None; got {type(scene).__name__}")
    settings = kernel_settings(robot, options.replace(task="pose"), get_method("lm"), scene)
    seg = np.array([p[0] for p in parsed], dtype=np.int64)
    kind = np.array([p[1] for p in parsed], dtype=np.int64)
    weight = np.array([p[2] for p in parsed])
    RD = np.ascontiguousarray([p[3][:3, :3] for p in parsed])
    pD = np.ascontiguousarray([p[3][:3, 3] / u for p in parsed])
    ptol, rtol = options.success_tolerances(robot)
    ptol = options.tol * robot.total_length if ptol is None else ptol
    rtol = options.tol if rtol is None else rtol
    K = len(parsed)
    x = np.zeros(3 * n)
    for name, value, start in (("kappa0", kappa0, 0), ("phi0", phi0, n)):
        if value is not None:
            arr = as_float_array(value, name)
            if arr.shape != (n,):
                raise ShapeError(f"{name} must have shape ({n},); got shape {arr.shape}")
            check_finite(arr, name)
            x[start:start + n] = arr * (u if name == "kappa0" else 1.0)
    L = np.ascontiguousarray(robot.lengths / u)
    x[2 * n:] = L
    limits = LimitArrays(settings.segments, settings.matrix, settings.bounds, settings.gram)
    A = settings.matrix.shape[0]
    lim = LimitScratch(np.zeros(3 * n), np.zeros(3 * n), np.zeros(3 * n), np.zeros(3 * n),
                       np.zeros(3 * n), np.zeros(A), np.zeros(A), np.zeros(n + 1),
                       np.zeros(3 * n), np.zeros((A, 3 * n)), np.zeros(A))
    errors = np.zeros((K, 2))
    args = (x, L, seg, kind, weight, RD, pD, np.full(K, ptol / u), np.full(K, rtol),
            settings.params, options.max_iter, limits, lim, settings.obstacles,
            options.margin / u, errors)
    with compiling(_kernel.solve_ends, "the several-target solver", args):
        status, iterations, restarts, _ = _kernel.solve_ends(*args)
    kappa = x[:n] / u
    phi = np.array(x[n:2 * n])
    lengths = np.array(robot.lengths)
    pos = errors[:, 0] * u
    rot = np.array(errors[:, 1])
    for arr in (kappa, phi, lengths, pos, rot):
        arr.flags.writeable = False
    clearance = None
    if scene is not None and len(scene):
        clearance = float(robot.clearance(kappa, phi, scene=scene).min())
    success = status == _kernel.STATUS_CONVERGED and (clearance is None
                                                      or clearance >= options.margin)
    return EndsResult(kappa, phi, lengths, success, Status(status), int(iterations),
                      int(restarts), pos, rot, clearance)
