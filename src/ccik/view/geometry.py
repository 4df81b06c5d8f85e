"""What the viewer draws, as plain arrays: a tube mesh per segment, colours, the camera."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from ccik.report.style import OKABE_ITO
from ccik.robot import Robot
from ccik.scene import Box, Capsule, HalfSpace, Mesh, Obstacle, Sphere
from ccik.solvers.result import COIL_ANGLE

FloatArray = NDArray[np.float64]

SEGMENT_COLORS = tuple(OKABE_ITO[c] for c in ("blue", "orange", "purple", "sky", "yellow",
                                               "black", "grey"))
"""One colour per segment, cycled (vermillion marks a coiled segment, green the target)."""
COILED_COLOR = OKABE_ITO["vermillion"]
TARGET_COLOR = OKABE_ITO["green"]
OBSTACLE_COLOR = (150, 150, 160)
NEAR = 0.01
"""A segment within this many robot lengths of an obstacle is drawn in vermillion."""


def rgb(color: str) -> tuple[int, int, int]:
    """``#RRGGBB`` -> (r, g, b) in 0..255."""
    return int(color[1:3], 16), int(color[3:5], 16), int(color[5:7], 16)


def segment_color(i: int, coiled: bool) -> str:
    """Segment i's colour: its own, or vermillion when coiled."""
    return COILED_COLOR if coiled else SEGMENT_COLORS[i % len(SEGMENT_COLORS)]


def clearance_color(relative: float) -> str | None:
    """The colour of a segment whose clearance is ``relative`` robot lengths: vermillion
    within :data:`NEAR` (in contact, or overlapping when negative), else None (its own)."""
    return OKABE_ITO["vermillion"] if relative <= NEAR else None


def draw_obstacle(scene: Any, name: str, ob: Obstacle, total: float) -> None:
    """Add obstacle ``ob`` to a viser scene under ``name`` (a half-space as a square slab
    of 2.5 robot lengths on its plane)."""
    color = OBSTACLE_COLOR
    if isinstance(ob, Sphere):
        scene.add_icosphere(name, radius=max(ob.radius, 1e-3 * total), color=color,
                            position=ob.center, opacity=0.7)
    elif isinstance(ob, Capsule):
        a, b = np.asarray(ob.a), np.asarray(ob.b)
        axis = b - a
        height = float(np.linalg.norm(axis))
        r = max(ob.radius, 1e-3 * total)
        if height > 0.0:
            scene.add_cylinder(f"{name}/shaft", radius=r, height=height, color=color,
                               position=tuple((a + b) / 2), wxyz=towards_z(axis / height),
                               opacity=0.7)
        for end, p in (("a", a), ("b", b)):
            scene.add_icosphere(f"{name}/{end}", radius=r, color=color, position=tuple(p),
                                opacity=0.7)
    elif isinstance(ob, Box):
        x, y, z, w = Rotation.from_matrix(np.asarray(ob.rotation)).as_quat()
        scene.add_box(name, color=color, dimensions=tuple(2.0 * np.asarray(ob.half_extents)),
                      position=ob.center, wxyz=(w, x, y, z), opacity=0.7)
    elif isinstance(ob, HalfSpace):
        normal = np.asarray(ob.normal)
        thick = 0.002 * total
        centre = np.asarray(ob.point) - 0.5 * thick * normal
        scene.add_box(name, color=color, dimensions=(2.5 * total, 2.5 * total, thick),
                      position=tuple(centre), wxyz=towards_z(normal), opacity=0.5)
    elif isinstance(ob, Mesh):
        scene.add_mesh_simple(name, np.asarray(ob.vertices, dtype=np.float32),
                              np.asarray(ob.faces, dtype=np.uint32), color=color,
                              opacity=0.7, side="double")


def towards_z(direction: FloatArray) -> tuple[float, float, float, float]:
    """The unit quaternion (w, x, y, z) of the shortest rotation taking the z axis onto
    the unit vector ``direction``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, direction)
    s, c = float(np.linalg.norm(axis)), float(z @ direction)
    if s < 1e-12:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 1.0, 0.0, 0.0)
    half = 0.5 * math.atan2(s, c)
    x, y, zc = axis / s * math.sin(half)
    return (math.cos(half), float(x), float(y), float(zc))


def coiled_segments(kappa: FloatArray, lengths: FloatArray) -> NDArray[np.bool_]:
    """(n,) whether each segment is bent past a full turn (``|kappa l| > 2 pi``)."""
    return np.asarray(np.abs(kappa * lengths) > COIL_ANGLE)


def tube(points: FloatArray, radius: float, sides: int = 16) -> tuple[FloatArray,
                                                                      NDArray[np.int32]]:
    """Vertices (m * sides, 3) and triangles (2 (m - 1) sides, 3) of a tube of ``radius``
    around the polyline ``points`` (m, 3), with rotation-minimising frames (the normal is
    carried along by projection, so the tube does not twist)."""
    p = np.asarray(points, dtype=float)
    m = p.shape[0]
    d = np.gradient(p, axis=0) if m > 2 else np.repeat((p[1:] - p[:1]), m, axis=0)
    t = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    helper = np.array([1.0, 0.0, 0.0]) if abs(t[0, 0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    normal = np.cross(t[0], helper)
    normal /= np.linalg.norm(normal)
    normals = np.empty_like(p)
    for row in range(m):
        normal = normal - (normal @ t[row]) * t[row]
        normal /= np.linalg.norm(normal)
        normals[row] = normal
    binormals = np.cross(t, normals)
    a = np.linspace(0.0, 2.0 * math.pi, sides, endpoint=False)
    ring = (np.cos(a)[None, :, None] * normals[:, None, :]
            + np.sin(a)[None, :, None] * binormals[:, None, :])
    vertices = (p[:, None, :] + radius * ring).reshape(-1, 3)
    j, i = np.meshgrid(np.arange(m - 1), np.arange(sides), indexing="ij")
    a0 = j * sides + i
    a1 = j * sides + (i + 1) % sides
    b0, b1 = a0 + sides, a1 + sides
    faces = np.concatenate([np.stack([a0, a1, b1], -1).reshape(-1, 3),
                            np.stack([a0, b1, b0], -1).reshape(-1, 3)])
    return vertices, faces.astype(np.int32)


def tube_radius(robot: Robot) -> float:
    """Drawing radius of the backbone: 2.5% of the robot's length."""
    return 0.025 * robot.total_length


def camera(robot: Robot, fov: float) -> tuple[FloatArray, FloatArray]:
    """(position, look_at) of a camera with vertical field of view ``fov`` [rad] that
    frames a sphere of radius ``L`` about ``(0, 0, 0.4 L)``: the robot's reach when
    bent within a half turn, so it fills the view."""
    total = robot.total_length
    centre = np.array([0.0, 0.0, 0.4 * total])
    distance = total / math.sin(fov / 2)
    direction = np.array([1.0, -1.1, 0.55])
    return centre + distance * direction / np.linalg.norm(direction), centre


def initial_configuration(robot: Robot) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A gentle bend within the limits (each segment 0.6 rad, planes 120 degrees apart),
    so the first view shows every segment."""
    n = robot.n_segments
    ell = robot.lengths.copy()
    lim = robot.limits
    theta = np.minimum(0.6, np.minimum(lim.max_bending, lim.max_curvature * ell) * 0.5)
    kappa = theta / ell
    phi = np.asarray((2.0 * math.pi / 3.0 * np.arange(n) + math.pi) % (2 * math.pi) - math.pi,
                     dtype=np.float64)
    if robot.actuators is not None:  # actuator limits: shrink the bend until inside
        for _ in range(40):
            if robot.within_limits(kappa, phi, ell):
                break
            kappa = 0.7 * kappa
    return kappa, phi, ell
