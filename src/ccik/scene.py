"""Obstacles and scenes: what the robot's body must stay clear of.

Every obstacle is convex and given in the robot's base frame and length unit:
:class:`Sphere`, :class:`Capsule` (a segment swept by a ball), :class:`Box` (oriented)
and :class:`HalfSpace` (a floor or a wall: the free side is where its normal points).
A :class:`Scene` is a tuple of obstacles; it is read from and written to TOML
(``[[obstacles]]`` tables, in a file of its own or inside a robot file:
:mod:`ccik.scene_file`).

The robot's body is the tube of :attr:`ccik.Robot.radius` around its backbone arcs, and
:meth:`ccik.Robot.clearance` gives the signed distance from its surface to each
obstacle's (negative when they overlap). It is exact against the continuous arcs: in
closed form for spheres and half-spaces, and for capsules and boxes by a branch and
bound over the arcs' chords whose result is never below the true distance and at most
:data:`CLEARANCE_TOLERANCE` times the robot's length above it
(:mod:`ccik._kernels.geometry.clearance`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccik._kernels.geometry import clearance as _kernel
from ccik._validation import as_float_array, check_finite
from ccik.errors import CcikError, InputTypeError, InvalidOptionError, SceneFileError, ShapeError
from ccik.scene_file import read_scene_data, write_scene_data

Vector = tuple[float, float, float]

CLEARANCE_TOLERANCE = 1e-12
"""The clearance of a capsule or a box is at most this many robot lengths
(``total_length``) above the true distance, and never below it."""

ROTATION_TOLERANCE = 1e-9
"""A box's rotation must be orthonormal with determinant +1 to this (max abs error)."""


def _vector(value: ArrayLike, name: str) -> Vector:
    arr = as_float_array(value, name)
    if arr.shape != (3,):
        raise ShapeError(f"{name} must be a point or vector of shape (3,); got shape "
                         f"{arr.shape}")
    check_finite(arr, name)
    x, y, z = arr.tolist()
    return (x, y, z)


def _length(value: Any, name: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputTypeError(f"{name} must be a number; got {type(value).__name__} "
                             f"({value!r:.40})")
    v = float(value)
    if not np.isfinite(v) or v < 0.0 or (positive and v == 0.0):
        raise InvalidOptionError(f"{name} must be finite and {'> 0' if positive else '>= 0'}"
                                 f"; got {v}")
    return v


class Obstacle:
    """Base of the obstacles: a convex set in the robot's base frame."""

    kind: ClassVar[str]

    def row(self) -> NDArray[np.float64]:
        """The kernel's row (:data:`ccik._kernels.geometry.clearance.N_OBSTACLE`,)."""
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """The obstacle's TOML table (``kind`` and its fields)."""
        out: dict[str, Any] = {"kind": self.kind}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            out[f.name] = [list(r) for r in value] if f.name == "rotation" else (
                list(value) if isinstance(value, tuple) else value)
        return out


@dataclass(frozen=True, init=False)
class Sphere(Obstacle):
    """A ball of ``radius`` >= 0 around ``center`` (3,)."""

    center: Vector
    radius: float
    kind: ClassVar[str] = "sphere"

    def __init__(self, center: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "center", _vector(center, "center"))
        object.__setattr__(self, "radius", _length(radius, "radius"))

    def row(self) -> NDArray[np.float64]:
        r = np.zeros(_kernel.N_OBSTACLE)
        r[_kernel.KIND] = _kernel.SPHERE
        r[1:4] = self.center
        r[4] = self.radius
        return r


@dataclass(frozen=True, init=False)
class Capsule(Obstacle):
    """The points within ``radius`` >= 0 of the segment from ``a`` to ``b`` (3,) each (a
    rod, a tool shaft, a vessel's straight piece)."""

    a: Vector
    b: Vector
    radius: float
    kind: ClassVar[str] = "capsule"

    def __init__(self, a: ArrayLike, b: ArrayLike, radius: float) -> None:
        object.__setattr__(self, "a", _vector(a, "a"))
        object.__setattr__(self, "b", _vector(b, "b"))
        object.__setattr__(self, "radius", _length(radius, "radius"))

    def row(self) -> NDArray[np.float64]:
        r = np.zeros(_kernel.N_OBSTACLE)
        r[_kernel.KIND] = _kernel.CAPSULE
        r[1:4] = self.a
        r[4:7] = self.b
        r[7] = self.radius
        return r


@dataclass(frozen=True, init=False)
class Box(Obstacle):
    """A box of ``half_extents`` (3,) >= 0 around ``center`` (3,), its axes the columns of
    ``rotation`` (3, 3; default the base frame's axes)."""

    center: Vector
    half_extents: Vector
    rotation: tuple[Vector, Vector, Vector]
    kind: ClassVar[str] = "box"

    def __init__(self, center: ArrayLike, half_extents: ArrayLike,
                 rotation: ArrayLike | None = None) -> None:
        object.__setattr__(self, "center", _vector(center, "center"))
        half = _vector(half_extents, "half_extents")
        if min(half) < 0.0:
            raise InvalidOptionError(f"half_extents must be >= 0; got {list(half)}")
        object.__setattr__(self, "half_extents", half)
        R = np.eye(3) if rotation is None else as_float_array(rotation, "rotation")
        if R.shape != (3, 3):
            raise ShapeError(f"rotation must have shape (3, 3); got shape {R.shape}")
        check_finite(R, "rotation")
        off = float(np.abs(R.T @ R - np.eye(3)).max())
        if off > ROTATION_TOLERANCE or np.linalg.det(R) < 0.0:
            raise InvalidOptionError(
                f"rotation must be a rotation matrix (orthonormal, det +1, to "
                f"{ROTATION_TOLERANCE:g}); got |R^T R - I| = {off:.3g}, det "
                f"{np.linalg.det(R):.6g}")
        rows = R.tolist()
        object.__setattr__(self, "rotation", tuple((r[0], r[1], r[2]) for r in rows))

    def row(self) -> NDArray[np.float64]:
        r = np.zeros(_kernel.N_OBSTACLE)
        r[_kernel.KIND] = _kernel.BOX
        r[1:4] = self.center
        r[4:7] = self.half_extents
        r[7:16] = np.asarray(self.rotation).ravel()
        return r


@dataclass(frozen=True, init=False)
class HalfSpace(Obstacle):
    """The side of the plane through ``point`` (3,) away from ``normal`` (3,, any
    non-zero length; stored unit): the free side is where the normal points (a floor:
    ``HalfSpace([0, 0, -0.01], [0, 0, 1])``)."""

    point: Vector
    normal: Vector
    kind: ClassVar[str] = "half-space"

    def __init__(self, point: ArrayLike, normal: ArrayLike) -> None:
        object.__setattr__(self, "point", _vector(point, "point"))
        v = np.asarray(_vector(normal, "normal"))
        norm = float(np.linalg.norm(v))
        if not norm > 0.0:
            raise InvalidOptionError("normal must be a non-zero vector; got [0, 0, 0]")
        x, y, z = (v / norm).tolist()
        object.__setattr__(self, "normal", (x, y, z))

    def row(self) -> NDArray[np.float64]:
        r = np.zeros(_kernel.N_OBSTACLE)
        r[_kernel.KIND] = _kernel.HALF_SPACE
        r[1:4] = self.point
        r[4:7] = self.normal
        return r


KINDS: dict[str, type[Obstacle]] = {cls.kind: cls for cls in (Sphere, Capsule, Box, HalfSpace)}
"""The obstacle kinds of a scene file's ``kind`` key."""


class Scene:
    """The obstacles (any iterable of :class:`Sphere`, :class:`Capsule`, :class:`Box`,
    :class:`HalfSpace`) of a robot's surroundings, in its base frame and length unit.
    Immutable; ``len``, iteration and indexing give the obstacles in order (the order of
    the columns of :meth:`ccik.Robot.clearance`)."""

    def __init__(self, obstacles: Iterable[Obstacle] = ()) -> None:
        if isinstance(obstacles, Obstacle):
            obstacles = (obstacles,)
        items = tuple(obstacles)
        for i, ob in enumerate(items):
            if not isinstance(ob, Obstacle):
                raise InputTypeError(f"obstacles[{i}] must be a ccik.Sphere, Capsule, Box "
                                     f"or HalfSpace; got {type(ob).__name__}")
        self._obstacles = items
        rows = np.array([ob.row() for ob in items]).reshape(len(items), _kernel.N_OBSTACLE)
        rows.flags.writeable = False
        self._rows = rows

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._obstacles

    @property
    def rows(self) -> NDArray[np.float64]:
        """The obstacles as the kernel's rows (M, N_OBSTACLE), read-only."""
        return self._rows

    def kernel_rows(self, unit: float) -> NDArray[np.float64]:
        """The rows with every length divided by ``unit`` (the IK kernel's units: the
        robot's ``length_unit``); directions and rotations stay."""
        rows = np.array(self._rows)
        for r in rows:
            kind = int(r[_kernel.KIND])
            count = {_kernel.SPHERE: 4, _kernel.CAPSULE: 7, _kernel.BOX: 6,
                     _kernel.HALF_SPACE: 3}[kind]
            r[1:1 + count] /= unit
        return rows

    def __len__(self) -> int:
        return len(self._obstacles)

    def __iter__(self) -> Iterator[Obstacle]:
        return iter(self._obstacles)

    def __getitem__(self, i: int) -> Obstacle:
        return self._obstacles[i]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scene) and self._obstacles == other._obstacles

    def __hash__(self) -> int:
        return hash(self._obstacles)

    def __repr__(self) -> str:
        return f"Scene({list(self._obstacles)!r})"

    def to_dict(self) -> dict[str, Any]:
        """The scene file's content: ``{"obstacles": [table, ...]}``."""
        return {"obstacles": [ob.to_dict() for ob in self._obstacles]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scene:
        """Inverse of :meth:`to_dict`; errors name the obstacle and key."""
        if not isinstance(data, dict) or "obstacles" not in data:
            raise InvalidOptionError("a scene description is a dict with 'obstacles' (a "
                                     "list of tables with a 'kind')")
        tables = data["obstacles"]
        if not isinstance(tables, list):
            raise InvalidOptionError(f"'obstacles' must be a list of tables ([[obstacles]]); "
                                     f"got {type(tables).__name__}")
        return cls(_obstacle(table, i) for i, table in enumerate(tables))

    @classmethod
    def from_file(cls, path: str | Path) -> Scene:
        """The scene of a TOML file: a scene file, or a robot file with ``[[obstacles]]``."""
        data = read_scene_data(path)
        try:
            return cls.from_dict(data)
        except CcikError as exc:
            raise SceneFileError(f"{path}: {exc}") from exc

    def to_file(self, path: str | Path) -> None:
        """Write this scene as a TOML scene file (read back equal by :meth:`from_file`)."""
        write_scene_data(self.to_dict(), path)


@dataclass(frozen=True)
class Closest:
    """Where the body comes closest to each obstacle (:meth:`ccik.Robot.closest`), for
    configurations of batch shape (...) and M obstacles; arrays read-only."""

    distance: NDArray[np.float64]
    """(..., M) signed distance from the body's surface to the obstacle's [length]."""
    segment: NDArray[np.int64]
    """(..., M) the segment (0-based) of the closest backbone point."""
    arc_length: NDArray[np.float64]
    """(..., M) its arc length from that segment's base [length]."""
    point: NDArray[np.float64]
    """(..., M, 3) the closest backbone point in the base frame [length]."""

    @classmethod
    def frozen(cls, distance: NDArray[np.float64], segment: NDArray[np.int64],
               arc_length: NDArray[np.float64], point: NDArray[np.float64]) -> Closest:
        for arr in (distance, segment, arc_length, point):
            arr.flags.writeable = False
        return cls(distance, segment, arc_length, point)


def _obstacle(table: Any, i: int) -> Obstacle:
    where = f"obstacles[{i}]"
    if not isinstance(table, dict):
        raise InvalidOptionError(f"{where} must be a table with a 'kind'; got "
                                 f"{type(table).__name__}")
    kind = table.get("kind")
    if kind not in KINDS:
        raise InvalidOptionError(f"{where}: 'kind' must be one of {list(KINDS)}; got {kind!r}")
    cls = KINDS[kind]
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    required = [n for n in names if not (cls is Box and n == "rotation")]
    unknown = sorted(set(table) - {"kind", *names})
    if unknown:
        raise InvalidOptionError(f"{where} ({kind}): unknown key(s) {unknown}; valid keys "
                                 f"are {['kind', *names]}")
    missing = [n for n in required if n not in table]
    if missing:
        raise InvalidOptionError(f"{where} ({kind}): missing key(s) {missing}")
    try:
        return cls(**{n: table[n] for n in names if n in table})
    except CcikError as exc:
        raise type(exc)(f"{where} ({kind}): {exc}") from exc
