"""IK that keeps the body clear of a scene: the contact gradient against finite
differences of the exact clearance, every answer clear (checked by the exact query), the
start and restarts, margins, limits, batches, tracking and refusals."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ccik
from ccik._kernels.geometry.chain import frames_workspace
from ccik._kernels.solve import collisions
from ccik._kernels.solve.limits import SEG_FREE
from ccik._kernels.solve.workspace import Frames

RADIUS = 0.05


def crowded(robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray, count: int,
            rng: np.random.Generator) -> ccik.Scene:
    """``count`` spheres close around the body of a configuration, each clear of it."""
    pts = robot.backbone(kappa, phi, points_per_segment=17).reshape(-1, 3)
    out: list[ccik.scene.Obstacle] = []
    while len(out) < count:
        d = rng.normal(size=3)
        r = rng.uniform(0.05, 0.25)
        sphere = ccik.Sphere(pts[rng.integers(len(pts))]
                             + d / np.linalg.norm(d) * (RADIUS + rng.uniform(0.02, 0.15) + r), r)
        if robot.clearance(kappa, phi, scene=ccik.Scene([sphere]))[0] >= 0.01:
            out.append(sphere)
    return ccik.Scene(out)


def problems(n: int, count: int, seed: int) -> list[tuple[ccik.Robot, np.ndarray, ccik.Scene]]:
    rng = np.random.default_rng(seed)
    robot = ccik.Robot(np.ones(n), radius=RADIUS)
    out = []
    for _ in range(count):
        kappa = rng.uniform(0.0, np.pi / 2, n)
        phi = rng.uniform(-np.pi, np.pi, n)
        out.append((robot, robot.fk(kappa, phi), crowded(robot, kappa, phi, 10, rng)))
    return out


def moved_clearance(robot: ccik.Robot, x: np.ndarray, v: int, step: float, free: bool,
                    scene: ccik.Scene) -> float:
    """The clearance after moving unknown v of the step by ``step``: ``(kappa, phi)`` or,
    with free lengths, ``(theta, phi, l)`` (a length change at fixed bending angle)."""
    n = robot.n_segments
    y = x.copy()
    if free and v < n:
        y[v] += step / y[2 * n + v]
    elif free and v >= 2 * n:
        i = v - 2 * n
        theta = y[i] * y[v]
        y[v] += step
        y[i] = theta / y[v]
    else:
        y[v] += step
    return float(robot.clearance(y[:n], y[n:2 * n], y[2 * n:], scene=scene)[0])


@pytest.mark.parametrize("free", [False, True])
def test_contact_gradient_matches_finite_differences(free: bool) -> None:
    rng = np.random.default_rng(4)
    n = 3
    robot = ccik.Robot(np.ones(n), length_limits=[0.5, 1.5] if free else None)
    for _ in range(5):
        x = np.concatenate([rng.uniform(-1.5, 1.5, n), rng.uniform(-3, 3, n),
                            rng.uniform(0.8, 1.2, n) if free else np.ones(n)])
        obstacles = [ccik.Sphere(robot.backbone(x[:n], x[n:2 * n], x[2 * n:],
                                                points_per_segment=5)[1, 2]
                                 + rng.normal(0, 0.3, 3), 0.05),
                     ccik.Box(rng.normal(0, 0.5, 3) + np.array([0, 0, 1.5]), [0.2, 0.3, 0.1],
                              Rotation.random(random_state=rng).as_matrix()),
                     ccik.HalfSpace([0, 0, rng.uniform(-0.5, 1.0)], rng.normal(0, 1, 3))]
        scene = ccik.Scene(obstacles)
        rows = scene.kernel_rows(1.0)
        seg = np.zeros((n, 8))
        seg[:, SEG_FREE] = 1.0 if free else 0.0
        frames = Frames(*frames_workspace(n))
        con = collisions.contact_scratch(len(rows), n)
        # a margin beyond every distance: every obstacle "in contact", measured exactly
        collisions.clearances(x, rows, seg, 1e9, frames, con)
        m = 3 * n if free else 2 * n
        for j in range(len(rows)):
            collisions.contact_gradient(x, n, m, j, free, seg, frames, con)
            got = con.c[:m].copy()
            # central differences of the exact query in the step's unknowns
            one = ccik.Scene([obstacles[j]])
            want = np.array([(moved_clearance(robot, x, v, 1e-6, free, one)
                              - moved_clearance(robot, x, v, -1e-6, free, one)) / 2e-6
                             for v in range(m)])
            np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-6,
                                       err_msg=f"obstacle {j}")


def test_a_correction_lands_every_overlap_on_the_aim_at_once() -> None:
    """Gauss-Newton onto several shallow overlaps at once: each ends at ``AIM`` (to
    second order in the step), judged by the exact query, by the least-norm step (one
    obstacle at a time, the other's overlap would stay)."""
    rng = np.random.default_rng(11)
    n = 3
    robot = ccik.Robot(np.ones(n), radius=RADIUS)
    seg = np.zeros((n, 8))
    seg[:, 7] = RADIUS  # SEG_RADIUS
    for _ in range(5):
        kappa, phi = rng.uniform(0.2, 1.2, n), rng.uniform(-3, 3, n)
        x = np.concatenate([kappa, phi, np.ones(n)])
        pts = robot.backbone(kappa, phi, points_per_segment=9)  # (n, 9, 3)
        spheres = []
        for k, depth in zip(rng.choice(n, 2, replace=False), (1e-5, 3e-6), strict=True):
            p, ahead = pts[k, 4], pts[k, 5] - pts[k, 3]
            d = rng.normal(size=3)
            d -= d @ ahead / (ahead @ ahead) * ahead  # across the backbone
            d /= np.linalg.norm(d)
            spheres.append(ccik.Sphere(p + d * (RADIUS + 0.05 - depth), 0.05))
        scene = ccik.Scene(spheres)
        before = robot.clearance(kappa, phi, scene=scene)
        assert (before < 0).all()
        assert (before > -2e-5).all()
        frames = Frames(*frames_workspace(n))
        con = collisions.contact_scratch(len(spheres), n)
        collisions.clearances(x, scene.kernel_rows(1.0), seg, 0.0, frames, con)
        y = x.copy()
        assert collisions.correct_onto_contacts(y, n, 3 * n, seg, frames, con)
        np.testing.assert_array_equal(y[2 * n:], 1.0)  # inextensible: lengths stay
        after = robot.clearance(y[:n], y[n:2 * n], scene=scene)
        # second order in the step: 1e-8 here (a 10 % error in a gradient: 1e-6)
        np.testing.assert_allclose(after, collisions.AIM, atol=1e-7)
        # the least-norm step: a combination of the overlaps' gradients (central
        # differences of the exact query)
        G = np.array([[(moved_clearance(robot, x, v, 1e-6, False, ccik.Scene([ob]))
                        - moved_clearance(robot, x, v, -1e-6, False, ccik.Scene([ob]))) / 2e-6
                       for v in range(2 * n)] for ob in spheres])
        dx = (y - x)[:2 * n]
        coef = np.linalg.lstsq(G.T, dx, rcond=None)[0]
        assert np.linalg.norm(G.T @ coef - dx) < 1e-4 * np.linalg.norm(dx)


@pytest.mark.parametrize("n", [3, 5])
def test_every_answer_is_clear_and_truthful(n: int) -> None:
    solved = 0
    cases = problems(n, 12, seed=n)
    for robot, target, scene in cases:
        res = ccik.solve(robot, target, scene=scene, options=ccik.SolveOptions(max_iter=1000))
        exact = float(robot.clearance(res.kappa, res.phi, res.lengths, scene=scene).min())
        assert res.clearance == pytest.approx(exact, abs=1e-12)
        assert exact >= 0.0, res  # every answer, converged or not
        T = robot.fk(res.kappa, res.phi)
        if res.success:
            assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-8 * robot.total_length
            solved += 1
    assert solved >= len(cases) - 1  # the scenes are built around a clear solution


def test_a_batch_is_bitwise_the_single_solves_and_keeps_clearance() -> None:
    robot, _, scene = problems(4, 1, seed=11)[0]
    rng = np.random.default_rng(0)
    targets = robot.fk(rng.uniform(0, 1.5, (9, 4)), rng.uniform(-3, 3, (9, 4)))
    batch = ccik.solve_batch(robot, targets, scene=scene)
    assert batch.clearance is not None
    assert (batch.clearance >= 0.0).all()
    for k in range(len(targets)):
        one = ccik.solve(robot, targets[k], scene=scene)
        assert one.status == batch[k].status
        assert one.kappa.tobytes() == batch[k].kappa.tobytes()
        assert one.clearance == batch[k].clearance
    assert not (batch.success & (batch.clearance < 0.0)).any()


def test_margin_is_kept() -> None:
    robot, target, scene = problems(5, 1, seed=2)[0]
    res = ccik.solve(robot, target, scene=scene, options=ccik.SolveOptions(margin=0.005))
    assert robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0.005


def test_a_target_inside_an_obstacle_returns_a_clear_configuration() -> None:
    robot = ccik.Robot(np.ones(3), radius=RADIUS)
    target = robot.fk([0.5, 0.3, 0.2], [0.0, 1.0, 2.0])
    scene = ccik.Scene([ccik.Sphere(target[:3, 3], 0.3)])
    res = ccik.solve(robot, target, scene=scene)
    assert not res.success
    assert res.clearance is not None
    assert res.clearance >= 0.0
    assert res.status in (ccik.Status.MAX_ITERATIONS, ccik.Status.CONVERGED) or res.iterations
    assert robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0.0


def sleeve(robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray,
           gap: float) -> ccik.Scene:
    """A sleeve of balls (radius 0.06) around the body of a configuration, about ``gap``
    beyond its surface, at 8 points of every segment in 6 directions across the backbone
    (the tangent by central differences)."""
    pts = robot.backbone(kappa, phi, points_per_segment=33).reshape(-1, 3)
    balls = []
    for i in range(4, len(pts) - 1, 4):
        t = pts[i + 1] - pts[i - 1]
        t /= np.linalg.norm(t)
        u = np.cross(t, [1.0, 0.0, 0.0] if abs(t[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(t, u)
        for a in np.linspace(0.0, 2 * np.pi, 6, endpoint=False):
            across = np.cos(a) * u + np.sin(a) * v
            balls.append(ccik.Sphere(pts[i] + (RADIUS + gap + 0.06) * across, 0.06))
    return ccik.Scene(balls)


def test_a_cramped_scene_without_a_clear_start_is_solved() -> None:
    """A sleeve around a bent body: the straight start and random restarts collide, so
    lm's free phases (no clear start needed; answers kept only when clear) find it."""
    robot = ccik.Robot(np.ones(3), radius=RADIUS)
    kappa, phi = np.array([1.2, 0.9, 1.0]), np.array([0.3, 2.0, -1.5])
    scene = sleeve(robot, kappa, phi, 0.02)
    assert robot.clearance(kappa, phi, scene=scene).min() > 0.015  # the hidden body is clear
    assert robot.clearance(np.zeros(3), np.zeros(3), scene=scene).min() < 0.0  # the start not
    draws = np.random.default_rng(0)
    hits = robot.clearance(draws.uniform(-np.pi, np.pi, (200, 3)),
                           draws.uniform(-np.pi, np.pi, (200, 3)), scene=scene).min(axis=1)
    assert (hits < 0.0).mean() > 0.95  # nor are random configurations
    target = robot.fk(kappa, phi)
    res = ccik.solve(robot, target, scene=scene, options=ccik.SolveOptions(max_iter=1000))
    assert res.success, res
    exact = robot.clearance(res.kappa, res.phi, scene=scene).min()
    assert exact >= 0.0
    assert res.clearance == pytest.approx(exact, abs=1e-12)
    T = robot.fk(res.kappa, res.phi)
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-8 * robot.total_length
    assert Rotation.from_matrix(T[:3, :3] @ target[:3, :3].T).magnitude() < 1e-8


def test_a_redundant_robot_leaves_the_colliding_free_answer_for_a_clear_one() -> None:
    """A ball on plain lm's answer (clear of another solution): the solve with the scene
    returns a clear exact answer, not plain lm's, reached by pushing plain lm's answer
    along the solutions (its iterates' errors stay small after it)."""
    robot = ccik.Robot(np.ones(5), radius=RADIUS)
    kappa, phi = np.array([0.9, 0.4, 1.1, 0.6, 0.8]), np.array([0.5, -2.0, 1.0, 2.5, -0.7])
    target = robot.fk(kappa, phi)
    plain = ccik.solve(robot, target)
    assert plain.success
    body = robot.backbone(plain.kappa, plain.phi, points_per_segment=9)
    scene = None
    for point in body[2:4].reshape(-1, 3):  # a ball on the plain answer's middle segments
        ball = ccik.Scene([ccik.Sphere(point, 0.08)])
        if robot.clearance(kappa, phi, scene=ball).min() > 0.02:
            scene = ball
            break
    assert scene is not None
    assert robot.clearance(plain.kappa, plain.phi, scene=scene).min() < 0.0
    res = ccik.Solver(robot, scene=scene).solve(target, history=True)
    assert res.success, res
    assert robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0.0
    # pushed along the solutions from the free phase's colliding answer, not started
    # again from the (clear) straight start: every later iterate stays near the target
    assert res.history is not None
    error = res.history.error
    clear = robot.clearance(res.history.kappa, res.history.phi, scene=scene).min(axis=-1)
    hit = int(np.argmax(error < 1e-9))
    assert error[hit] < 1e-9
    assert clear[hit] < 0.0  # the free phase's answer collides
    assert clear[0] > 0.0  # and the start was clear: a retreat would have gone there
    assert (error[hit:] < 0.05 * error[0]).all()
    T = robot.fk(res.kappa, res.phi)
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 1e-8 * robot.total_length
    assert Rotation.from_matrix(T[:3, :3] @ target[:3, :3].T).magnitude() < 1e-8


def test_no_clear_start_is_a_collision_status() -> None:
    robot = ccik.Robot(np.ones(2), radius=RADIUS)
    scene = ccik.Scene([ccik.Sphere([0.0, 0.0, 0.0], 5.0)])  # swallows the whole robot
    res = ccik.solve(robot, robot.fk([0.1, 0.1], [0.0, 0.0]), scene=scene)
    assert res.status == ccik.Status.COLLISION
    assert not res.success
    assert res.clearance is not None
    assert res.clearance < 0.0


def test_limits_and_scene_together() -> None:
    robot = ccik.Robot(np.full(3, 1.0), radius=RADIUS, max_bending=np.pi / 2,
                       actuators=ccik.Tendons(radius=0.1, limits=[-0.12, 0.12]))
    rng = np.random.default_rng(5)
    kappa, phi = rng.uniform(0, 1.2, 3), rng.uniform(-3, 3, 3)
    scene = crowded(robot, kappa, phi, 8, rng)
    res = ccik.solve(robot, robot.fk(kappa, phi), scene=scene)
    assert robot.within_limits(res.kappa, res.phi, res.lengths)
    assert robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0.0


def test_tracking_and_all_solutions_keep_clearance() -> None:
    robot, target, scene = problems(3, 1, seed=8)[0]
    solver = ccik.Solver(robot, scene=scene)
    for sol in solver.solve_all(target, seeds=8):
        assert sol.clearance is not None
        assert sol.clearance >= 0.0
    rng = np.random.default_rng(1)
    k0, p0 = rng.uniform(0.2, 1.0, 3), rng.uniform(-3, 3, 3)
    s = np.linspace(0, 1, 20)[:, None]
    path = robot.fk(k0 * (0.6 + 0.4 * s), p0 + 0.2 * s)
    tracked = solver.track(path).batch
    assert (robot.clearance(tracked.kappa, tracked.phi, scene=scene).min(axis=-1) >= 0).all()
    assert tracked.clearance is not None
    assert (tracked.clearance >= 0).all()


def test_refusals_and_free_space() -> None:
    robot = ccik.Robot(np.ones(2))
    scene = ccik.Scene([ccik.Sphere([1.0, 0.0, 1.0], 0.1)])
    target = robot.fk([0.3, 0.2], [0.0, 0.5])
    for method in ("jacobian", "dls", "vvl"):
        with pytest.raises(ccik.InvalidOptionError, match="clearance"):
            ccik.solve(robot, target, method, scene=scene)
    with pytest.raises(ccik.InvalidOptionError, match="secondary"):
        ccik.Solver(robot, scene=scene, secondary=ccik.LeastBending())
    with pytest.raises(ccik.InputTypeError, match="scene"):
        ccik.Solver(robot, scene=[ccik.Sphere([1.0, 0.0, 1.0], 0.1)])  # type: ignore[arg-type]
    with pytest.raises(ccik.InvalidOptionError, match="margin"):
        ccik.SolveOptions(margin=-1.0)
    plain, empty = ccik.solve(robot, target), ccik.solve(robot, target, scene=ccik.Scene())
    assert plain.kappa.tobytes() == empty.kappa.tobytes()
    assert plain.clearance is None
    assert empty.clearance is None


def test_the_solve_command_takes_a_scene(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    from ccik.cli.main import main

    robot_file = tmp_path / "robot.toml"
    ccik.Robot([0.1, 0.1], radius=0.005, unit="m").to_file(robot_file)
    scene_file = tmp_path / "scene.toml"
    ccik.Scene([ccik.Sphere([0.0, 0.0, 0.3], 0.01)]).to_file(scene_file)
    args = ["solve", str(robot_file), "--position", "0.05", "0.0", "0.15", "--json"]
    assert main([*args, "--scene", str(scene_file), "--margin", "0.001"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["clearance"] >= 0.001
    scene_file.write_text('[[obstacles]]\nkind = "sphere"\ncenter = [0, 0]\nradius = 1\n')
    assert main([*args, "--scene", str(scene_file)]) == 2
    err = capsys.readouterr().err
    assert "scene.toml" in err
    assert "center" in err
