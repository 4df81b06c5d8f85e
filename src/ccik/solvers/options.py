"""Validated solver options shared by ``solve`` and ``solve_batch``."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ccik._validation import bool_option, int_option, real_option
from ccik.errors import InputTypeError, InvalidOptionError
from ccik.robot import Robot
from ccik.solvers.methods import Method, get_method

DEFAULT_BETA = 0.5
DEFAULT_DAMPING = 0.01
DEFAULT_LENGTH_RATIO = 1.0 / 3.0
DEFAULT_MAX_ITER = 500
DEFAULT_TOL = 1e-8
DEFAULT_RCOND = 1e-15
DEFAULT_SEED = 0
DEFAULT_PATIENCE = 15
DEFAULT_BENDING_LIMIT = 2.0 * math.pi
DEFAULT_LM_SCALE = 0.1
DEFAULT_LM_FLOOR = 1e-12
DEFAULT_RESTART_RANGE = math.pi
DEFAULT_CRITERION = "tip"
DEFAULT_BEST_ITERATE = True
DEFAULT_CANONICAL = True

PAPER_CONVENTIONS: Mapping[str, Any] = MappingProxyType(
    {"criterion": "twist", "best_iterate": False, "canonical": False})
"""Options that make a run follow the paper's conventions: success by ``e_V < tol``
and the raw last iterate returned. The study, the report's validation case, the
demo and the benchmark's comparison with NumPy use them."""

CRITERIA = ("tip", "twist")
"""Success criteria: ``"tip"``, the tip's position and rotation errors within
``position_tol`` [length] and ``rotation_tol`` [rad]; ``"twist"``, the paper's
``e_V < tol`` with lengths in units of the robot's length unit."""


@dataclass(frozen=True)
class SolveOptions:
    """Options of an IK run, checked on construction (see :func:`ccik.solve`)."""

    method: Method
    beta: float = DEFAULT_BETA
    damping: float = DEFAULT_DAMPING
    length_ratio: float = DEFAULT_LENGTH_RATIO
    max_iter: int = DEFAULT_MAX_ITER
    tol: float = DEFAULT_TOL
    tols: tuple[float, ...] = (DEFAULT_TOL,)
    rcond: float = DEFAULT_RCOND
    seed: int = DEFAULT_SEED
    patience: int = DEFAULT_PATIENCE
    bending_limit: float = DEFAULT_BENDING_LIMIT
    lm_scale: float = DEFAULT_LM_SCALE
    lm_floor: float = DEFAULT_LM_FLOOR
    restart_range: float = DEFAULT_RESTART_RANGE
    criterion: str = DEFAULT_CRITERION
    position_tol: float | None = None
    rotation_tol: float | None = None
    best_iterate: bool = DEFAULT_BEST_ITERATE
    canonical: bool = DEFAULT_CANONICAL

    @classmethod
    def create(cls, method: str, *, beta: float, damping: float, length_ratio: float,
               max_iter: int, tol: float, tols: Sequence[float] | None,
               rcond: float, seed: int = DEFAULT_SEED, patience: int = DEFAULT_PATIENCE,
               bending_limit: float = DEFAULT_BENDING_LIMIT,
               lm_scale: float = DEFAULT_LM_SCALE, lm_floor: float = DEFAULT_LM_FLOOR,
               restart_range: float = DEFAULT_RESTART_RANGE,
               criterion: str = DEFAULT_CRITERION, position_tol: float | None = None,
               rotation_tol: float | None = None, best_iterate: bool = DEFAULT_BEST_ITERATE,
               canonical: bool = DEFAULT_CANONICAL) -> SolveOptions:
        """Check every option and build the options (raises a :class:`ccik.CcikError`)."""
        m = get_method(method)
        b = real_option(beta, "beta", low=0.0, high=2.0)
        lam = real_option(damping, "damping", low=0.0, low_open=False)
        ratio = real_option(length_ratio, "length_ratio", low=0.0)
        iters = int_option(max_iter, "max_iter", low=0)
        t = real_option(tol, "tol", low=0.0)
        rc = real_option(rcond, "rcond", low=0.0, low_open=False, high=1.0, high_open=True)
        sd = int_option(seed, "seed", low=0)
        pat = int_option(patience, "patience", low=0)
        if isinstance(bending_limit, int | float) and bending_limit == math.inf:
            bend = math.inf
        else:
            bend = real_option(bending_limit, "bending_limit", low=0.0)
        scale = real_option(lm_scale, "lm_scale", low=0.0, low_open=False)
        floor = real_option(lm_floor, "lm_floor", low=0.0, low_open=False)
        if scale == 0.0 and floor == 0.0:
            raise InvalidOptionError("lm_scale and lm_floor cannot both be 0 (lm would take "
                                     "undamped steps at singular configurations)")
        rrange = real_option(restart_range, "restart_range", low=0.0)
        if criterion not in CRITERIA:
            raise InvalidOptionError(f"criterion must be one of {', '.join(map(repr, CRITERIA))}; "
                                     f"got {criterion!r}")
        ptol = None if position_tol is None else real_option(position_tol, "position_tol",
                                                             low=0.0)
        rtol = None if rotation_tol is None else real_option(rotation_tol, "rotation_tol",
                                                             low=0.0)
        if criterion == "twist" and (ptol is not None or rtol is not None):
            raise InvalidOptionError("position_tol and rotation_tol apply to criterion 'tip'; "
                                     "criterion 'twist' tests e_V < tol")
        return cls(m, b, lam, ratio, iters, t, _recorded_tolerances(tols, t), rc, sd, pat, bend,
                   scale, floor, rrange, criterion, ptol, rtol,
                   bool_option(best_iterate, "best_iterate"),
                   bool_option(canonical, "canonical"))

    def success_tolerances(self, robot: Robot) -> tuple[float | None, float | None]:
        """``(position_tol, rotation_tol)`` of the tip criterion for ``robot``
        (defaults ``tol * robot.total_length`` and ``tol``), or ``(None, None)``
        for the twist criterion."""
        if self.criterion == "twist":
            return None, None
        ptol = self.tol * robot.total_length if self.position_tol is None else self.position_tol
        rtol = self.tol if self.rotation_tol is None else self.rotation_tol
        return ptol, rtol

    def thresholds(self, robot: Robot) -> np.ndarray:
        """Bounds (len(tols), 4) of the kernel's convergence test for ``robot``.

        Columns are the kernel's ``BOUND_*`` (e_V, position, rotation,
        lengths). Row k belongs to ``tols[k]``: with the tip criterion the
        success bounds ``position_tol``, ``rotation_tol`` scaled by
        ``tols[k] / tol`` (the row of ``tol`` holds them exactly), the lengths
        bounded like the position; with the twist criterion ``e_V < tols[k]``
        and ``max |l - L| < tols[k] * robot.length_unit``.
        """
        from ccik._kernels import solver as kernel

        out = np.full((len(self.tols), kernel.N_BOUNDS), np.inf)
        ptol, rtol = self.success_tolerances(robot)
        for k, t in enumerate(self.tols):
            if ptol is None or rtol is None:
                out[k, kernel.BOUND_TWIST] = t
                out[k, kernel.BOUND_LENGTHS] = t * robot.length_unit
                continue
            ratio = 1.0 if t == self.tol else t / self.tol
            out[k, kernel.BOUND_POSITION] = ptol if ratio == 1.0 else ptol * ratio
            out[k, kernel.BOUND_ROTATION] = rtol if ratio == 1.0 else rtol * ratio
            out[k, kernel.BOUND_LENGTHS] = out[k, kernel.BOUND_POSITION]
        return out

    def params_array(self, robot: Robot) -> np.ndarray:
        """Options in the kernel's ``PARAM_*`` layout, for ``robot``."""
        from ccik._kernels import solver as kernel

        out = np.zeros(kernel.N_PARAMS)
        out[kernel.PARAM_SEED] = self.seed
        out[kernel.PARAM_PATIENCE] = self.patience
        out[kernel.PARAM_BENDING_LIMIT] = self.bending_limit
        out[kernel.PARAM_LM_SCALE] = self.lm_scale
        out[kernel.PARAM_LM_FLOOR] = self.lm_floor
        out[kernel.PARAM_RESTART_RANGE] = self.restart_range
        out[kernel.PARAM_LENGTH_UNIT] = robot.length_unit
        out[kernel.PARAM_MAIN_TOL] = self.tols.index(self.tol)
        out[kernel.PARAM_BEST] = float(self.best_iterate)
        out[kernel.PARAM_CANONICAL] = float(self.canonical)
        return out

    @property
    def tols_array(self) -> np.ndarray:
        """The recorded tolerances as a float64 array."""
        return np.array(self.tols, dtype=np.float64)


def _recorded_tolerances(tols: Sequence[float] | None, tol: float) -> tuple[float, ...]:
    if tols is None:
        return (tol,)
    if isinstance(tols, str | bytes) or not isinstance(tols, Sequence | np.ndarray):
        raise InputTypeError(f"tols must be a sequence of tolerances; got {tols!r}")
    values = [real_option(v, f"tols[{i}]", low=0.0) for i, v in enumerate(tols)]
    if not values:
        raise InvalidOptionError("tols must hold at least one tolerance; got an empty sequence")
    out: list[float] = []
    for v in [*values, tol]:
        if v not in out:
            out.append(v)
    return tuple(out)


@functools.lru_cache(maxsize=512, typed=True)
def _cached_options(method: str, tols: tuple[float, ...] | None,
                    items: tuple[tuple[str, str, Any], ...]) -> SolveOptions:
    return SolveOptions.create(method, tols=tols, **{k: v for k, _, v in items})


def solve_options(method: str, *, tols: Any, **options: Any) -> SolveOptions:
    """:meth:`SolveOptions.create`, memoised for repeated calls with the same options."""
    key_tols = tols
    if isinstance(tols, list | tuple | np.ndarray):
        key_tols = tuple(tols.tolist() if isinstance(tols, np.ndarray) else tols)
    try:
        # the value's type is part of the key: True must not hit the entry of 1
        key = tuple(sorted((k, type(v).__name__, v) for k, v in options.items()))
        return _cached_options(method, key_tols, key)
    except TypeError as exc:
        if "unhashable" not in str(exc):
            raise
        return SolveOptions.create(method, tols=tols, **options)
