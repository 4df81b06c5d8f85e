"""The clear start by inserting the robot (:mod:`ccik._kernels.solve.clear_start`): its
gradient in bending vectors against central differences of the exact clearance (also at
a straight segment, where ``(kappa, phi)`` are singular), and a closed duct of boxes in
which no restart draw is clear while the grown robot is, and the solve succeeds."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ccik
from ccik._kernels.geometry.chain import chain_frames, frames_workspace
from ccik._kernels.solve import clear_start, collisions
from ccik._kernels.solve.workspace import Frames

RADIUS = 0.05


def kernel_segments(n: int) -> np.ndarray:
    seg = np.zeros((n, 8))
    seg[:, 7] = RADIUS  # SEG_RADIUS; no limits
    return seg


def bent(x: np.ndarray, n: int, i: int, along: float, across: float) -> np.ndarray:
    """``x`` with segment i's bending vector ``l kappa (cos phi, sin phi)`` moved by
    ``along`` and ``across`` its plane [rad]."""
    y = x.copy()
    kappa, phi, length = x[i], x[n + i], x[2 * n + i]
    w = length * kappa * np.array([np.cos(phi), np.sin(phi)])
    w += along * np.array([np.cos(phi), np.sin(phi)]) + across * np.array([-np.sin(phi),
                                                                            np.cos(phi)])
    y[i] = np.hypot(*w) / length
    y[n + i] = np.arctan2(w[1], w[0])
    return y


@pytest.mark.parametrize("straight", [False, True])
def test_the_bending_gradient_is_the_clearances_derivative(straight: bool) -> None:
    rng = np.random.default_rng(3)
    n = 3
    robot = ccik.Robot(np.ones(n), radius=RADIUS)
    seg = kernel_segments(n)
    frames = Frames(*frames_workspace(n))
    for _ in range(4):
        kappa = np.full(n, 1e-9) if straight else rng.uniform(0.3, 1.4, n)
        phi = np.zeros(n) if straight else rng.uniform(-3, 3, n)
        x = np.concatenate([kappa, phi, np.ones(n)])
        tip = robot.fk(kappa, phi)[:3, 3]
        d = rng.normal(size=3)
        ball = ccik.Sphere(tip + 0.3 * d / np.linalg.norm(d), 0.1)
        scene = ccik.Scene([ball])
        con = collisions.contact_scratch(1, n)
        chain_frames(x, n, frames.Rs, frames.ps, frames.cache, frames.Rseg, frames.pseg)
        collisions.clearances_within(x, scene.kernel_rows(1.0), seg, 0.0, frames, con, 10.0)
        got = np.zeros(2 * n)
        clear_start.bending_gradient(x, n, 0, 0, n - 1, 0.0, seg, frames, con, got)
        h = 1e-6
        want = []
        for i in range(n):
            for along, across in ((h, 0.0), (0.0, h)):
                up, down = bent(x, n, i, along, across), bent(x, n, i, -along, -across)
                want.append((robot.clearance(up[:n], up[n:2 * n], scene=scene)[0]
                             - robot.clearance(down[:n], down[n:2 * n], scene=scene)[0]) / (2 * h))
        np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-6)


def test_the_junctions_gradient_is_the_clearances_derivative() -> None:
    """The insertion's junction variable of an extensible robot: segment k - 1 longer
    and segment k shorter by ``junction * u``, both bending angles kept."""
    rng = np.random.default_rng(5)
    n, k, junction = 3, 2, 0.9
    seg = kernel_segments(n)
    seg[:, 4] = 1.0  # SEG_FREE
    seg[:, 2], seg[:, 3] = 0.5, 1.5  # SEG_LMIN, SEG_LMAX
    robot = ccik.Robot(np.ones(n), radius=RADIUS, length_limits=[0.5, 1.5])
    frames = Frames(*frames_workspace(n))
    for _ in range(4):
        lengths = rng.uniform(0.8, 1.2, n)
        kappa, phi = rng.uniform(0.3, 1.4, n) / lengths, rng.uniform(-3, 3, n)
        x = np.concatenate([kappa, phi, lengths])
        d = rng.normal(size=3)
        ball = ccik.Sphere(robot.fk(kappa, phi, lengths)[:3, 3] + 0.3 * d / np.linalg.norm(d),
                           0.1)
        scene = ccik.Scene([ball])
        con = collisions.contact_scratch(1, n)
        chain_frames(x, n, frames.Rs, frames.ps, frames.cache, frames.Rseg, frames.pseg)
        collisions.clearances_within(x, scene.kernel_rows(1.0), seg, 0.0, frames, con, 10.0)
        got = np.zeros(5)
        clear_start.bending_gradient(x, n, 0, k - 1, k, junction, seg, frames, con, got)

        h = 1e-6
        moved = []
        for u in (h, -h):
            ell = lengths.copy()
            ell[k - 1] += junction * u
            ell[k] -= junction * u
            moved.append(robot.clearance(kappa * lengths / ell, phi, ell, scene=scene)[0])
        assert abs(got[4]) > 1e-3  # the move reaches the ball
        assert got[4] == pytest.approx((moved[0] - moved[1]) / (2 * h), rel=1e-4, abs=1e-6)


def duct(robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray | None,
         gap: float, pieces: int) -> ccik.Scene:
    """A square duct of boxes (walls 0.04 thick) around the body of a configuration: per
    chord of ``pieces`` per segment, four walls ``gap`` beyond the body's surface from the
    chord, each a little longer than it, so the walls close at the bends; a wall coming
    within 0.01 of the body (inside a bend) is dropped. Open only at the base and tip."""
    pts = robot.backbone(kappa, phi, lengths, points_per_segment=pieces + 1)
    pts = np.concatenate([pts[0], *[p[1:] for p in pts[1:]]])
    walls = []
    wall = 0.02
    for a, b in itertools.pairwise(pts):
        t = (b - a) / np.linalg.norm(b - a)
        u = np.cross(t, [1.0, 0.0, 0.0] if abs(t[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(t, u)
        half = 0.5 * float(np.linalg.norm(b - a)) + 0.03
        reach = RADIUS + gap + 2 * wall
        for side in (u, -u, v, -v):
            across = np.cross(t, side)
            walls.append(ccik.Box(0.5 * (a + b) + (RADIUS + gap + wall) * side,
                                  [half, wall, reach], np.column_stack([t, side, across])))
    clear = robot.clearance(kappa, phi, lengths, scene=ccik.Scene(walls))
    return ccik.Scene([w for w, c in zip(walls, clear, strict=True) if c >= 0.01])


def test_a_robot_inserted_into_a_closed_duct_is_clear_where_no_draw_is() -> None:
    n = 5
    robot = ccik.Robot(np.ones(n), radius=RADIUS)
    kappa = np.array([0.9, 1.2, 0.6, 1.0, 0.8])
    phi = np.array([0.4, -2.2, 1.3, 2.8, -0.9])
    scene = duct(robot, kappa, phi, None, 0.04, 6)
    assert robot.clearance(kappa, phi, scene=scene).min() >= 0.01
    rng = np.random.default_rng(0)
    draws = robot.clearance(rng.uniform(0, np.pi / 2, (300, n)), rng.uniform(-np.pi, np.pi,
                                                                              (300, n)),
                            scene=scene).min(axis=1)
    assert (draws < 0).all()  # no random configuration is clear
    x = np.zeros(3 * n)
    frames = Frames(*frames_workspace(n))
    con = collisions.contact_scratch(len(scene), n)
    assert clear_start.insert_robot(x, np.ones(n), kernel_segments(n), scene.kernel_rows(1.0),
                                    0.0, frames, con, np.empty(0))
    np.testing.assert_array_equal(x[2 * n:], 1.0)
    assert robot.clearance(x[:n], x[n:2 * n], scene=scene).min() > 0.0  # the exact query
    target = robot.fk(kappa, phi)
    res = ccik.solve(robot, target, scene=scene, options=ccik.SolveOptions(max_iter=1000))
    assert res.success, res
    assert robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0.0
    T = robot.fk(res.kappa, res.phi)
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-8 * robot.total_length
    assert Rotation.from_matrix(T[:3, :3] @ target[:3, :3].T).magnitude() < 1e-8


def test_an_extensible_robot_inserted_into_a_duct_finds_the_ducts_lengths() -> None:
    """The duct's sections are 0.75-1.25 of the nominal lengths: grown to its nominal
    lengths the robot would overshoot or stop short of each turn; grown until it gets
    stuck, with the junction free to slide, it ends clear and the solve succeeds."""
    n = 5
    robot = ccik.Robot(np.ones(n), radius=RADIUS, length_limits=[0.7, 1.3])
    lengths = np.array([1.25, 0.75, 1.2, 0.8, 1.1])
    kappa = np.array([0.9, 1.2, 0.6, 1.0, 0.8]) / lengths
    phi = np.array([0.4, -2.2, 1.3, 2.8, -0.9])
    scene = duct(robot, kappa, phi, lengths, 0.04, 6)
    assert robot.clearance(kappa, phi, lengths, scene=scene).min() >= 0.01
    x = np.zeros(3 * n)
    seg = kernel_segments(n)
    seg[:, 4] = 1.0  # SEG_FREE
    seg[:, 2], seg[:, 3] = 0.7, 1.3  # SEG_LMIN, SEG_LMAX
    frames = Frames(*frames_workspace(n))
    con = collisions.contact_scratch(len(scene), n)
    target = robot.fk(kappa, phi, lengths)
    assert clear_start.insert_robot(x, np.ones(n), seg, scene.kernel_rows(1.0), 0.0, frames,
                                    con, target[:3, 3].copy())
    assert robot.clearance(x[:n], x[n:2 * n], x[2 * n:], scene=scene).min() > 0.0
    nominal = x.copy()
    nominal[:n] *= x[2 * n:]  # the same bending angles at the nominal lengths
    nominal[2 * n:] = 1.0
    assert robot.clearance(nominal[:n], nominal[n:2 * n], scene=scene).min() < 0.0
    res = ccik.solve(robot, target, scene=scene, options=ccik.SolveOptions(max_iter=1000))
    assert res.success, res
    assert robot.clearance(res.kappa, res.phi, res.lengths, scene=scene).min() >= 0.0
    T = robot.fk(res.kappa, res.phi, res.lengths)
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-8 * robot.total_length
    assert Rotation.from_matrix(T[:3, :3] @ target[:3, :3].T).magnitude() < 1e-8
