"""Obstacles and scenes: what the robot's body must stay clear of.

Obstacles are given in the robot's base frame and length unit: the convex
:class:`Sphere`, :class:`Capsule` (a segment swept by a ball), :class:`Box` (oriented)
and :class:`HalfSpace` (a floor or a wall: the free side is where its normal points), and
the :class:`Mesh` of triangles (a part, an organ's surface: read from STL, OBJ, PLY ...
with trimesh, ccik's extra ``mesh``).
A :class:`Scene` is a tuple of obstacles; it is read from and written to TOML
(``[[obstacles]]`` tables, in a file of its own or inside a robot file:
:mod:`ccik.scene_file`).

The robot's body is the tube of :attr:`ccik.Robot.radius` around its backbone arcs, and
:meth:`ccik.Robot.clearance` gives the signed distance from its surface to each
obstacle's (negative when they overlap). It is exact against the continuous arcs: in
closed form for spheres and half-spaces, and for capsules, boxes and meshes by a branch
and bound over the arcs' chords whose result is never below the true distance and at
most :data:`CLEARANCE_TOLERANCE` times the robot's length above it
(:mod:`ccik._kernels.geometry.clearance`). A body that enters a closed mesh gets minus
how deep its backbone goes, less its radius, to :data:`MESH_DEPTH_TOLERANCE`.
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
from ccik._kernels.geometry import mesh as _mesh
from ccik._validation import as_float_array, check_finite
from ccik.errors import CcikError, InputTypeError, InvalidOptionError, SceneFileError, ShapeError
from ccik.scene_file import read_scene_data, write_scene_data

Vector = tuple[float, float, float]

CLEARANCE_TOLERANCE = 1e-12
"""The clearance of a capsule or a box is at most this many robot lengths
(``total_length``) above the true distance, and never below it."""

MESH_DEPTH_TOLERANCE = 1e-3
"""Where the backbone enters a closed mesh, its depth (the largest distance to the
surface of a backbone point inside) is at most this many robot lengths below the truth
(a distance that is not a depth, a clear body's, is exact to :data:`CLEARANCE_TOLERANCE`)."""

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
    """Base of the obstacles: a set in the robot's base frame."""

    kind: ClassVar[str]

    def row(self) -> NDArray[np.float64]:
        """The kernel's row (:data:`ccik._kernels.geometry.clearance.N_OBSTACLE`,)."""
        raise NotImplementedError

    def rows(self) -> NDArray[np.float64]:
        """The kernel's rows (k, N_OBSTACLE): one, but a mesh's header and triangles."""
        return self.row()[None, :]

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


class Mesh(Obstacle):
    """A surface of triangles: ``vertices`` (V, 3) and ``faces`` (F, 3) of vertex indices
    (0-based). A mesh whose every edge joins two faces wound oppositely (watertight and
    consistently wound) is :attr:`closed`: a solid, whose inside counts as overlapping
    (its faces are then turned to wind anticlockwise seen from outside). Any other mesh
    is a surface without inside (a sheet, a membrane). Immutable; equal when the vertices
    and faces are.

    Clearance is exact against every triangle (no hierarchy: its cost grows with the
    number of faces; a few thousand is reasonable)."""

    kind: ClassVar[str] = "mesh"

    def __init__(self, vertices: ArrayLike, faces: ArrayLike, *,
                 source: str | None = None) -> None:
        v = as_float_array(vertices, "vertices")
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
            raise ShapeError(f"vertices must have shape (V, 3) with V >= 3; got shape "
                             f"{v.shape}")
        check_finite(v, "vertices")
        f = np.asarray(faces)
        if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
            raise ShapeError(f"faces must have shape (F, 3) with F >= 1 (vertex indices); "
                             f"got shape {f.shape}")
        if not np.issubdtype(f.dtype, np.integer) and (
                not np.issubdtype(f.dtype, np.floating) or (f != np.round(f)).any()):
            raise InputTypeError(f"faces must hold integer vertex indices; got dtype "
                                 f"{f.dtype}")
        f = f.astype(np.int64)
        if f.min() < 0 or f.max() >= len(v):
            raise InvalidOptionError(f"faces must index the {len(v)} vertices (0 to "
                                     f"{len(v) - 1}); got indices {int(f.min())} to "
                                     f"{int(f.max())}")
        closed = _closed(f)
        if closed and _signed_volume(v, f) < 0.0:
            f = f[:, [0, 2, 1]]  # wind anticlockwise seen from outside
        v = np.array(v)
        f = np.ascontiguousarray(f)
        v.flags.writeable = False
        f.flags.writeable = False
        self._vertices, self._faces, self._closed, self._source = v, f, closed, source

    @classmethod
    def from_file(cls, path: str | Path, *, scale: float = 1.0,
                  offset: ArrayLike = (0.0, 0.0, 0.0)) -> Mesh:
        """The mesh of a file trimesh reads (STL, OBJ, PLY, OFF, GLB ...; several bodies
        are joined), its vertices multiplied by ``scale`` and moved by ``offset`` (3,)
        (a part drawn in mm for a robot in m: ``scale=0.001``). Needs the extra ``mesh``."""
        from ccik._extras import require

        trimesh = require("trimesh", "mesh", "reading a mesh file")
        factor = _length(scale, "scale", positive=True)
        shift = np.asarray(_vector(offset, "offset"))
        p = Path(path)
        if not p.is_file():
            raise SceneFileError(f"mesh file {p} does not exist or is not a file")
        try:
            loaded = trimesh.load(p, force="mesh")
        except Exception as exc:  # trimesh raises many kinds on a bad file
            raise SceneFileError(f"mesh file {p}: trimesh cannot read it: {exc}") from exc
        faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))))
        if faces.ndim != 2 or len(faces) == 0:
            raise SceneFileError(f"mesh file {p}: no triangles in it")
        vertices = np.asarray(loaded.vertices, dtype=float) * factor + shift
        return cls(vertices, faces, source=str(p))

    @property
    def vertices(self) -> NDArray[np.float64]:
        """(V, 3) the corners [length], read-only."""
        return self._vertices

    @property
    def faces(self) -> NDArray[np.int64]:
        """(F, 3) vertex indices of each triangle (anticlockwise from outside when
        closed), read-only."""
        return self._faces

    @property
    def closed(self) -> bool:
        """Whether the mesh bounds a solid (watertight, consistently wound)."""
        return self._closed

    @property
    def source(self) -> str | None:
        """The file it was read from, if any."""
        return self._source

    def rows(self) -> NDArray[np.float64]:
        tri = self._vertices[self._faces]  # (F, 3 corners, 3)
        area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        tri = tri[area > 0.0]  # a degenerate face lies on its neighbours' edges
        out = np.zeros((1 + len(tri), _kernel.N_OBSTACLE))
        lo, hi = self._vertices.min(axis=0), self._vertices.max(axis=0)
        centre = 0.5 * (lo + hi)
        out[0, _kernel.KIND] = _kernel.MESH
        out[0, _mesh.COUNT] = len(tri)
        out[0, _mesh.CENTRE:_mesh.CENTRE + 3] = centre
        out[0, _mesh.BOUND] = np.linalg.norm(self._vertices - centre, axis=1).max()
        out[0, _mesh.CLOSED] = float(self._closed)
        out[1:, _kernel.KIND] = _kernel.TRIANGLE
        out[1:, 1:10] = tri.reshape(-1, 9)
        mid = tri.mean(axis=1)
        out[1:, _mesh.TRIANGLE_CENTRE:_mesh.TRIANGLE_CENTRE + 3] = mid
        out[1:, _mesh.TRIANGLE_BOUND] = np.linalg.norm(tri - mid[:, None], axis=2).max(axis=1)
        return out

    def row(self) -> NDArray[np.float64]:
        header: NDArray[np.float64] = self.rows()[0]
        return header

    def to_dict(self) -> dict[str, Any]:
        """The TOML table: the vertices and faces inline (a scene file that names a mesh
        file is read by :meth:`ccik.Scene.from_file`)."""
        return {"kind": self.kind, "vertices": self._vertices.tolist(),
                "faces": self._faces.tolist()}

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Mesh) and np.array_equal(self._vertices, other._vertices)
                and np.array_equal(self._faces, other._faces))

    def __hash__(self) -> int:
        return hash((self._vertices.tobytes(), self._faces.tobytes()))

    def __repr__(self) -> str:
        where = f", source={self._source!r}" if self._source else ""
        return (f"Mesh({len(self._vertices)} vertices, {len(self._faces)} faces, "
                f"{'closed' if self._closed else 'open'}{where})")


def _closed(faces: NDArray[np.int64]) -> bool:
    """Every directed edge once, and its reverse once: watertight, consistently wound."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    if (directed[:, 0] == directed[:, 1]).any():
        return False
    forward = {tuple(e) for e in directed.tolist()}
    if len(forward) != len(directed):
        return False
    return all((b, a) in forward for a, b in forward)


def _signed_volume(v: NDArray[np.float64], faces: NDArray[np.int64]) -> float:
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


KINDS: dict[str, type[Obstacle]] = {cls.kind: cls for cls in (Sphere, Capsule, Box, HalfSpace,
                                                             Mesh)}
"""The obstacle kinds of a scene file's ``kind`` key."""


class Scene:
    """The obstacles (any iterable of :class:`Sphere`, :class:`Capsule`, :class:`Box`,
    :class:`HalfSpace`, :class:`Mesh`) of a robot's surroundings, in its base frame and
    length unit.
    Immutable; ``len``, iteration and indexing give the obstacles in order (the order of
    the columns of :meth:`ccik.Robot.clearance`)."""

    def __init__(self, obstacles: Iterable[Obstacle] = ()) -> None:
        if isinstance(obstacles, Obstacle):
            obstacles = (obstacles,)
        items = tuple(obstacles)
        for i, ob in enumerate(items):
            if not isinstance(ob, Obstacle):
                raise InputTypeError(f"obstacles[{i}] must be a ccik.Sphere, Capsule, Box, "
                                     f"HalfSpace or Mesh; got {type(ob).__name__}")
        self._obstacles = items
        parts = [ob.rows() for ob in items]
        rows = np.concatenate(parts) if parts else np.zeros((0, _kernel.N_OBSTACLE))
        rows.flags.writeable = False
        self._rows = rows
        columns = np.cumsum([0] + [len(p) for p in parts[:-1]]).astype(np.int64)
        columns = columns[:len(items)]
        columns.flags.writeable = False
        self._columns = columns

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        return self._obstacles

    @property
    def rows(self) -> NDArray[np.float64]:
        """The obstacles as the kernel's rows (R, N_OBSTACLE), read-only: one per
        obstacle, but a mesh's header row and one row per triangle."""
        return self._rows

    @property
    def columns(self) -> NDArray[np.int64]:
        """(M,) the row of each obstacle among :attr:`rows` (a mesh's: its header)."""
        return self._columns

    def kernel_rows(self, unit: float) -> NDArray[np.float64]:
        """The rows with every length divided by ``unit`` (the IK kernel's units: the
        robot's ``length_unit``); directions and rotations stay."""
        rows = np.array(self._rows)
        for r in rows:
            kind = int(r[_kernel.KIND])
            first, count = {_kernel.SPHERE: (1, 4), _kernel.CAPSULE: (1, 7),
                            _kernel.BOX: (1, 6), _kernel.HALF_SPACE: (1, 3),
                            _kernel.MESH: (_mesh.CENTRE, 4),
                            _kernel.TRIANGLE: (1, _mesh.TRIANGLE_BOUND)}[kind]
            r[first:first + count] /= unit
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
    def from_dict(cls, data: dict[str, Any], base: str | Path | None = None) -> Scene:
        """Inverse of :meth:`to_dict`; errors name the obstacle and key. A mesh's
        ``file`` is relative to ``base`` (a folder; default the working directory)."""
        if not isinstance(data, dict) or "obstacles" not in data:
            raise InvalidOptionError("a scene description is a dict with 'obstacles' (a "
                                     "list of tables with a 'kind')")
        tables = data["obstacles"]
        if not isinstance(tables, list):
            raise InvalidOptionError(f"'obstacles' must be a list of tables ([[obstacles]]); "
                                     f"got {type(tables).__name__}")
        return cls(_obstacle(table, i, Path(base or ".")) for i, table in enumerate(tables))

    @classmethod
    def from_file(cls, path: str | Path) -> Scene:
        """The scene of a TOML file: a scene file, or a robot file with ``[[obstacles]]``."""
        data = read_scene_data(path)
        try:
            return cls.from_dict(data, Path(path).parent)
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


MESH_KEYS = ("file", "scale", "offset", "vertices", "faces")
"""A mesh table's keys: ``file`` (read by :meth:`Mesh.from_file`, relative to the scene
file's folder) with optional ``scale`` and ``offset``, or ``vertices`` and ``faces``."""


def _mesh_table(table: dict[str, Any], where: str, base: Path) -> Mesh:
    unknown = sorted(set(table) - {"kind", *MESH_KEYS})
    if unknown:
        raise InvalidOptionError(f"{where} (mesh): unknown key(s) {unknown}; valid keys are "
                                 f"{['kind', *MESH_KEYS]}")
    inline = "vertices" in table or "faces" in table
    if ("file" in table) == inline:
        raise InvalidOptionError(f"{where} (mesh): give either 'file' or both 'vertices' "
                                 f"and 'faces'")
    if inline:
        missing = [k for k in ("vertices", "faces") if k not in table]
        if missing or "scale" in table or "offset" in table:
            raise InvalidOptionError(f"{where} (mesh): an inline mesh needs 'vertices' and "
                                     f"'faces' (and takes no 'scale' or 'offset')")
        try:
            return Mesh(table["vertices"], table["faces"])
        except CcikError as exc:
            raise type(exc)(f"{where} (mesh): {exc}") from exc
    if not isinstance(table["file"], str):
        raise InputTypeError(f"{where} (mesh): 'file' must be a path string; got "
                             f"{type(table['file']).__name__}")
    path = Path(table["file"])
    try:
        return Mesh.from_file(path if path.is_absolute() else base / path,
                              scale=table.get("scale", 1.0),
                              offset=table.get("offset", (0.0, 0.0, 0.0)))
    except CcikError as exc:
        raise type(exc)(f"{where} (mesh): {exc}") from exc


def _obstacle(table: Any, i: int, base: Path) -> Obstacle:
    where = f"obstacles[{i}]"
    if not isinstance(table, dict):
        raise InvalidOptionError(f"{where} must be a table with a 'kind'; got "
                                 f"{type(table).__name__}")
    kind = table.get("kind")
    if kind not in KINDS:
        raise InvalidOptionError(f"{where}: 'kind' must be one of {list(KINDS)}; got {kind!r}")
    if kind == Mesh.kind:
        return _mesh_table(table, where, base)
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
