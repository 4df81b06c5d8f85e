"""The options of an IK solve: one typed, frozen object, validated once, defaults here only.

``ccik.SolveOptions`` holds what every method shares (iterations, tolerances, the
success criterion, the form of the answer) and one part per method with options of
its own (``dls``, ``vvl``, ``lm``). It is checked when it is built, so ``solve``
and ``solve_batch`` never re-check it, and it serialises to plain JSON (the study
stores it in ``protocol.json``). The solve engine (:mod:`ccik.solvers.engine`) writes
it into the kernel's ``PARAM_*`` layout for one robot and method.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np

from ccik._json import dataclass_fields, plain
from ccik._kernels.solve import convergence as _bounds
from ccik._kernels.solve import tasks as _tasks
from ccik._validation import bool_option, int_option, real_option
from ccik.errors import InputTypeError, InvalidOptionError
from ccik.robot import Robot

CRITERIA = ("tip", "twist")
"""Success criteria: ``"tip"``, the tip's position and rotation errors within
``position_tol`` [length] and ``rotation_tol`` [rad]; ``"twist"``, the paper's
``e_V < tol`` with lengths in units of the robot's length unit."""
Task = Literal["pose", "position", "pointing"]
"""A task type's name (see ``SolveOptions.task``)."""
TASK_NAMES: tuple[Task, ...] = get_args(Task)
"""The task types' names, in the order of :data:`Task`."""
TASKS = dict(zip(TASK_NAMES, (_tasks.TASK_POSE, _tasks.TASK_POSITION, _tasks.TASK_POINTING),
                 strict=True))
"""The task types' kernel ids (:mod:`ccik._kernels.solve.tasks`) by name."""

MAX_SEED = 2**53
"""Seeds are stored exactly in the kernel's float64 options array below this."""
MAX_ITER = 1_000_000
"""Largest ``max_iter``: a solve cannot be interrupted inside the compiled kernel."""


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class DLSOptions:
    """Options of damped least squares (``"dls"``)."""

    damping: float = 0.01
    """Damping lambda >= 0 of ``dx = beta J^T (J J^T + lambda^2 I)^-1 V_D`` (the paper's
    0.01; dimensionless, as the kernel's lengths are)."""

    def __post_init__(self) -> None:
        _set(self, "damping", real_option(self.damping, "dls.damping", low=0.0,
                                          low_open=False, high=1e6))
        if 0.0 < self.damping < 1e-150:  # its square underflows: an undamped step
            raise InvalidOptionError(f"dls.damping must be 0 or at least 1e-150 (its square "
                                     f"enters the step); got {self.damping!r}")


@dataclass(frozen=True)
class VVLOptions:
    """Options of the Virtual-Variable-Length method (``"vvl"``)."""

    length_ratio: float = 1.0 / 3.0
    """Virtual lengths start at ``length_ratio * L`` (the paper's "about one third"); in
    (0, 100]."""

    def __post_init__(self) -> None:
        _set(self, "length_ratio", real_option(self.length_ratio, "vvl.length_ratio",
                                               low=0.0, high=100.0))


@dataclass(frozen=True)
class LMOptions:
    """Options of ccik's ``"lm"`` (beyond the paper): Levenberg-Marquardt with
    ``lambda = scale * e_V^2 / 2 + floor``, full steps, bounded bending and seeded
    restarts."""

    seed: int = 0
    """Seed of the restart configurations (ccik's choice)."""
    patience: int = 8
    """Restart when e_V has not halved in this many iterations; 0 never restarts
    (ccik's choice: 8, 15 in 0.1.0; measured by
    ``benchmarks/patience.py``: fewest failures on hard and on limited targets)."""
    bending_limit: float = 2.0 * math.pi
    """Bound on every ``|kappa_i l_i|`` [rad]; ``inf`` for none (2 pi: no coiling)."""
    scale: float = 0.1
    """Sugihara's error-scaled damping factor (ccik's choice; Sugihara uses 1)."""
    floor: float = 1e-12
    """Damping floor, keeping steps finite at singular configurations."""
    restart_range: float = math.pi
    """Restart bending angles are uniform in ``[-range, range]`` [rad]."""
    polish: int = 50
    """With ``best_iterate``, the last this many of the ``max_iter`` steps of a run that
    has not succeeded refine its closest iterate by monotone damped Newton steps
    (no restarts) to a local least-squares minimum: the closest answer to an
    unreachable target (ccik's; 0: none; only when ``max_iter >= 2 polish``, so that
    the main phase keeps at least half the steps; see ``ccik._kernels.solve.polish``)."""

    def __post_init__(self) -> None:
        _set(self, "seed", int_option(self.seed, "lm.seed", low=0))
        if self.seed >= MAX_SEED:
            raise InvalidOptionError(f"lm.seed must be < 2**53; got {self.seed}")
        _set(self, "patience", int_option(self.patience, "lm.patience", low=0))
        if not (isinstance(self.bending_limit, int | float) and self.bending_limit == math.inf):
            _set(self, "bending_limit", real_option(self.bending_limit, "lm.bending_limit",
                                                    low=0.0))
        else:
            _set(self, "bending_limit", math.inf)
        _set(self, "scale", real_option(self.scale, "lm.scale", low=0.0, low_open=False))
        _set(self, "floor", real_option(self.floor, "lm.floor", low=0.0, low_open=False))
        if self.scale == 0.0 and self.floor == 0.0:
            raise InvalidOptionError("lm.scale and lm.floor cannot both be 0 (lm would take "
                                     "undamped steps at singular configurations)")
        _set(self, "restart_range", real_option(self.restart_range, "lm.restart_range",
                                                low=0.0))
        _set(self, "polish", int_option(self.polish, "lm.polish", low=0))


@dataclass(frozen=True)
class SolveOptions:
    """Options of an IK solve, for every method; checked when built.

    ``SolveOptions()`` are ccik's defaults, right for a real robot in any unit;
    :meth:`paper` gives the paper's conventions (its success criterion and the raw
    last iterate), which the study uses. Change fields with :meth:`replace`.
    """

    max_iter: int = 500
    """Maximum number of steps (0 to ``MAX_ITER`` = 1,000,000); the paper's largest
    iteration limit. A solve runs in compiled code that Ctrl-C cannot interrupt, and a
    million iterations take about a second."""
    tol: float = 1e-8
    """Relative success tolerance (the paper's smallest): with the tip criterion the
    default bounds are ``tol * robot.total_length`` on the position and ``tol`` rad on
    the rotation; with the twist criterion ``e_V < tol``. In (0, 1): a relative
    tolerance of 1 or more accepts any configuration."""
    tols: tuple[float, ...] = ()
    """Further tolerances to record in ``first_hit`` (relative, like ``tol``; with the
    tip criterion both bounds scale by ``tols[k] / tol``). The run stops when every
    recorded tolerance is met or at ``max_iter``."""
    criterion: Literal["tip", "twist"] = "tip"
    """``"tip"`` (ccik's): position and rotation errors of the tip; ``"twist"`` (the
    paper's): e_V. Methods with virtual lengths also need ``max |l - L|`` below the
    position bound (tip) or ``tol * robot.length_unit`` (twist)."""
    position_tol: float | None = None
    """Tip criterion: bound on the position error [robot's length unit];
    default ``tol * robot.total_length``."""
    rotation_tol: float | None = None
    """Tip criterion: bound on the rotation error [rad]; default ``tol``."""
    best_iterate: bool = True
    """A run that does not succeed returns the iterate closest to success (largest
    error-to-bound ratio smallest), not the last one (ccik's; the paper returns the
    last)."""
    canonical: bool = True
    """Return every segment with ``kappa >= 0`` and ``phi`` in (-pi, pi] (the same
    arcs; a straight segment keeps its plane); False returns the raw iterate."""
    coiled_success: bool = False
    """Whether a converged answer with a segment that has no bending limit bent past a
    turn (``|kappa l| > 2 pi``, coiled onto itself) counts as a success. ccik's default
    (False) ends such a run with status ``COILED`` and ``success=False``: no real segment
    takes it. The paper counts it (``paper()`` sets True), so the study reproduces the
    paper's rates."""
    beta: float = 0.5
    """Step factor in (0, 2] of the paper's methods, ``x += beta dx``: not given by
    the paper; 0.5 is ccik's choice. lm takes full steps."""
    rcond: float = 1e-15
    """Pseudo-inverse cutoff: singular values ``<= rcond * max`` count as zero
    (NumPy's default; the paper gives none)."""
    task: Task = "pose"
    """What the tip must reach: ``"pose"`` (position and orientation), ``"position"``
    (the target's translation; rotation free) or ``"pointing"`` (the translation and
    the direction of the target's z axis, which the tip's z axis must take; rotation
    about it free). The rotation error is then the rotation angle, 0, or the angle
    between the two z axes."""
    position_weight: float = 1.0
    """Weight (> 0) of the position rows of the residual, whose lengths are in units of
    ``robot.length_unit``: the solver drives ``[w_rot rho; w_pos dp / length_unit]`` to
    zero (``rho`` the rotation error vector; for ``"pose"`` the rows of the error twist).
    Only their ratio matters for a reachable target; for an unreachable one it sets the
    trade-off of the closest answer (a weighted pose)."""
    rotation_weight: float = 1.0
    """Weight (> 0) of the rotation rows [per rad]; see ``position_weight``."""
    margin: float = 0.0
    """Clearance (>= 0) [robot's length unit] the body keeps from a scene's obstacles
    (``scene=``): every answer has a signed distance of at least this from each (or
    says it has not: ``success=False`` and its ``clearance``); ignored without a
    scene."""
    dls: DLSOptions = field(default_factory=DLSOptions)
    """Options of ``"dls"``."""
    vvl: VVLOptions = field(default_factory=VVLOptions)
    """Options of ``"vvl"``."""
    lm: LMOptions = field(default_factory=LMOptions)
    """Options of ``"lm"`` (and ``"auto"``)."""

    def __post_init__(self) -> None:
        _set(self, "max_iter", int_option(
            self.max_iter, "max_iter", low=0, high=MAX_ITER,
            why=" (a compiled solve cannot be interrupted; 1e6 iterations take about a "
                "second)"))
        _set(self, "tol", real_option(self.tol, "tol", low=0.0, high=1.0, high_open=True))
        tols: Any = self.tols
        if not isinstance(tols, tuple | list | np.ndarray):
            raise InputTypeError(f"tols must be a sequence of tolerances; got {tols!r}")
        _set(self, "tols", tuple(real_option(v, f"tols[{i}]", low=0.0, high=1.0,
                                             high_open=True)
                                 for i, v in enumerate(tols)))
        if self.criterion not in CRITERIA:
            raise InvalidOptionError(f"criterion must be one of "
                                     f"{', '.join(map(repr, CRITERIA))}; got {self.criterion!r}")
        for name in ("position_tol", "rotation_tol"):
            value = getattr(self, name)
            if value is not None:
                _set(self, name, real_option(value, name, low=0.0))
        if self.criterion == "twist" and (self.position_tol is not None
                                          or self.rotation_tol is not None):
            raise InvalidOptionError("position_tol and rotation_tol apply to criterion 'tip'; "
                                     "criterion 'twist' tests e_V < tol")
        _set(self, "best_iterate", bool_option(self.best_iterate, "best_iterate"))
        _set(self, "canonical", bool_option(self.canonical, "canonical"))
        _set(self, "coiled_success", bool_option(self.coiled_success, "coiled_success"))
        _set(self, "beta", real_option(self.beta, "beta", low=0.0, high=2.0))
        _set(self, "rcond", real_option(self.rcond, "rcond", low=0.0, low_open=False,
                                        high=1.0, high_open=True))
        if self.task not in TASK_NAMES:
            raise InvalidOptionError(f"task must be one of {', '.join(map(repr, TASK_NAMES))}; "
                                     f"got {self.task!r}")
        for name in ("position_weight", "rotation_weight"):
            _set(self, name, real_option(getattr(self, name), name, low=0.0))
        _set(self, "margin", real_option(self.margin, "margin", low=0.0, low_open=False))
        for name, kind in (("dls", DLSOptions), ("vvl", VVLOptions), ("lm", LMOptions)):
            if not isinstance(getattr(self, name), kind):
                raise InputTypeError(f"{name} must be a ccik.{kind.__name__}; got "
                                     f"{getattr(self, name)!r}")

    @classmethod
    def paper(cls, **changes: Any) -> SolveOptions:
        """The paper's conventions: success by ``e_V < tol`` (``criterion="twist"``, a
        coiled answer included) and the raw last iterate returned (the study, the
        report's validation case, the demo and the NumPy baseline use them), with
        ``changes`` applied."""
        return cls(**{"criterion": "twist", "best_iterate": False, "canonical": False,
                      "coiled_success": True,
                      **changes})

    def replace(self, **changes: Any) -> SolveOptions:
        """A copy with some fields changed (checked like a new object)."""
        return dataclasses.replace(self, **changes)

    @property
    def recorded_tols(self) -> tuple[float, ...]:
        """The tolerances recorded in ``first_hit``: ``tols``, then ``tol`` unless
        already there."""
        out: list[float] = []
        for v in (*self.tols, self.tol):
            if v not in out:
                out.append(v)
        return tuple(out)

    def success_tolerances(self, robot: Robot) -> tuple[float | None, float | None]:
        """``(position_tol, rotation_tol)`` of the tip criterion for ``robot``, or
        ``(None, None)`` for the twist criterion."""
        if self.criterion == "twist":
            return None, None
        ptol = self.tol * robot.total_length if self.position_tol is None else self.position_tol
        rtol = self.tol if self.rotation_tol is None else self.rotation_tol
        return ptol, rtol

    def thresholds(self, robot: Robot) -> np.ndarray:
        """Bounds (len(recorded_tols), 4) of the kernel's convergence test for ``robot``.

        Columns are the kernel's ``BOUND_*`` (e_V, position, rotation, lengths). Row
        k belongs to ``recorded_tols[k]``: with the tip criterion the success bounds
        scaled by ``tols[k] / tol`` (the row of ``tol`` holds them exactly), the
        lengths bounded like the position; with the twist criterion
        ``e_V < tols[k]`` and ``max |l - L| < tols[k] * robot.length_unit``.
        """
        tols = self.recorded_tols
        out = np.full((len(tols), _bounds.N_BOUNDS), np.inf)
        ptol, rtol = self.success_tolerances(robot)
        for k, t in enumerate(tols):
            if ptol is None or rtol is None:
                out[k, _bounds.BOUND_TWIST] = t
                out[k, _bounds.BOUND_LENGTHS] = t * robot.length_unit
                continue
            ratio = 1.0 if t == self.tol else t / self.tol
            out[k, _bounds.BOUND_POSITION] = ptol if ratio == 1.0 else ptol * ratio
            out[k, _bounds.BOUND_ROTATION] = rtol if ratio == 1.0 else rtol * ratio
            out[k, _bounds.BOUND_LENGTHS] = out[k, _bounds.BOUND_POSITION]
        return out

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (nested parts as objects, tuples as lists)."""
        out: dict[str, Any] = plain(self)
        if out.get("margin") == 0.0:  # added later: stored studies of before still match
            del out["margin"]
        return out

    @classmethod
    def from_json(cls, data: Any) -> SolveOptions:
        """Inverse of :meth:`to_json`; unknown fields are errors, missing ones default."""
        values = dataclass_fields(data, cls, "solve options", required=False)
        for key, kind in (("dls", DLSOptions), ("vvl", VVLOptions), ("lm", LMOptions)):
            if key in values:
                values[key] = kind(**dataclass_fields(values[key], kind, f"options.{key}",
                                                      required=False))
        return cls(**values)


DEFAULT_OPTIONS = SolveOptions()
"""ccik's defaults (``solve(..., options=None)`` uses them)."""


def length_ratio_text(ratio: float) -> str:
    """vvl's initial lengths as a fraction of L: ``L/3`` for 1/3, else ``0.4 L``."""
    inverse = 1.0 / ratio
    return f"L/{round(inverse)}" if abs(inverse - round(inverse)) < 1e-9 else f"{ratio:.3g} L"
