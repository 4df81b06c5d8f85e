"""The pose error of the paper, ``e_V = |log(T_D T_e^-1)|``."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.se3_batch import pose_error_batch
from ccik._validation import transforms
from ccik.errors import ShapeError


def pose_error(target: ArrayLike, T: ArrayLike) -> float | NDArray[np.float64]:
    """``e_V = |log(T_D T^-1)|`` between rigid transforms ``target`` and ``T``.

    Both are (..., 4, 4) with broadcastable leading axes; returns a float for
    single transforms, else an array over the broadcast leading axes. e_V is
    the norm of the spatial error twist ``[omega; v]``: it adds radians and
    length units, so it assumes lengths of order one (the paper's unit
    segments).
    """
    TD = transforms(target, "target")
    Te = transforms(T, "T")
    try:
        lead = np.broadcast_shapes(TD.shape[:-2], Te.shape[:-2])
    except ValueError as exc:
        raise ShapeError(
            f"target and T must have broadcastable leading axes; got shapes "
            f"{TD.shape} and {Te.shape}") from exc
    a = np.ascontiguousarray(np.broadcast_to(TD, (*lead, 4, 4)).reshape(-1, 4, 4))
    b = np.ascontiguousarray(np.broadcast_to(Te, (*lead, 4, 4)).reshape(-1, 4, 4))
    out = np.empty(a.shape[0])
    pose_error_batch(a, b, out)
    if not lead:
        return float(out[0])
    return out.reshape(lead)
