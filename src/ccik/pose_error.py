"""The pose error of the paper, ``e_V = |log(T_D T_e^-1)|``."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.drivers.se3_batch import pose_error_batch
from ccik._threads import run_batch
from ccik._validation import real_option, transforms
from ccik.errors import ShapeError


def pose_error(target: ArrayLike, T: ArrayLike, *,
               length_unit: float = 1.0) -> float | NDArray[np.float64]:
    """``e_V = |log(T_D T^-1)|`` between rigid transforms ``target`` and ``T``.

    Both are (..., 4, 4) with broadcastable leading axes; returns a float for
    single transforms, else an array over the broadcast leading axes. e_V is
    the norm of the spatial error twist ``[omega; v]``, which adds radians and
    lengths: translations are divided by ``length_unit`` first (pass
    ``robot.length_unit`` for the dimensionless e_V that the IK reports as
    ``error``; the default 1 is the paper's, for unit segments).
    """
    unit = real_option(length_unit, "length_unit", low=0.0)
    TD = transforms(target, "target")
    Te = transforms(T, "T")
    if unit != 1.0:
        TD = TD.copy()
        Te = Te.copy()
        TD[..., :3, 3] /= unit
        Te[..., :3, 3] /= unit
    try:
        lead = np.broadcast_shapes(TD.shape[:-2], Te.shape[:-2])
    except ValueError as exc:
        raise ShapeError(
            f"target and T must have broadcastable leading axes; got shapes "
            f"{TD.shape} and {Te.shape}") from exc
    a = np.ascontiguousarray(np.broadcast_to(TD, (*lead, 4, 4)).reshape(-1, 4, 4))
    b = np.ascontiguousarray(np.broadcast_to(Te, (*lead, 4, 4)).reshape(-1, 4, 4))
    out = np.empty(a.shape[0])
    run_batch(pose_error_batch, (a, b, out), a.shape[0], None, "the pose error")
    if not lead:
        return float(out[0])
    return out.reshape(lead)
