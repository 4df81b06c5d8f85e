"""What the viewer draws, as plain arrays: a tube mesh per segment, colours, the camera."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ccik.report.style import OKABE_ITO
from ccik.robot import Robot
from ccik.solvers.result import COIL_ANGLE

FloatArray = NDArray[np.float64]

SEGMENT_COLORS = tuple(OKABE_ITO[c] for c in ("blue", "orange", "purple", "sky", "yellow",
                                               "black", "grey"))
"""One colour per segment, cycled (vermillion marks a coiled segment, green the target)."""
COILED_COLOR = OKABE_ITO["vermillion"]
TARGET_COLOR = OKABE_ITO["green"]


def rgb(color: str) -> tuple[int, int, int]:
    """``#RRGGBB`` -> (r, g, b) in 0..255."""
    return int(color[1:3], 16), int(color[3:5], 16), int(color[5:7], 16)


def segment_color(i: int, coiled: bool) -> str:
    """Segment i's colour: its own, or vermillion when coiled."""
    return COILED_COLOR if coiled else SEGMENT_COLORS[i % len(SEGMENT_COLORS)]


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
