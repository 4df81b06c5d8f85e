"""Validated solver options shared by ``solve`` and ``solve_batch``."""

from __future__ import annotations

import functools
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

    @classmethod
    def create(cls, method: str, *, beta: float, damping: float, length_ratio: float,
               max_iter: int, tol: float, tols: Sequence[float] | None,
               rcond: float) -> SolveOptions:
        """Check every option and build the options (raises a :class:`ccik.CcikError`)."""
        m = get_method(method)
        b = real_option(beta, "beta", low=0.0, high=2.0)
        lam = real_option(damping, "damping", low=0.0, low_open=False)
        ratio = real_option(length_ratio, "length_ratio", low=0.0)
        iters = int_option(max_iter, "max_iter", low=0)
        t = real_option(tol, "tol", low=0.0)
        rc = real_option(rcond, "rcond", low=0.0, low_open=False, high=1.0, high_open=True)
        return cls(m, b, lam, ratio, iters, t, _recorded_tolerances(tols, t), rc)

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
def _cached_options(method: str, beta: float, damping: float, length_ratio: float,
                    max_iter: int, tol: float, tols: tuple[float, ...] | None,
                    rcond: float) -> SolveOptions:
    return SolveOptions.create(method, beta=beta, damping=damping, length_ratio=length_ratio,
                               max_iter=max_iter, tol=tol, tols=tols, rcond=rcond)


def solve_options(method: str, *, beta: Any, damping: Any, length_ratio: Any, max_iter: Any,
                  tol: Any, tols: Any, rcond: Any) -> SolveOptions:
    """:meth:`SolveOptions.create`, memoised for repeated calls with the same options."""
    key_tols = tols
    if isinstance(tols, list | tuple | np.ndarray):
        key_tols = tuple(tols.tolist() if isinstance(tols, np.ndarray) else tols)
    try:
        return _cached_options(method, beta, damping, length_ratio, max_iter, tol, key_tols,
                               rcond)
    except TypeError as exc:
        if "unhashable" not in str(exc):
            raise
        return SolveOptions.create(method, beta=beta, damping=damping,
                                   length_ratio=length_ratio, max_iter=max_iter, tol=tol,
                                   tols=tols, rcond=rcond)
