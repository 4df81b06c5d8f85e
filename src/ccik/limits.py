"""Per-segment limits of a robot: bending angle, curvature and length range.

A segment's bending angle ``|kappa_i l_i|`` is at most ``max_bending_i`` [rad], its
curvature ``|kappa_i|`` at most ``max_curvature_i`` [1/length], and an extensible
segment's length lies in ``[l_min_i, l_max_i]`` (an inextensible one keeps its nominal
length). ``inf`` means no bound. The IK keeps every returned configuration within
these limits (and within its actuators' limits, :mod:`ccik.actuators`): the kernel
enforces them slightly inside, by a relative :data:`MARGIN`, so rounding in the
caller's units never puts an answer outside.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ccik._validation import as_float_array, check_finite
from ccik.errors import InvalidLengthError, InvalidOptionError, ShapeError

FloatArray = NDArray[np.float64]

MARGIN = 1e-12
"""Relative margin inside which the kernel keeps every limit."""


MAX_BENDING = 4.0 * np.pi
"""Largest finite bending limit [rad]: two turns (a segment past 2 pi has coiled onto
itself; a larger value is almost surely degrees read as radians)."""


def _bound(value: Any, name: str, n: int) -> FloatArray:
    if value is None:
        return np.full(n, np.inf)
    arr = as_float_array(value, name)
    if np.any(np.isnan(arr)):
        raise InvalidOptionError(f"{name} must not be NaN; got {arr.tolist()}")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(f"{name} must be a scalar or one value per segment, shape ({n},); "
                         f"got shape {arr.shape}")
    if np.any(arr <= 0):
        raise InvalidOptionError(f"{name} must be > 0 (inf for none); got {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class SegmentLimits:
    """Checked per-segment limits of a robot with nominal lengths ``nominal`` (n,)."""

    max_bending: FloatArray
    """Bound on ``|kappa_i l_i|`` (n,) [rad]; inf: none."""
    max_curvature: FloatArray
    """Bound on ``|kappa_i|`` (n,) [1/length]; inf: none."""
    length_limits: FloatArray
    """``[l_min, l_max]`` per segment (n, 2) [length]; ``[L_i, L_i]`` when inextensible."""
    extensible: NDArray[np.bool_]
    """Whether each segment's length is an unknown of the IK (n,)."""

    @classmethod
    def build(cls, nominal: FloatArray, max_bending: Any, max_curvature: Any,
              length_limits: Any) -> SegmentLimits:
        """Check the user's limits against the nominal lengths."""
        n = nominal.size
        bending = _bound(max_bending, "max_bending", n)
        too_far = np.isfinite(bending) & (bending > MAX_BENDING)
        if too_far.any():
            worst = float(bending[too_far].max())
            raise InvalidOptionError(
                f"max_bending is in radians and at most {MAX_BENDING:.4g} (two turns); got "
                f"{worst:g} rad ({worst / (2 * np.pi):.3g} turns). For degrees use "
                f"max_bending_deg in a robot file, or np.deg2rad; inf for no limit")
        curvature = _bound(max_curvature, "max_curvature", n)
        if length_limits is None:
            ranges = np.stack([nominal, nominal], axis=1)
        else:
            ranges = as_float_array(length_limits, "length_limits")
            check_finite(ranges, "length_limits")
            if ranges.shape == (2,):
                ranges = np.tile(ranges, (n, 1))
            if ranges.shape != (n, 2):
                raise ShapeError(f"length_limits must be [l_min, l_max] or shape ({n}, 2); "
                                 f"got shape {ranges.shape}")
            if np.any(ranges[:, 0] <= 0):
                raise InvalidLengthError(f"length_limits must be > 0; got {ranges.tolist()}")
            bad = (ranges[:, 0] > nominal) | (ranges[:, 1] < nominal)
            if np.any(bad):
                i = int(np.argmax(bad))
                raise InvalidLengthError(
                    f"length_limits of segment {i} are {ranges[i].tolist()}, which do not "
                    f"contain its nominal length {nominal[i]:g} (the IK's start)")
        extensible = ranges[:, 1] > ranges[:, 0]
        for arr in (bending, curvature, ranges, extensible):
            arr.flags.writeable = False
        return cls(bending, curvature, ranges, extensible)

    @property
    def any(self) -> bool:
        """Whether any segment is limited or extensible."""
        return bool(np.isfinite(self.max_bending).any() or np.isfinite(self.max_curvature).any()
                    or self.extensible.any())

    def violation(self, kappa: FloatArray, ell: FloatArray) -> FloatArray:
        """Largest violation of a limit (..., ), relative to the limit (0 when within)."""
        theta = np.abs(kappa * ell)
        parts = [np.maximum(theta / self.max_bending - 1.0, 0.0),
                 np.maximum(np.abs(kappa) / self.max_curvature - 1.0, 0.0),
                 np.maximum(self.length_limits[:, 0] - ell, 0.0) / self.length_limits[:, 0],
                 np.maximum(ell - self.length_limits[:, 1], 0.0) / self.length_limits[:, 1]]
        out: FloatArray = np.max(np.stack([p.max(axis=-1) for p in parts], axis=0), axis=0)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The limits that are set, in plain form (robot files, JSON)."""
        out: dict[str, Any] = {}
        for name, arr in (("max_bending", self.max_bending),
                          ("max_curvature", self.max_curvature)):
            if np.isfinite(arr).any():
                out[name] = [float(v) for v in arr]
        if self.extensible.any():
            out["length_limits"] = self.length_limits.tolist()
        return out


def kernel_arrays(nominal: FloatArray, unit: float, limits: SegmentLimits,
                  routing: Any, radius: FloatArray | None = None) -> Any:
    """The limits in kernel units (:class:`ccik._kernels.solve.limits.LimitArrays`), tightened
    by :data:`MARGIN`. ``routing`` is a :class:`ccik.actuators.routing.BoundRouting` or
    None; ``radius`` (n,) the body's radius (the scenes' clearance)."""
    from ccik._kernels.solve import limits as k

    n = nominal.size
    seg = np.zeros((n, k.N_SEG))
    shrink = 1.0 - MARGIN
    seg[:, k.SEG_BENDING] = limits.max_bending * shrink
    seg[:, k.SEG_CURVATURE] = limits.max_curvature * unit * shrink
    seg[:, k.SEG_LMIN] = limits.length_limits[:, 0] / unit * (1.0 + MARGIN)
    seg[:, k.SEG_LMAX] = limits.length_limits[:, 1] / unit * shrink
    seg[:, k.SEG_FREE] = limits.extensible
    if radius is not None:
        seg[:, k.SEG_RADIUS] = radius / unit
    if routing is None or routing.limits is None:
        return k.LimitArrays(seg, np.zeros((0, 3 * n)), np.zeros((0, k.N_ACT)),
                             np.zeros((0, 0)))
    matrix = routing.matrix.copy()
    matrix[:, n:] /= unit
    count = routing.count
    lo = np.repeat(routing.limits[:, 0], count) / unit
    hi = np.repeat(routing.limits[:, 1], count) / unit
    slack = MARGIN * np.maximum(np.maximum(np.abs(lo), np.abs(hi)),
                                np.repeat(nominal, count) / unit)
    tight = lo + slack < hi - slack
    touches = (matrix.reshape(-1, 3, n) != 0.0).any(axis=1)  # (K, n) segments per row
    first = np.where(touches.any(axis=1), touches.argmax(axis=1), 0)
    last = np.where(touches.any(axis=1), n - 1 - touches[:, ::-1].argmax(axis=1), -1)
    bounds = np.stack([lo, hi, np.where(tight, lo + slack, lo),
                       np.where(tight, hi - slack, hi), first, last], axis=1)
    blocks = matrix.reshape(-1, 3, n)  # per row: length, w_x, w_y coefficients
    seg[:, k.SEG_ACT_W] = np.hypot(blocks[:, 1], blocks[:, 2]).max(axis=0)
    seg[:, k.SEG_ACT_L] = np.abs(blocks[:, 0]).max(axis=0)
    movable = np.concatenate([limits.extensible, np.ones(2 * n, dtype=bool)])
    gram = (matrix * movable) @ matrix.T  # inextensible lengths stay
    return k.LimitArrays(seg, np.ascontiguousarray(matrix), bounds, gram)
