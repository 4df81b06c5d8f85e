"""Bending vectors: a configuration's arcs in coordinates without the plane's singularity.

A segment of curvature kappa, plane phi and length l bends by ``theta = kappa l`` in
the plane phi; its bending vector is ``w = theta (cos phi, sin phi)`` [rad]. A straight
segment (any plane) is w = 0 and the two descriptions of one arc, ``(kappa, phi)`` and
``(-kappa, phi + pi)``, give the same w, so distances between solutions (tracking,
:func:`ccik.solve_all`) and redundancy objectives are measured in w.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def bending_vectors(kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike) -> np.ndarray:
    """``w = kappa l (cos phi, sin phi)`` (..., n, 2) [rad] of ``kappa``, ``phi``,
    ``lengths`` (..., n) [1/length, rad, length]."""
    theta = np.asarray(kappa) * np.asarray(lengths)
    return np.stack([theta * np.cos(phi), theta * np.sin(phi)], axis=-1)
