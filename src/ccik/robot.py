"""A multi-segment constant-curvature continuum robot."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.drivers import clearance_batch, kinematics_batch
from ccik._threads import run_batch
from ccik._validation import (
    as_float_array,
    bending_within_range,
    bool_option,
    check_finite,
    int_option,
    positive_lengths,
    segment_array,
)
from ccik.actuators.routing import BoundRouting, Routing, as_routing, routing_from_dict
from ccik.errors import (
    CcikError,
    InputTypeError,
    InvalidLengthError,
    InvalidOptionError,
    RobotFileError,
    ShapeError,
)
from ccik.limits import SegmentLimits, kernel_arrays
from ccik.robot_file import ACTUATOR_TABLES, ROBOT_KEYS, read_robot_data, write_robot_data
from ccik.scene import CLEARANCE_TOLERANCE, MESH_DEPTH_TOLERANCE, Closest, Scene

FloatArray = NDArray[np.float64]


MAX_SEGMENTS = 1000
"""Most segments of a robot (continuum robots have a handful; the bound keeps a mistyped
file from allocating for minutes)."""

MAX_LABEL = 1000
"""Most characters of a robot's ``name`` and ``unit`` (labels printed in tables, titles
and reports)."""

LENGTH_RANGE = (1e-100, 1e100)
"""Segment lengths lie in this range, in any unit: the squares of lengths, errors and
curvatures the solver forms then stay far from double precision's under- and overflow."""

MAX_LENGTH_RATIO = 1e8
"""Longest over shortest segment: the solver works in units of the mean length, in which
every segment stays representable to full precision."""

MAX_TARGET_DISTANCE = 1e12
"""Targets lie within this many robot lengths (``total_length``) of the base: farther, no
error or step the solver forms is meaningful in double precision (a target at 1e155 robot
lengths overflows its squared error). Any reachable or sensibly unreachable target is
far inside."""


class Robot:
    """A chain of n constant-curvature segments with nominal lengths ``L``.

    Segment i has curvature ``kappa_i`` (1 / length unit), bending-plane
    angle ``phi_i`` (rad, from the x axis of the segment's base frame) and
    length ``l_i``; its bending angle is ``theta_i = kappa_i l_i``. Its strain
    twist is ``V_i = l_i [kappa_i R(phi_i) e_y ; e_z]`` and the end-effector
    pose is ``T_e = exp(V_1) ... exp(V_n)`` in the base frame, whose z axis
    is the straight backbone.

    Any length unit works (metres, millimetres, L = 1) as long as targets use
    the same one: the IK kernel works in lengths divided by
    :attr:`length_unit`, so scaling a robot and its targets by s scales the
    solution's lengths by s and its curvatures by 1/s and changes nothing
    else, and the default tolerances are relative to :attr:`total_length`.

    Methods taking ``kappa``, ``phi`` (and ``lengths``) accept arrays of
    shape ``(..., n)`` with broadcastable leading batch axes. ``lengths=None``
    means the nominal ``L``; other lengths evaluate the virtual-variable-length
    model of the paper.

    Limits (keyword-only; None: unlimited): ``max_bending`` bounds every bending
    angle ``|kappa_i l_i|`` [rad], ``max_curvature`` every ``|kappa_i|``
    [1/length] (scalars or one value per segment), and ``length_limits``
    (``[l_min, l_max]`` or (n, 2)) makes segments extensible: their lengths become
    unknowns of the IK within those ranges, starting at the nominal ``lengths``.
    ``actuators`` (:class:`ccik.Tendons` or :class:`ccik.Bellows`) adds actuator
    lengths and their displacement limits. IK results always lie within every
    limit; ``fk`` and ``jacobian`` accept any configuration. ``name`` labels the
    robot and ``unit`` names its length unit (a label: files, reports, the CLI).
    ``radius`` (>= 0, scalar or one per segment, default 0) is the body's: the robot is
    the tube of that radius around its backbone (:meth:`clearance`).
    """

    def __init__(self, lengths: ArrayLike, *, max_bending: Any = None,
                 max_curvature: Any = None, length_limits: Any = None,
                 actuators: Routing | None = None, radius: Any = 0.0, name: str = "",
                 unit: str = "") -> None:
        L = positive_lengths(lengths, "lengths")
        if L.ndim != 1 or L.size == 0:
            raise ShapeError(
                f"lengths must be a 1-D array of n >= 1 segment lengths; got shape {L.shape}")
        if L.size > MAX_SEGMENTS:
            raise InvalidOptionError(f"a robot has at most {MAX_SEGMENTS} segments (the "
                                     f"kernel's buffers grow with n^2); got {L.size}")
        low, high = LENGTH_RANGE
        if L.min() < low or L.max() > high:
            raise InvalidLengthError(
                f"segment lengths must lie in [{low:g}, {high:g}] (any unit: choose one in "
                f"which the robot's lengths are ordinary numbers); got {_extreme(L)}")
        if L.max() > MAX_LENGTH_RATIO * L.min():
            raise InvalidLengthError(
                f"the longest segment may be at most {MAX_LENGTH_RATIO:g} times the shortest; "
                f"got lengths from {L.min():g} to {L.max():g}")
        L.flags.writeable = False
        self._lengths = L
        self._total_length = float(L.sum())
        self._length_unit = float(L.mean())
        self._limits = SegmentLimits.build(L, max_bending, max_curvature, length_limits)
        spec = as_routing(actuators)
        self._actuators: BoundRouting | None = None if spec is None else spec.bind(L)
        if self._actuators is not None:
            self._actuators.check_invertible(self._limits.extensible)
        for label, value in (("name", name), ("unit", unit)):
            if not isinstance(value, str):
                raise InvalidOptionError(f"{label} must be a string; got {value!r}")
            if len(value) > MAX_LABEL:
                raise InvalidOptionError(f"{label} must be at most {MAX_LABEL} characters (a "
                                         f"label); got {len(value):,}: {value[:40]!r}...")
        self._name = name
        self._unit = unit
        self._radius = _body_radius(radius, L.size)
        self._kernel_limits = kernel_arrays(L, self._length_unit, self._limits, self._actuators,
                                            self._radius)

    @property
    def lengths(self) -> FloatArray:
        """Nominal segment lengths ``L`` (n,), read-only."""
        return self._lengths

    @property
    def total_length(self) -> float:
        """Sum of the nominal lengths: the robot's size, the reference of the default
        position tolerance of the IK."""
        return self._total_length

    @property
    def length_unit(self) -> float:
        """Mean nominal segment length: the unit in which the IK kernel measures lengths
        (1 for the paper's unit segments, where its e_V is unchanged)."""
        return self._length_unit

    @property
    def n_segments(self) -> int:
        """Number of segments n."""
        return int(self._lengths.size)

    @property
    def name(self) -> str:
        """The robot's label ("" if none)."""
        return self._name

    @property
    def unit(self) -> str:
        """The name of the length unit ("" if not given); a label only."""
        return self._unit

    @property
    def radius(self) -> FloatArray:
        """The body's radius per segment (n,) [length], read-only (0: the backbone only)."""
        return self._radius

    @property
    def limits(self) -> SegmentLimits:
        """Per-segment bending, curvature and length limits (:class:`ccik.limits.SegmentLimits`)."""
        return self._limits

    @property
    def extensible(self) -> NDArray[np.bool_]:
        """Whether each segment's length is an unknown of the IK (n,)."""
        return self._limits.extensible

    @property
    def actuators(self) -> Routing | None:
        """The robot's tendons or bellows, or None."""
        return None if self._actuators is None else self._actuators.spec

    @property
    def routing(self) -> BoundRouting | None:
        """The actuators checked against this robot (geometry, linear map), or None."""
        return self._actuators

    @property
    def has_limits(self) -> bool:
        """Whether the IK has any limit to keep (segments or actuators)."""
        return self._limits.any or (self._actuators is not None
                                    and self._actuators.limits is not None)

    @property
    def kernel_limits(self) -> Any:
        """The limits in the IK kernel's units (:class:`ccik._kernels.solve.limits.LimitArrays`)."""
        return self._kernel_limits

    def to_dict(self) -> dict[str, Any]:
        """Plain description (the robot file's content; JSON-serialisable)."""
        out: dict[str, Any] = {"lengths": self._lengths.tolist()}
        if self._name:
            out["name"] = self._name
        if self._unit:
            out["unit"] = self._unit
        out.update(self._limits.to_dict())
        if self._radius.any():
            r = self._radius
            out["radius"] = float(r[0]) if (r == r[0]).all() else r.tolist()
        if self._actuators is not None:
            out[self._actuators.spec.kind] = self._actuators.spec.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Robot:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(data, dict):
            raise InputTypeError(f"a robot description must be a dict (Robot.to_dict()); got "
                                 f"{type(data).__name__}")
        unknown = sorted(map(str, set(data) - set(ROBOT_KEYS) - set(ACTUATOR_TABLES)))
        if unknown:
            raise InvalidOptionError(f"unknown key(s) {unknown} in a robot description; valid "
                                     f"keys are {list(ROBOT_KEYS)} and {list(ACTUATOR_TABLES)}")
        if "lengths" not in data:
            raise InvalidOptionError("a robot description needs 'lengths' (the nominal "
                                     "segment lengths)")
        data = dict(data)
        kinds = [k for k in ("tendons", "bellows") if k in data]
        if len(kinds) > 1:
            raise InvalidOptionError("a robot has tendons or bellows, not both")
        actuators = routing_from_dict(kinds[0], data.pop(kinds[0])) if kinds else None
        lengths = data.pop("lengths")
        return cls(lengths, actuators=actuators, **data)

    @classmethod
    def from_file(cls, path: Any) -> Robot:
        """The robot described by a TOML robot file (see :mod:`ccik.robot_file`)."""
        _check_path(path)
        data = read_robot_data(path)
        try:
            return cls.from_dict(data)
        except CcikError as exc:
            raise RobotFileError(f"{path}: {exc}") from exc

    def to_file(self, path: Any) -> None:
        """Write this robot as a TOML robot file."""
        _check_path(path)
        try:
            write_robot_data(self.to_dict(), path)
        except OSError as exc:
            raise RobotFileError(f"cannot write robot file {path}: {exc.strerror or exc}") \
                from exc

    def __repr__(self) -> str:
        extra = {k: v for k, v in self.to_dict().items() if k != "lengths"}
        more = "".join(f", {k}={v!r}" for k, v in extra.items())
        return f"Robot(lengths={self._lengths.tolist()!r}{more})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Robot) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash(self._lengths.tobytes())

    def within_limits(self, kappa: ArrayLike, phi: ArrayLike,
                      lengths: ArrayLike | None = None) -> NDArray[np.bool_]:
        """Whether each configuration (..., n) lies within every limit (segments and
        actuators) to a relative 1e-9 of the limit (rounding of the caller's units).
        Any configuration is accepted (a non-positive length is outside)."""
        x = self.configuration(kappa, phi, lengths, positive=False)
        n = self.n_segments
        k, p, ell = x[..., :n], x[..., n:2 * n], x[..., 2 * n:]
        ok = (self._limits.violation(k, ell) <= 1e-9) & (ell > 0).all(axis=-1)
        a = self._actuators
        if a is not None and a.limits is not None:
            d = a.displacements(k, p, ell)
            scale = np.maximum(np.abs(a.limits).max(axis=1), self._lengths)[:, None] * 1e-9
            inside = (d >= a.limits[:, None, 0] - scale) & (d <= a.limits[:, None, 1] + scale)
            ok = ok & inside.all(axis=(-2, -1))
        return ok

    def actuator_lengths(self, kappa: ArrayLike, phi: ArrayLike,
                         lengths: ArrayLike | None = None) -> FloatArray:
        """Lengths of the robot's tendons or chambers, shape (..., n, count) [length]:
        actuator j of segment i at angle ``offset_i + 2 pi j / count`` (see
        :mod:`ccik.actuators.routing`)."""
        a = self._require_actuators()
        x = self.configuration(kappa, phi, lengths)
        n = self.n_segments
        return a.lengths(x[..., :n], x[..., n:2 * n], x[..., 2 * n:])

    def configuration_from_actuators(self, values: ArrayLike
                                     ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(kappa, phi, lengths)`` (each (..., n)) from actuator lengths (..., n, count):
        exact for consistent values, least squares otherwise (inextensible segments keep
        their nominal lengths; a straight segment gets ``phi = 0``)."""
        a = self._require_actuators()
        v = as_float_array(values, "actuator lengths")
        if v.ndim < 2 or v.shape[-2:] != (self.n_segments, a.count):
            raise ShapeError(f"actuator lengths must have shape (..., {self.n_segments}, "
                             f"{a.count}); got shape {v.shape}")
        check_finite(v, "actuator lengths")
        return a.configuration(v, self._lengths, self._limits.extensible)

    def _require_actuators(self) -> BoundRouting:
        if self._actuators is None:
            raise InvalidOptionError("this robot has no actuators; build it with "
                                     "actuators=ccik.Tendons(...) or ccik.Bellows(...)")
        return self._actuators

    def configuration(self, kappa: ArrayLike, phi: ArrayLike,
                      lengths: ArrayLike | None = None, *,
                      positive: bool = True) -> FloatArray:
        """Checked configurations ``x = [kappa, phi, lengths]`` of shape (..., 3n)
        (lengths > 0 unless ``positive=False``)."""
        n = self.n_segments
        k = segment_array(kappa, "kappa", n)
        p = segment_array(phi, "phi", n)
        if lengths is None:
            ell = self._lengths
        else:
            ell = segment_array(lengths, "lengths", n)
            if positive:
                positive_lengths(ell, "lengths", " (a failed vvl run can end with virtual "
                                 "lengths <= 0, which are not a robot's: see "
                                 "IKResult.physical)")
                low, high = LENGTH_RANGE
                if ell.min(initial=low) < low or ell.max(initial=high) > high:
                    raise InvalidLengthError(
                        f"lengths must lie in [{low:g}, {high:g}] (beyond, the kinematics "
                        f"overflows double precision); got {_extreme(ell.ravel())}")
        if positive:
            bending_within_range(k, ell)
        try:
            k, p, ell = np.broadcast_arrays(k, p, ell)
        except ValueError as exc:
            raise ShapeError(
                f"kappa, phi and lengths must have broadcastable leading axes; got shapes "
                f"{np.shape(k)}, {np.shape(p)} and {np.shape(ell)}") from exc
        return np.concatenate([k, p, ell], axis=-1)

    def _flat(self, kappa: ArrayLike, phi: ArrayLike,
              lengths: ArrayLike | None) -> tuple[FloatArray, tuple[int, ...]]:
        x = self.configuration(kappa, phi, lengths)
        return np.ascontiguousarray(x.reshape(-1, 3 * self.n_segments)), x.shape[:-1]

    def frames(self, kappa: ArrayLike, phi: ArrayLike,
               lengths: ArrayLike | None = None) -> FloatArray:
        """Frames ``T_1 .. T_n`` at the end of every segment, shape (..., n, 4, 4)."""
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        out = np.empty((x.shape[0], n, 4, 4))
        run_batch(kinematics_batch.frames_batch, (x, n, out), x.shape[0], None,
                  "the forward kinematics")
        return out.reshape((*lead, n, 4, 4))

    def fk(self, kappa: ArrayLike, phi: ArrayLike,
           lengths: ArrayLike | None = None) -> FloatArray:
        """End-effector pose ``T_e = exp(V_1) ... exp(V_n)``, shape (..., 4, 4)."""
        return self.frames(kappa, phi, lengths)[..., -1, :, :]

    def jacobian(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                 *, wrt_lengths: bool = False) -> FloatArray:
        """Spatial Jacobian ``J_new = [J_kappa J_phi (J_l)]``, shape (..., 6, 2n or 3n).

        Rows are the spatial twist ``[omega; v]`` of ``dT_e T_e^-1`` (base
        frame); columns are ordered ``[kappa_1..kappa_n, phi_1..phi_n]`` and,
        with ``wrt_lengths=True``, ``l_1..l_n`` (the paper's ``x_new``).
        Closed form, exact at kappa = 0 (see ``ccik._kernels.geometry.segment``).
        """
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        cols = 3 * n if bool_option(wrt_lengths, "wrt_lengths") else 2 * n
        out = np.empty((x.shape[0], 6, cols))
        run_batch(kinematics_batch.jacobian_batch, (x, n, cols, out), x.shape[0], None,
                  "the Jacobian")
        return out.reshape((*lead, 6, cols))

    def backbone(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                 *, points_per_segment: int = 33) -> FloatArray:
        """Points along every arc in the base frame, shape (..., n, points_per_segment, 3).

        Point j of segment i lies at arc length ``j / (points_per_segment - 1) * l_i``
        from the segment's base; the first point of segment i + 1 equals the
        last point of segment i.
        """
        pts = int_option(points_per_segment, "points_per_segment", low=2, high=100_000)
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        out = np.empty((x.shape[0], n, pts, 3))
        run_batch(kinematics_batch.backbone_batch, (x, n, pts, out), x.shape[0], None,
                  "the backbone points")
        return out.reshape((*lead, n, pts, 3))


    def clearance(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                  *, scene: Scene) -> FloatArray:
        """Signed distances from the body's surface to each obstacle's, shape (..., M)
        for the M obstacles of ``scene`` (a :class:`ccik.Scene`) [length]: negative where
        they overlap. The body is the tube of :attr:`radius` around the backbone's arcs,
        which are checked whole, not at sample points (:mod:`ccik.scene`)."""
        return self.closest(kappa, phi, lengths, scene=scene).distance

    def closest(self, kappa: ArrayLike, phi: ArrayLike, lengths: ArrayLike | None = None,
                *, scene: Scene) -> Closest:
        """:meth:`clearance` with where it is attained: the :class:`ccik.scene.Closest`
        signed distances (..., M), and for each obstacle the segment, the arc length from
        that segment's base and the backbone point (..., M, 3) nearest to it."""
        if not isinstance(scene, Scene):
            raise InputTypeError(f"scene must be a ccik.Scene; got {type(scene).__name__}")
        x, lead = self._flat(kappa, phi, lengths)
        n = self.n_segments
        N, M, R = x.shape[0], len(scene), len(scene.rows)
        distance = np.empty((N, R))
        segment = np.zeros((N, R), dtype=np.int64)
        arc = np.zeros((N, R))
        point = np.zeros((N, R, 3))
        tol = CLEARANCE_TOLERANCE * self._total_length
        deep = MESH_DEPTH_TOLERANCE * self._total_length
        run_batch(clearance_batch.clearance_batch,
                  (x, n, self._radius, scene.rows, tol, deep, distance, segment, arc, point),
                  N, None, "the clearance queries")
        cols = scene.columns
        return Closest.frozen(distance[:, cols].reshape((*lead, M)),
                              segment[:, cols].reshape((*lead, M)),
                              arc[:, cols].reshape((*lead, M)),
                              point[:, cols].reshape((*lead, M, 3)))


def _check_path(path: Any) -> None:
    """Refuse what is not a file path (a str or os.PathLike), saying what was given."""
    if isinstance(path, bool) or not isinstance(path, str | os.PathLike):
        raise InputTypeError(f"a robot file path must be a str or pathlib.Path; got "
                             f"{type(path).__name__} ({path!r:.60})")


def _body_radius(value: Any, n: int) -> FloatArray:
    """The body radius (n,): a scalar or one value per segment, finite and >= 0."""
    arr = as_float_array(value, "radius")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(f"radius must be a scalar or one value per segment, shape ({n},); "
                         f"got shape {arr.shape}")
    check_finite(arr, "radius")
    if (arr < 0.0).any():
        raise InvalidOptionError(f"radius must be >= 0 (the body's radius); got "
                                 f"{arr.tolist()}")
    arr.flags.writeable = False
    return arr


def _extreme(L: FloatArray) -> str:
    """The length farthest outside :data:`LENGTH_RANGE`, for an error message."""
    i = int(np.argmax(np.abs(np.log10(L))))
    return f"lengths[{i}] = {L[i]:g}"
