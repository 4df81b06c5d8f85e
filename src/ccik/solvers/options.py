"""Validated solver options shared by ``solve`` and ``solve_batch``."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ccik._validation import int_option, real_option
from ccik.errors import InputTypeError, InvalidOptionError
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

    @classmethod
    def create(cls, method: str, *, beta: float, damping: float, length_ratio: float,
               max_iter: int, tol: float, tols: Sequence[float] | None,
               rcond: float, seed: int = DEFAULT_SEED, patience: int = DEFAULT_PATIENCE,
               bending_limit: float = DEFAULT_BENDING_LIMIT,
               lm_scale: float = DEFAULT_LM_SCALE, lm_floor: float = DEFAULT_LM_FLOOR,
               restart_range: float = DEFAULT_RESTART_RANGE) -> SolveOptions:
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
        return cls(m, b, lam, ratio, iters, t, _recorded_tolerances(tols, t), rc, sd, pat, bend,
                   scale, floor, rrange)

    @property
    def params_array(self) -> np.ndarray:
        """Method-specific options in the kernel's ``PARAM_*`` layout."""
        from ccik._kernels import solver as kernel

        out = np.zeros(kernel.N_PARAMS)
        out[kernel.PARAM_SEED] = self.seed
        out[kernel.PARAM_PATIENCE] = self.patience
        out[kernel.PARAM_BENDING_LIMIT] = self.bending_limit
        out[kernel.PARAM_LM_SCALE] = self.lm_scale
        out[kernel.PARAM_LM_FLOOR] = self.lm_floor
        out[kernel.PARAM_RESTART_RANGE] = self.restart_range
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
