"""Scenes and clearance: the queries against closed forms and an independent oracle
(dense sampling of the arcs refined by scipy), obstacles, scene files and body radii."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar
from scipy.spatial.transform import Rotation

import ccik
from ccik._kernels.geometry.distance import segment_box

FloatArray = NDArray[np.float64]


# -- an independent oracle: arc points in NumPy, obstacle distances in NumPy ----------


def arc_points(robot: ccik.Robot, x: FloatArray, k: int, s: FloatArray) -> FloatArray:
    """Points (len(s), 3) at arc lengths ``s`` of segment k of configuration x (3n,)."""
    n = robot.n_segments
    kappa, phi = x[k], x[n + k]
    if k == 0:
        R, p = np.eye(3), np.zeros(3)
    else:
        T = robot.frames(x[:n], x[n:2 * n], x[2 * n:])[k - 1]
        R, p = T[:3, :3], T[:3, 3]
    if kappa == 0.0:
        local = np.stack([np.zeros_like(s), np.zeros_like(s), s], axis=-1)
    else:
        bend = 2.0 * np.sin(0.5 * kappa * s) ** 2 / kappa  # 1 - cos, without cancellation
        local = np.stack([bend * np.cos(phi), bend * np.sin(phi), np.sin(kappa * s) / kappa],
                         axis=-1)
    out: FloatArray = p + local @ R.T
    return out


def sdf(ob: ccik.scene.Obstacle, q: FloatArray) -> FloatArray:
    """Signed distance of points q (..., 3) to an obstacle, written out independently."""
    out: FloatArray
    if isinstance(ob, ccik.Sphere):
        out = np.linalg.norm(q - np.array(ob.center), axis=-1) - ob.radius
    elif isinstance(ob, ccik.Capsule):
        a, b = np.array(ob.a), np.array(ob.b)
        e = b - a
        u = np.clip(((q - a) @ e) / (e @ e), 0.0, 1.0)
        out = np.linalg.norm(q - a - u[..., None] * e, axis=-1) - ob.radius
    elif isinstance(ob, ccik.Box):
        local = (q - np.array(ob.center)) @ np.array(ob.rotation)
        d = np.abs(local) - np.array(ob.half_extents)
        out = np.linalg.norm(np.maximum(d, 0.0), axis=-1) + np.minimum(d.max(axis=-1), 0.0)
    else:
        assert isinstance(ob, ccik.HalfSpace)
        out = (q - np.array(ob.point)) @ np.array(ob.normal)
    return out


def oracle_body(robot: ccik.Robot, x: FloatArray, ob: ccik.scene.Obstacle,
                samples: int = 4001) -> float:
    """The body's distance to ``ob``: every arc sampled densely, each local minimum of
    the samples refined by scipy's golden-section search; the smallest
    value found at a real point, less the segment's radius."""
    n = robot.n_segments
    values = []
    for k in range(n):
        length = x[2 * n + k]
        s = np.linspace(0.0, length, samples)
        f = sdf(ob, arc_points(robot, x, k, s))
        found = [float(f.min())]
        interior = np.flatnonzero((f[1:-1] <= f[:-2]) & (f[1:-1] <= f[2:])) + 1
        for i in interior.tolist():

            def along(t: float, k: int = k) -> float:
                return float(sdf(ob, arc_points(robot, x, k, np.array([t])))[0])

            # golden section on the sampled bracket: Brent's bounded search stops at a
            # relative sqrt(eps) in s, too coarse at a kink (a box's edge or inside)
            try:
                res = minimize_scalar(along, bracket=(s[i - 1], s[i], s[i + 1]),
                                      method="golden", tol=1e-15)
            except ValueError:  # equal samples: not a strict bracket
                res = minimize_scalar(along, bounds=(s[i - 1], s[i + 1]), method="bounded",
                                      options={"xatol": 1e-14 * robot.total_length})
            if 0.0 <= res.x <= length:
                found.append(float(res.fun))
        values.append(min(found) - robot.radius[k])
    return float(min(values))


def random_obstacle(rng: np.random.Generator, near: FloatArray, size: float
                    ) -> ccik.scene.Obstacle:
    kind = rng.integers(4)
    c = near + rng.normal(0.0, 0.3 * size, 3)
    if kind == 0:
        return ccik.Sphere(c, rng.uniform(0.0, 0.3) * size)
    if kind == 1:
        d = rng.normal(0.0, 1.0, 3)
        return ccik.Capsule(c - 0.4 * size * d, c + 0.4 * size * d, rng.uniform(0, 0.2) * size)
    if kind == 2:
        return ccik.Box(c, rng.uniform(0.0, 0.3, 3) * size,
                        Rotation.random(random_state=rng).as_matrix())
    return ccik.HalfSpace(c, rng.normal(0.0, 1.0, 3))


def random_configuration(rng: np.random.Generator, robot: ccik.Robot) -> FloatArray:
    n = robot.n_segments
    bend = rng.choice([0.0, 1e-7, 0.3, 2.0, 5.0, 8.0], n)  # straight to past a full turn
    kappa = bend * rng.choice([-1.0, 1.0], n) / robot.lengths
    return np.concatenate([kappa, rng.uniform(-np.pi, np.pi, n), robot.lengths])


# -- the queries ------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_clearance_agrees_with_the_dense_oracle(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 1 + seed % 4
    robot = ccik.Robot(rng.uniform(0.5, 1.5, n), radius=rng.uniform(0.0, 0.05, n))
    tol = 1e-9 * robot.total_length
    for _ in range(4):
        x = random_configuration(rng, robot)
        pts = robot.backbone(x[:n], x[n:2 * n], points_per_segment=5).reshape(-1, 3)
        obstacles = [random_obstacle(rng, pts[rng.integers(len(pts))], robot.total_length / n)
                     for _ in range(6)]
        scene = ccik.Scene(obstacles)
        got = robot.closest(x[:n], x[n:2 * n], scene=scene)
        for j, ob in enumerate(obstacles):
            want = oracle_body(robot, x, ob)
            assert got.distance[j] <= want + tol, (j, ob, got.distance[j], want)
            assert got.distance[j] >= want - tol, (j, ob, got.distance[j], want)
            # the point reported is on the backbone and attains the distance
            k, s = int(got.segment[j]), float(got.arc_length[j])
            p = arc_points(robot, x, k, np.array([s]))[0]
            assert np.allclose(p, got.point[j], atol=1e-12 * robot.total_length)
            assert sdf(ob, p[None])[0] - robot.radius[k] == pytest.approx(
                got.distance[j], abs=tol)


def osculating(robot: ccik.Robot, x: FloatArray, s0: float) -> tuple[FloatArray, ...]:
    """The point, tangent and outward normal (away from the centre of curvature) of the
    one-segment robot's arc at s0."""
    h = 1e-6
    p0, pm, pp = (arc_points(robot, x, 0, np.array([v]))[0] for v in (s0, s0 - h, s0 + h))
    t = (pp - pm) / np.linalg.norm(pp - pm)
    inward = pp + pm - 2 * p0
    inward -= (inward @ t) * t
    normal = -inward / np.linalg.norm(inward)
    return p0, t, normal


@pytest.mark.parametrize("bend", [0.4, 2.5, 6.0])
def test_tangent_obstacles_between_samples_are_found(bend: float) -> None:
    """The worst case of sampling: an obstacle touching the arc between any samples
    (here at a random arc length, clearance delta along the outward normal, where the
    arc's supporting plane makes the distance exactly delta)."""
    rng = np.random.default_rng(int(bend * 10))
    robot = ccik.Robot([1.0], radius=0.01)
    for _ in range(20):
        x = np.array([bend, rng.uniform(-np.pi, np.pi), 1.0])
        s0 = rng.uniform(0.05, 0.95)
        p, t, nrm = osculating(robot, x, s0)
        side = np.cross(t, nrm)
        delta = rng.choice([1e-3, 1e-6, 0.0, -1e-4])
        gap = robot.radius[0] + delta
        R = np.column_stack([nrm, side, t])
        obstacles = [
            ccik.Sphere(p + (gap + 0.05) * nrm, 0.05),
            ccik.Capsule(p + (gap + 0.02) * nrm - 0.3 * side,
                         p + (gap + 0.02) * nrm + 0.3 * side, 0.02),
            ccik.Box(p + (gap + 0.1) * nrm, [0.1, 0.02, 0.02], R),
            ccik.HalfSpace(p + gap * nrm, -nrm),
        ]
        got = robot.clearance(x[:1], x[1:2], scene=ccik.Scene(obstacles))
        np.testing.assert_allclose(got, delta, atol=1e-9)
        assert (got <= delta + 1e-12).all()


def test_a_segments_distance_to_a_box_is_exact() -> None:
    """The chord-box distance of the branch and bound: attained at the fraction it
    names and no larger than any of 20,001 samples along the segment or scipy's search
    about the best (so it is the least), for segments outside, through and inside
    boxes, along a face, a point (no length) and through an edge."""
    rng = np.random.default_rng(3)
    W = np.empty(6)
    for t in range(400):
        h = rng.uniform(0.05, 1.0, 3)
        box = ccik.Box(np.zeros(3), h)
        p, d = rng.normal(0.0, 1.0, 3), rng.normal(0.0, 1.5, 3)
        if t % 5 == 0:
            d[rng.integers(3)] = 0.0  # parallel to a face
        if t % 7 == 0:
            d[:] = 0.0  # a point
        if t % 11 == 0:
            p = np.array([h[0], h[1], -2.0])  # along an edge
            d = np.array([0.0, 0.0, 4.0])
        got, u = segment_box(p[0], p[1], p[2], d[0], d[1], d[2], h[0], h[1], h[2], W)
        assert 0.0 <= u <= 1.0
        assert abs(float(sdf(box, (p + u * d)[None])[0]) - got) < 1e-14  # attained
        us = np.linspace(0.0, 1.0, 20001)
        f = sdf(box, p + us[:, None] * d)
        i = int(f.argmin())
        def along(v: float, box: ccik.Box = box, p: FloatArray = p,
                  d: FloatArray = d) -> float:
            return float(sdf(box, (p + v * d)[None])[0])

        res = minimize_scalar(along,
                              bounds=(max(0.0, us[i] - 1e-4), min(1.0, us[i] + 1e-4)),
                              method="bounded", options={"xatol": 1e-12})
        assert got <= min(float(f.min()), float(res.fun)) + 1e-14


def test_closed_forms() -> None:
    robot = ccik.Robot([1.0, 1.0], radius=0.1)
    # straight robot along z: a sphere beside it, a floor below its base
    scene = ccik.Scene([ccik.Sphere([2.0, 0.0, 1.5], 0.5), ccik.HalfSpace([0, 0, -1.0], [0, 0, 2]),
                        ccik.Sphere([0.0, 0.0, 5.0], 1.0)])
    d = robot.clearance([0.0, 0.0], [0.0, 0.0], scene=scene)
    np.testing.assert_allclose(d, [2.0 - 0.5 - 0.1, 1.0 - 0.1, 3.0 - 1.0 - 0.1], atol=1e-15)
    # a half circle of radius 1/kappa: its centre is 1/kappa from every point of it
    kappa = np.pi / 2
    one = ccik.Robot([2.0])
    centre = ccik.Scene([ccik.Sphere([1 / kappa, 0.0, 0.0], 0.0)])
    assert one.clearance([kappa], [0.0], scene=centre)[0] == pytest.approx(1 / kappa, rel=1e-14)
    # a body bent in the x-z plane beside a box whose face y = 0.1 is parallel to it (the
    # branch and bound's hardest case for a chord's sagitta bound): the face's distance
    wall = ccik.Scene([ccik.Box([0.5, 0.3, 1.0], [1.0, 0.2, 1.5])])
    three = ccik.Robot([1.0, 1.0, 1.0], radius=0.05)
    got = three.clearance([0.8, 0.5, 0.3], [0.0, 0.0, np.pi], scene=wall)[0]
    assert got == pytest.approx(0.1 - 0.05, abs=1e-12)
    # a robot through a box: negative, the deepest backbone point (the centre) 0.25 inside
    inside = ccik.Scene([ccik.Box([0, 0, 1.0], [1.0, 1.0, 0.25])])
    assert robot.clearance([0.0, 0.0], [0.0, 0.0], scene=inside)[0] == pytest.approx(-0.35)


def test_batches_and_shapes() -> None:
    rng = np.random.default_rng(1)
    robot = ccik.Robot(np.ones(3), radius=[0.0, 0.02, 0.04])
    scene = ccik.Scene([ccik.Sphere([0.5, 0.5, 2.0], 0.2), ccik.Box([1, 0, 1], [0.1, 0.1, 0.1])])
    kappa = rng.uniform(-1, 1, (4, 5, 3))
    phi = rng.uniform(-3, 3, (4, 5, 3))
    d = robot.clearance(kappa, phi, scene=scene)
    assert d.shape == (4, 5, 2)
    assert not d.flags.writeable
    one = robot.clearance(kappa[2, 3], phi[2, 3], scene=scene)
    assert one.tobytes() == d[2, 3].tobytes()
    c = robot.closest(kappa, phi, scene=scene)
    assert c.point.shape == (4, 5, 2, 3)
    assert ((c.segment >= 0) & (c.segment < 3)).all()
    assert robot.clearance(kappa, phi, scene=ccik.Scene()).shape == (4, 5, 0)


# -- obstacles, scenes and files ---------------------------------------------------------


def test_obstacles_refuse_bad_values() -> None:
    with pytest.raises(ccik.ShapeError, match="shape"):
        ccik.Sphere([0, 0], 1.0)
    with pytest.raises(ccik.InvalidOptionError, match=">= 0"):
        ccik.Sphere([0, 0, 0], -1.0)
    with pytest.raises(ccik.NonFiniteError):
        ccik.Capsule([0, 0, np.nan], [0, 0, 1], 0.1)
    with pytest.raises(ccik.InvalidOptionError, match="rotation matrix"):
        ccik.Box([0, 0, 0], [1, 1, 1], np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ccik.InvalidOptionError, match="non-zero"):
        ccik.HalfSpace([0, 0, 0], [0, 0, 0])
    with pytest.raises(ccik.InputTypeError, match="obstacles\\[1\\]"):
        ccik.Scene([ccik.Sphere([0, 0, 0], 1.0), "wall"])  # type: ignore[list-item]
    with pytest.raises(ccik.InputTypeError, match="number"):
        ccik.Sphere([0, 0, 0], "1")  # type: ignore[arg-type]
    robot = ccik.Robot(np.ones(2))
    with pytest.raises(ccik.InputTypeError, match=r"ccik\.Scene"):
        robot.clearance([0, 0], [0, 0], scene=[ccik.Sphere([0, 0, 0], 1.0)])  # type: ignore[arg-type]


def test_scene_files_round_trip_and_errors(tmp_path: Path) -> None:
    scene = ccik.Scene([ccik.Sphere([0.1, 0, 0.2], 0.05), ccik.Capsule([0, 0, 0], [0, 1, 0], 0.1),
                        ccik.Box([1, 2, 3], [0.1, 0.2, 0.3],
                                 Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix()),
                        ccik.HalfSpace([0, 0, -0.1], [0, 0, 3])])
    path = tmp_path / "scene.toml"
    scene.to_file(path)
    back = ccik.Scene.from_file(path)
    assert back == scene
    assert back.rows.tobytes() == scene.rows.tobytes()
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacles]]\nkind = "sphere"\ncenter = [0, 0, 0]\n')
    with pytest.raises(ccik.SceneFileError, match=r"bad.toml: obstacles\[0\] \(sphere\): "
                                                  r"missing key\(s\) \['radius'\]"):
        ccik.Scene.from_file(bad)
    bad.write_text('[[obstacles]]\nkind = "cone"\n')
    with pytest.raises(ccik.SceneFileError, match="'kind' must be one of"):
        ccik.Scene.from_file(bad)
    bad.write_text('[[obstacles]]\nkind = "sphere"\ncenter = [0, 0, 0]\nradius = 1\nr = 2\n')
    with pytest.raises(ccik.SceneFileError, match=r"unknown key\(s\) \['r'\]"):
        ccik.Scene.from_file(bad)
    bad.write_text('[[obstacles]]\nkind = "sphere"\ncenter = [0, 0]\nradius = 1\n')
    with pytest.raises(ccik.SceneFileError, match=r"obstacles\[0\] \(sphere\): center"):
        ccik.Scene.from_file(bad)
    bad.write_text("lengths = [1.0]\n")
    with pytest.raises(ccik.SceneFileError, match="no \\[\\[obstacles\\]\\]"):
        ccik.Scene.from_file(bad)
    with pytest.raises(ccik.SceneFileError, match="cannot read"):
        ccik.Scene.from_file(tmp_path / "missing.toml")


def test_a_robot_file_holds_its_scene(tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text('lengths = [0.1, 0.1]\nunit = "m"\nradius = 0.005\n\n'
                    '[[obstacles]]\nkind = "sphere"\ncenter = [0.05, 0.0, 0.1]\nradius = 0.01\n')
    robot = ccik.Robot.from_file(path)
    scene = ccik.Scene.from_file(path)
    assert robot.radius.tolist() == [0.005, 0.005]
    assert scene == ccik.Scene([ccik.Sphere([0.05, 0.0, 0.1], 0.01)])
    assert robot.clearance([0.0, 0.0], [0.0, 0.0], scene=scene)[0] == pytest.approx(0.035)


def test_body_radius() -> None:
    robot = ccik.Robot([1.0, 2.0], radius=[0.1, 0.05])
    assert robot.to_dict()["radius"] == [0.1, 0.05]
    assert ccik.Robot.from_dict(robot.to_dict()) == robot
    assert ccik.Robot([1.0, 2.0], radius=0.1).to_dict()["radius"] == 0.1
    assert "radius" not in ccik.Robot([1.0]).to_dict()
    with pytest.raises(ccik.InvalidOptionError, match="radius must be >= 0"):
        ccik.Robot([1.0, 2.0], radius=-0.1)
    with pytest.raises(ccik.ShapeError, match="radius"):
        ccik.Robot([1.0, 2.0], radius=[0.1, 0.1, 0.1])
