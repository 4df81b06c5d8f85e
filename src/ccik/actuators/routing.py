"""Tendons and bellows: actuators routed at a radius around the backbone.

Both are described by the same geometry. Segment i carries ``count`` actuators at
angles ``sigma_ij = offset_i + 2 pi j / count`` (j = 0..count-1) around the backbone,
measured in the segment's disk frames from their x axis, at routing radius ``r_i``.
A constant-curvature segment is torsion-free, so an actuator keeps its angle in every
disk frame, and a fibre at angle sigma and radius r of segment s (curvature kappa_s,
plane phi_s, length l_s) has length ``l_s (1 - kappa_s r cos(sigma - phi_s))``
(Webster and Jones 2010, in ccik's convention: a segment with phi = 0 bends toward +x
and shortens the fibre at sigma = 0).

* :class:`Tendons`: a tendon of segment i is anchored at the end of segment i and
  runs through segments 1..i, at the routing radius of each:
  ``t_ij = sum_{s <= i} l_s (1 - kappa_s r_s cos(sigma_ij - phi_s))``.
* :class:`Bellows` (or pneumatic chambers): a chamber spans its own segment only:
  ``t_ij = l_i (1 - kappa_i r_i cos(sigma_ij - phi_i))``.

Both are linear in the per-segment coordinates ``z_s = (l_s - L_s, w_s)`` with
``w_s = kappa_s l_s (cos phi_s, sin phi_s)`` (the bending angle as a vector), which is
how ccik inverts them (least squares, exact for consistent values) and how the IK
enforces their limits. An actuator's *displacement* is its length minus its length in
the straight nominal configuration (``sum_{s <= i} L_s`` for a tendon, ``L_i`` for a
chamber); ``limits`` bound it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from ccik._validation import as_float_array, check_finite, int_option
from ccik.errors import InvalidOptionError, ShapeError

FloatArray = NDArray[np.float64]

MAX_COUNT = 64
"""Most actuators per segment (tendon robots carry 3 to 12; the limit keeps a mistyped
count from building matrices of millions of rows)."""


def _per_segment(value: Any, name: str, n: int, *, positive: bool) -> FloatArray:
    arr = as_float_array(value, name)
    check_finite(arr, name)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(f"{name} must be a scalar or one value per segment, shape ({n},); "
                         f"got shape {arr.shape}")
    if positive and np.any(arr <= 0):
        raise InvalidOptionError(f"{name} must be > 0; got {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class Routing:
    """Actuators at a radius around the backbone (see the module doc); use
    :class:`Tendons` or :class:`Bellows`."""

    radius: Any
    """Routing radius ``r_i`` [length unit of the robot], scalar or (n,)."""
    offsets: Any = 0.0
    """Angle of actuator 0 of each segment, ``offset_i`` [rad], scalar or (n,)."""
    count: int = 3
    """Actuators per segment, evenly spaced, at least 3 (two would be 180 degrees apart
    and leave the bending plane undetermined)."""
    limits: Any = None
    """Displacement range ``[low, high]`` [length] of every actuator, a pair or (n, 2)
    per segment (``low <= 0 <= high``: the straight robot is within it); None: none."""

    cumulative: ClassVar[bool] = True
    kind: ClassVar[str] = "tendons"

    def bind(self, lengths: FloatArray) -> BoundRouting:
        """This routing on a robot with nominal lengths ``lengths`` (checked)."""
        return BoundRouting(self, lengths)

    def to_dict(self) -> dict[str, Any]:
        """Plain form for robot files and JSON."""
        out: dict[str, Any] = {"radius": _plain(self.radius), "offsets": _plain(self.offsets),
                               "count": int(self.count)}
        if self.limits is not None:
            out["limits"] = _plain(self.limits)
        return out


def _plain(value: Any) -> Any:
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr.tolist()


@dataclass(frozen=True, eq=False)
class Tendons(Routing):
    """Tendons: a tendon of segment i runs from the base through segments 1..i."""

    cumulative: ClassVar[bool] = True
    kind: ClassVar[str] = "tendons"


@dataclass(frozen=True, eq=False)
class Bellows(Routing):
    """Bellows or pneumatic chambers: a chamber spans its own segment only."""

    cumulative: ClassVar[bool] = False
    kind: ClassVar[str] = "bellows"


class BoundRouting:
    """A :class:`Routing` checked against a robot's nominal lengths: per-segment arrays,
    the linear map from ``z`` to displacements, and both directions of the mapping."""

    def __init__(self, spec: Routing, lengths: FloatArray) -> None:
        n = lengths.size
        self.spec = spec
        self.n = n
        count: Any = spec.count  # any value a user passed, checked below
        if not isinstance(count, bool) and isinstance(count, numbers.Integral) and count == 2:
            raise InvalidOptionError(f"{spec.kind}.count must be >= 3 (actuators per segment: "
                                     f"two evenly spaced ones are 180 degrees apart and leave "
                                     f"the bending plane undetermined); got 2")
        self.count = int_option(spec.count, f"{spec.kind}.count", low=3, high=MAX_COUNT,
                                why=" (actuators per segment)")
        self.radius = _per_segment(spec.radius, f"{spec.kind}.radius", n, positive=True)
        self.offsets = _per_segment(spec.offsets, f"{spec.kind}.offsets", n, positive=False)
        k = self.count
        self.angles = self.offsets[:, None] + 2.0 * math.pi * np.arange(k)[None, :] / k
        """Angle ``sigma_ij`` of actuator j of segment i (n, count) [rad]."""
        self.nominal = np.cumsum(lengths) if spec.cumulative else lengths.copy()
        """Length of every actuator of segment i when the robot is straight (n,)."""
        self.limits: FloatArray | None = None
        if spec.limits is not None:
            lim = as_float_array(spec.limits, f"{spec.kind}.limits")
            check_finite(lim, f"{spec.kind}.limits")
            if lim.shape == (2,):
                lim = np.tile(lim, (n, 1))
            if lim.shape != (n, 2):
                raise ShapeError(f"{spec.kind}.limits must be a pair [low, high] or shape "
                                 f"({n}, 2); got shape {lim.shape}")
            if np.any(lim[:, 0] > 0) or np.any(lim[:, 1] < 0):
                raise InvalidOptionError(
                    f"{spec.kind}.limits must satisfy low <= 0 <= high (the straight robot has "
                    f"displacement 0); got {lim.tolist()}")
            lim.flags.writeable = False
            self.limits = lim
        self.matrix = self._matrix()
        """Displacements = ``matrix @ z``, ``z = [l - L (n), w_x (n), w_y (n)]``,
        shape (n * count, 3n); row ``i * count + j`` is actuator j of segment i."""

    def _matrix(self) -> FloatArray:
        n, k = self.n, self.count
        M = np.zeros((n * k, 3 * n))
        for i in range(n):
            segments = range(i + 1) if self.spec.cumulative else (i,)
            for j in range(k):
                row = i * k + j
                sigma = self.angles[i, j]
                for s in segments:
                    M[row, s] = 1.0
                    M[row, n + s] = -self.radius[s] * math.cos(sigma)
                    M[row, 2 * n + s] = -self.radius[s] * math.sin(sigma)
        return M

    def lengths(self, kappa: FloatArray, phi: FloatArray, ell: FloatArray) -> FloatArray:
        """Actuator lengths (..., n, count) of configurations (..., n) each."""
        n, k = self.n, self.count
        theta = kappa * ell
        sigma = self.angles  # (n, k)
        if self.spec.cumulative:
            # sum over s <= i of l_s - r_s theta_s cos(sigma_ij - phi_s), with the cosine
            # expanded so that the sums over s are running sums: O(n k), not O(n^2 k)
            wx = np.cumsum(theta * self.radius * np.cos(phi), axis=-1)[..., :, None]
            wy = np.cumsum(theta * self.radius * np.sin(phi), axis=-1)[..., :, None]
            out: FloatArray = (np.cumsum(ell, axis=-1)[..., :, None]
                               - np.cos(sigma) * wx - np.sin(sigma) * wy)
            return out
        return (ell[..., :, None] - theta[..., :, None] * self.radius[:, None]
                * np.cos(sigma - phi[..., :, None])).reshape((*kappa.shape[:-1], n, k))

    def configuration(self, values: FloatArray, lengths: FloatArray,
                      extensible: NDArray[np.bool_]) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(kappa, phi, lengths)`` whose actuator lengths best fit ``values``
        (..., n, count) in least squares; inextensible segments keep ``lengths``."""
        n, k = self.n, self.count
        disp = values.reshape((*values.shape[:-2], n * k)) - np.repeat(self.nominal, k)
        free = np.concatenate([extensible, np.ones(2 * n, dtype=bool)])
        z = disp @ np.linalg.pinv(self.matrix[:, free]).T
        e = np.zeros((*z.shape[:-1], n))
        e[..., extensible] = z[..., :int(extensible.sum())]
        w = z[..., -2 * n:]
        ell = lengths + e
        theta = np.hypot(w[..., :n], w[..., n:])
        phi = np.where(theta > 0, np.arctan2(w[..., n:], w[..., :n]), 0.0)
        return theta / ell, phi, ell

    def check_invertible(self, extensible: NDArray[np.bool_]) -> None:
        """Raise unless the actuator lengths determine the configuration."""
        n = self.n
        free = np.concatenate([extensible, np.ones(2 * n, dtype=bool)])
        M = self.matrix[:, free]
        if np.linalg.matrix_rank(M) < M.shape[1]:
            need = "3 actuators per extensible segment" if extensible.any() else \
                "2 actuators per segment not 180 degrees apart"  # not reached: count >= 3
            raise InvalidOptionError(
                f"{self.spec.kind} with count={self.count} do not determine the "
                f"configuration (need {need})")

    def displacements(self, kappa: FloatArray, phi: FloatArray,
                      ell: FloatArray) -> FloatArray:
        """Displacements (..., n, count): actuator lengths minus their straight lengths."""
        return self.lengths(kappa, phi, ell) - self.nominal[:, None]


def routing_from_dict(kind: str, data: dict[str, Any]) -> Routing:
    """Inverse of :meth:`Routing.to_dict` for ``kind`` ``"tendons"`` or ``"bellows"``."""
    cls = {"tendons": Tendons, "bellows": Bellows}[kind]
    if not isinstance(data, dict):
        raise InvalidOptionError(f"{kind} must be a table of its fields (radius, offsets, "
                                 f"count, limits); got {data!r:.60}")
    try:
        return cls(**data)
    except TypeError as exc:  # a missing or unknown field
        raise InvalidOptionError(f"{kind}: {exc}") from exc


def as_routing(value: Any) -> Routing | None:
    """Check an ``actuators`` argument."""
    if value is None or isinstance(value, Routing):
        return value
    raise InvalidOptionError(f"actuators must be a ccik.Tendons, a ccik.Bellows or None; got "
                             f"{type(value).__name__}")


