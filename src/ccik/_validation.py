"""Input checks shared by the public API: convert, check, and explain."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.geometry.rigid_check import rigid_deviation
from ccik.errors import (
    InputTypeError,
    InvalidConfigurationError,
    InvalidLengthError,
    InvalidOptionError,
    InvalidTransformError,
    NonFiniteError,
    ShapeError,
)

# Tolerance on R^T R = I, det R = 1 and the last row of a rigid transform.
RIGID_TOLERANCE = 1e-9

NEAR_ROTATION_TOLERANCE = 1e-5
"""IK targets whose rotation deviates from orthonormal (``R^T R - I``, ``det R - 1``) by at
most this, as a rotation rounded to 6 decimals (about 1e-6) or stored in float32 (about
3e-8) does, are accepted and projected onto the nearest rotation; the result says so."""


MAX_BENDING_ANGLE = 1e100
"""Largest bending angle ``|kappa_i l_i|`` [rad] of a configuration that the kinematics
(``fk``, ``jacobian``, ``frames``, ``backbone``) evaluates: beyond about 1e105 its
products overflow double precision to NaN. (A diverged run of the paper's methods can
end bent by 1e9 rad: such answers stay evaluable.)"""

MAX_START_BENDING = 1e6
"""Largest bending angle [rad] of a start configuration (``kappa0``) and largest rotation
angle ``|omega|`` of a twist given to ``se3.exp`` / ``se3.left_jacobian`` (about 160,000
turns): a solve started beyond it forms NaN steps, and the left Jacobian overflows from
about 1e100 rad."""


def bending_within_range(kappa: NDArray[np.float64], lengths: NDArray[np.float64],
                         name: str = "kappa", bound: float = MAX_BENDING_ANGLE) -> None:
    """Refuse (:class:`InvalidConfigurationError`) bending angles ``|kappa * lengths|``
    (broadcast) above ``bound`` [rad]."""
    theta = np.abs(kappa * lengths)
    if not np.all(theta <= bound):
        i = np.unravel_index(np.argmax(np.where(np.isnan(theta), np.inf, theta)), theta.shape)
        raise InvalidConfigurationError(
            f"{name} bends a segment by |kappa * length| = {theta[i]:.3g} rad at index "
            f"{tuple(int(j) for j in i)}; at most {bound:g} rad (beyond, the kinematics "
            f"overflows double precision)")


def as_float_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """``value`` as a float64 array (a copy), or :class:`InputTypeError`; strings and
    booleans are refused (NumPy would convert ``"1"`` and ``True`` to numbers)."""
    try:
        src = np.asarray(value)
        kind = src.dtype.kind
        if kind == "O":
            odd = [v for v in src.ravel().tolist()
                   if isinstance(v, str | bytes | bool | np.bool_)]
            kind = "U" if odd and isinstance(odd[0], str | bytes) else "b" if odd else kind
        if kind in "USb":
            what = "booleans" if kind == "b" else "strings"
            raise InputTypeError(f"{name} must be an array of real numbers; got {what} "
                                 f"({_preview(value)})")
        if kind == "c":
            raise InputTypeError(f"{name} must be real; got a complex array")
        if kind not in "iufO":
            raise InputTypeError(f"{name} must be an array of real numbers; got an array of "
                                 f"dtype {src.dtype} ({_preview(value)})")
        arr = np.array(src, dtype=np.float64, copy=True)
    except InputTypeError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputTypeError(
            f"{name} must be an array of real numbers; got {type(value).__name__} "
            f"({_preview(value)})") from exc
    return arr


def check_finite(arr: NDArray[np.float64], name: str) -> None:
    """Raise :class:`NonFiniteError` if ``arr`` holds NaN or infinity."""
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = tuple(int(i) for i in bad[0]) if arr.ndim else ()
        raise NonFiniteError(
            f"{name} must be finite; got {arr[where] if arr.ndim else arr} at index "
            f"{where} ({len(bad)} non-finite value(s) in all)")


def segment_array(value: ArrayLike, name: str, n: int) -> NDArray[np.float64]:
    """A finite (..., n) array of per-segment values."""
    arr = as_float_array(value, name)
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ShapeError(
            f"{name} must have shape (..., {n}) for a robot of {n} segment(s); "
            f"got shape {arr.shape}")
    check_finite(arr, name)
    return arr


def positive_lengths(value: ArrayLike, name: str, hint: str = "") -> NDArray[np.float64]:
    """Check that finite lengths are all > 0 (``hint`` ends the message)."""
    arr = as_float_array(value, name)
    check_finite(arr, name)
    if np.any(arr <= 0.0):
        bad = arr[arr <= 0.0].ravel()[0]
        raise InvalidLengthError(f"{name} must all be > 0; got {bad}{hint}")
    return arr


def transforms(value: ArrayLike, name: str, near: bool = False) -> NDArray[np.float64]:
    """A finite (..., 4, 4) array of rigid transforms (checked to 1e-9), as a copy. With
    ``near``, rotations within :data:`NEAR_ROTATION_TOLERANCE` of orthonormal pass too
    (:func:`project_rotations` then makes them rotations)."""
    arr = as_float_array(value, name)
    if arr.ndim < 2 or arr.shape[-2:] != (4, 4):
        raise ShapeError(f"{name} must have shape (..., 4, 4); got shape {arr.shape}")
    flat = arr.reshape(-1, 4, 4)
    dev = np.empty((flat.shape[0], 4))
    rigid_deviation(flat, dev)
    rotation_tol = NEAR_ROTATION_TOLERANCE if near else RIGID_TOLERANCE
    if dev.size and (dev[:, 0].any() or dev[:, 1].max() > RIGID_TOLERANCE
                     or dev[:, 2:].max() > rotation_tol):
        _explain_non_rigid(arr, dev.reshape((*arr.shape[:-2], 4)), name, rotation_tol)
    return arr


def project_rotations(arr: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Replace, in place, every rotation of the transforms ``arr`` (..., 4, 4) that is
    not orthonormal to :data:`RIGID_TOLERANCE` by its nearest rotation (the orthogonal
    polar factor ``U V^T`` of its SVD, nearest in the Frobenius norm); returns which were
    replaced (...). For near-rotations that :func:`transforms` passed with ``near``."""
    flat = arr.reshape(-1, 4, 4)
    dev = np.empty((flat.shape[0], 4))
    rigid_deviation(flat, dev)
    mask = dev[:, 2:].max(axis=1) > RIGID_TOLERANCE if len(flat) else np.zeros(0, bool)
    if mask.any():
        U, _, Vt = np.linalg.svd(flat[mask, :3, :3])
        flat[mask, :3, :3] = U @ Vt
    out: NDArray[np.bool_] = mask.reshape(arr.shape[:-2])
    return out


def _explain_non_rigid(arr: NDArray[np.float64], dev: NDArray[np.float64], name: str,
                       rotation_tol: float) -> None:
    check_finite(arr, name)
    for col, what in ((1, "its last row differs from [0, 0, 0, 1]"),
                      (2, "R^T R differs from the identity"),
                      (3, "det(R) differs from +1")):
        d = dev[..., col]
        tol = RIGID_TOLERANCE if col == 1 else rotation_tol
        if np.any(d > tol):
            idx = np.unravel_index(int(np.argmax(d)), d.shape) if d.ndim else ()
            at = f" at index {tuple(int(i) for i in idx)}" if idx else ""
            detail = ""
            if col == 3:
                detail = f" (det = {float(np.linalg.det(arr[idx][:3, :3])):.6g})"
            near = ("" if rotation_tol == RIGID_TOLERANCE or col == 1 else
                    "; a rotation within it (rounded, float32) is projected onto the "
                    "nearest rotation, a larger deviation is no rotation")
            raise InvalidTransformError(
                f"{name} must be a rigid transform{at}: {what} by {float(d[idx]):.3g}"
                f"{detail}, more than the tolerance {tol:g}{near}")


def real_option(value: Any, name: str, *, low: float | None = None,
                high: float | None = None, low_open: bool = True,
                high_open: bool = False) -> float:
    """A finite real option within ``(low, high]`` (openness configurable)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"{name} must be a real number; got {value!r}")
    v = float(value)
    lo_ok = low is None or (v > low if low_open else v >= low)
    hi_ok = high is None or (v < high if high_open else v <= high)
    if not np.isfinite(v) or not (lo_ok and hi_ok):
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        interval = f"{'(' if low_open or low is None else '['}{lo}, {hi}" \
                   f"{')' if high_open or high is None else ']'}"
        raise InvalidOptionError(f"{name} must be in {interval}; got {value!r}")
    return v


def int_option(value: Any, name: str, *, low: int, high: int | None = None,
               why: str = "") -> int:
    """An integer option >= ``low`` (and <= ``high``, for the reason ``why``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InputTypeError(f"{name} must be an integer; got {value!r}")
    if int(value) < low:
        raise InvalidOptionError(f"{name} must be >= {low}; got {value!r}")
    if high is not None and int(value) > high:
        raise InvalidOptionError(f"{name} must be <= {high}{why}; got {value!r}")
    return int(value)


def bool_option(value: Any, name: str) -> bool:
    """A True/False option (NumPy booleans accepted, numbers refused)."""
    if not isinstance(value, bool | np.bool_):
        raise InputTypeError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def _preview(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
