"""Targets of each task type: transforms, points for the position task, and
:func:`pointing_target` for a point and a direction."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ccik._validation import as_float_array, check_finite, transforms
from ccik.errors import InvalidTransformError, ShapeError


def as_targets(value: ArrayLike, name: str, task: str, ndim: int) -> np.ndarray:
    """Targets as transforms; a point (ndim - 1 axes, last of length 3) for the
    position task becomes a transform with the identity rotation (which it ignores).
    Near-rotations pass (:data:`ccik._validation.NEAR_ROTATION_TOLERANCE`); the caller
    projects them (:func:`ccik._validation.project_rotations`)."""
    if task == "position":
        arr = as_float_array(value, name)
        if arr.ndim == ndim - 1 and arr.shape[-1:] == (3,):
            check_finite(arr, name)
            out = np.broadcast_to(np.eye(4), (*arr.shape[:-1], 4, 4)).copy()
            out[..., :3, 3] = arr
            return out
        if arr.shape[-2:] != (4, 4):
            shapes = "(4, 4) or (3,)" if ndim == 2 else "(N, 4, 4) or (N, 3)"
            raise ShapeError(f"{name} must have shape {shapes} for the position task; got "
                             f"shape {arr.shape}")
    else:
        try:
            shape = np.shape(value)
        except (ValueError, TypeError):  # ragged or odd input: transforms() says why
            shape = ()
        if len(shape) == ndim - 1 and shape[-1:] == (3,):
            point = "(3,)" if ndim == 2 else "(N, 3)"
            shapes = "(4, 4)" if ndim == 2 else "(N, 4, 4)"
            raise ShapeError(f"{name} must have shape {shapes} for the {task} task; got shape "
                             f"{shape}: for a point {point} alone (rotation free), solve "
                             f"with task=\"position\"")
    return transforms(value, name, near=True)


def pointing_target(position: ArrayLike, direction: ArrayLike) -> np.ndarray:
    """A (..., 4, 4) target for the ``"pointing"`` task: translation ``position``
    (..., 3) and z axis along ``direction`` (..., 3, any non-zero length); its x and y
    axes are an arbitrary orthonormal completion (the task ignores them)."""
    p = as_float_array(position, "position")
    d = as_float_array(direction, "direction")
    check_finite(p, "position")
    check_finite(d, "direction")
    if p.shape[-1:] != (3,) or d.shape[-1:] != (3,):
        raise ShapeError(f"position and direction must have shape (..., 3); got shapes "
                         f"{p.shape} and {d.shape}")
    scale = np.abs(d).max(axis=-1, keepdims=True)  # any finite length: no over/underflow
    if (scale == 0).any():
        raise InvalidTransformError("direction must not be zero")
    z = d / scale
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    helper = np.where(np.abs(z[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x, axis=-1, keepdims=True)
    y = np.cross(z, x)
    p, x, y, z = np.broadcast_arrays(p, x, y, z)
    out = np.zeros((*p.shape[:-1], 4, 4))
    out[..., :3, 0], out[..., :3, 1], out[..., :3, 2], out[..., :3, 3] = x, y, z, p
    out[..., 3, 3] = 1.0
    return out
