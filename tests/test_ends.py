"""Targets for any segment ends at once: the stacked Jacobian against finite
differences, hidden configurations met, weights against the closed-form trade-off,
limits and refusals."""

from __future__ import annotations

import numpy as np
import pytest

import ccik
from ccik._kernels.geometry.chain import frames_workspace
from ccik._kernels.solve import ends as kernel
from ccik._kernels.solve.tasks import TASK_POINTING, TASK_POSE, TASK_POSITION
from ccik.errors import CcikError


def stacked(x: np.ndarray, n: int, seg: np.ndarray, kind: np.ndarray, weight: np.ndarray,
            RD: np.ndarray, pD: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    K = len(seg)
    A = np.zeros((6 * K, 2 * n))
    r = np.zeros(6 * K)
    errors = np.zeros((K, 2))
    kernel.stacked(x, n, seg, kind, weight, RD, pD, frames_workspace(n), np.zeros((6, 2 * n)),
                   np.zeros((6, 2 * n)), np.zeros((3, 6)), np.zeros(6), np.zeros((3, 3)),
                   np.zeros(6), A, r, errors)
    return A, r


@pytest.mark.parametrize("seed", range(4))
def test_the_stacked_jacobian_is_the_residuals_derivative(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 4
    robot = ccik.Robot(rng.uniform(0.5, 1.5, n))
    x = np.concatenate([rng.uniform(-1.5, 1.5, n), rng.uniform(-np.pi, np.pi, n),
                        robot.lengths])
    frames = robot.frames(x[:n], x[n:2 * n])
    seg = np.array([0, 1, 2, 3, 1, 3])
    kind = np.array([TASK_POSITION, TASK_POSE, TASK_POINTING, TASK_POSITION, TASK_POSE,
                     TASK_POINTING])
    weight = rng.uniform(0.5, 2.0, len(seg))
    # pose and pointing targets at the ends themselves (their residual's derivative is
    # the Jacobian there); position targets anywhere (exact everywhere)
    RD = np.array([frames[s][:3, :3] for s in seg])
    pD = np.array([frames[s][:3, 3] + (rng.normal(0, 0.5, 3) if k == TASK_POSITION else 0.0)
                   for s, k in zip(seg, kind, strict=True)])
    A, _ = stacked(x, n, seg, kind, weight, RD, pD)
    h = 1e-6
    for c in range(2 * n):
        e = np.zeros(3 * n)
        e[c] = h
        _, rp = stacked(x + e, n, seg, kind, weight, RD, pD)
        _, rm = stacked(x - e, n, seg, kind, weight, RD, pD)
        fd = (rp - rm) / (2 * h)
        assert np.allclose(-fd, A[:, c], atol=1e-7), c
    # a target on segment s does not move with the segments after it
    for t, s in enumerate(seg):
        assert (A[6 * t:6 * t + 6, [c for c in range(2 * n) if c % n > s]] == 0).all()


@pytest.mark.parametrize("n", [3, 4, 5, 6])
def test_a_middle_point_and_the_tip_pose_of_hidden_configurations(n: int) -> None:
    rng = np.random.default_rng(n)
    robot = ccik.Robot(rng.uniform(0.8, 1.2, n))
    solved = 0
    for _ in range(40):
        theta, phi = rng.uniform(0, np.pi / 2, n), rng.uniform(-np.pi, np.pi, n)
        F = robot.frames(theta / robot.lengths, phi)
        mid = (n - 1) // 2
        res = ccik.solve_ends(robot, [ccik.EndTarget(mid, F[mid][:3, 3]),
                                      ccik.EndTarget(n - 1, F[n - 1])])
        G = robot.frames(res.kappa, res.phi)
        tol = 1e-8 * robot.total_length
        reached = (np.linalg.norm(G[mid][:3, 3] - F[mid][:3, 3]) <= tol
                   and ccik.pose_error(F[n - 1], G[n - 1]) <= 1e-7)
        assert res.success == reached  # success is the truth, checked by FK
        assert res.position_errors[0] == pytest.approx(
            np.linalg.norm(G[mid][:3, 3] - F[mid][:3, 3]), abs=1e-15)
        solved += int(reached)
    assert solved >= 39


def test_pointing_and_several_targets_on_one_segment() -> None:
    rng = np.random.default_rng(11)
    robot = ccik.Robot([1.0, 1.0, 1.0, 1.0, 1.0])
    solved = 0
    for _ in range(20):
        theta, phi = rng.uniform(0, np.pi / 2, 5), rng.uniform(-np.pi, np.pi, 5)
        F = robot.frames(theta, phi)
        targets = [ccik.EndTarget(1, ccik.pointing_target(F[1][:3, 3], F[1][:3, 2]),
                                  task="pointing"),
                   ccik.EndTarget(4, F[4]), ccik.EndTarget(4, F[4][:3, 3]),  # two on the tip
                   ccik.EndTarget(2, F[2][:3, 3], weight=2.0)]
        res = ccik.solve_ends(robot, targets)
        G = robot.frames(res.kappa, res.phi)
        if res.success:
            assert np.linalg.norm(G[1][:3, 3] - F[1][:3, 3]) <= 5e-8
            assert np.arccos(np.clip(G[1][:3, 2] @ F[1][:3, 2], -1, 1)) <= 2e-4
            assert np.linalg.norm(G[2][:3, 3] - F[2][:3, 3]) <= 5e-8
            assert np.linalg.norm(G[4][:3, 3] - F[4][:3, 3]) <= 5e-8
        solved += res.success
    assert solved >= 19


def test_conflicting_targets_are_traded_by_their_weights() -> None:
    # two points for the tip of a planar-reachable robot: the weighted least-squares
    # optimum is the weighted mean (w1^2 p1 + w2^2 p2) / (w1^2 + w2^2), reachable here,
    # so the two errors are in the ratio w2^2 / w1^2
    robot = ccik.Robot([1.0, 1.0, 1.0])
    p = robot.frames([0.4, 0.3, 0.2], [0.1, 0.2, 0.3])[2][:3, 3]
    d = np.array([0.05, -0.03, 0.02])
    res = ccik.solve_ends(robot, [ccik.EndTarget(2, p - d, weight=1.0),
                                  ccik.EndTarget(2, p + d, weight=3.0)],
                          kappa0=[0.4, 0.3, 0.2], phi0=[0.1, 0.2, 0.3])
    assert not res.success
    e1, e2 = res.position_errors
    assert e1 / e2 == pytest.approx(9.0, rel=1e-6)
    assert e1 + e2 == pytest.approx(2 * np.linalg.norm(d), rel=1e-9)


def test_limits_are_kept_and_bad_input_refused() -> None:
    rng = np.random.default_rng(5)
    robot = ccik.Robot([1.0, 1.0, 1.0], max_bending=1.0)
    for _ in range(10):
        theta, phi = rng.uniform(0, 1.0, 3), rng.uniform(-np.pi, np.pi, 3)
        F = robot.frames(theta, phi)
        res = ccik.solve_ends(robot, [ccik.EndTarget(0, F[0][:3, 3]),
                                      ccik.EndTarget(2, F[2][:3, 3])])
        assert (np.abs(res.kappa * res.lengths) <= 1.0 + 1e-12).all()
    with pytest.raises(CcikError, match="<= 2"):
        ccik.solve_ends(robot, [ccik.EndTarget(3, [0, 0, 1])])
    with pytest.raises(CcikError, match="weight"):
        ccik.solve_ends(robot, [ccik.EndTarget(1, [0, 0, 1], weight=0.0)])
    with pytest.raises(CcikError, match="EndTarget"):
        ccik.solve_ends(robot, [np.eye(4)])  # type: ignore[list-item]
    with pytest.raises(CcikError, match="at least one"):
        ccik.solve_ends(robot, [])
    with pytest.raises(CcikError, match="inextensible"):
        ccik.solve_ends(ccik.Robot([1.0, 1.0], length_limits=[0.5, 1.5]),
                        [ccik.EndTarget(1, [0, 0, 1])])
    with pytest.raises(CcikError, match="shape"):
        ccik.solve_ends(robot, [ccik.EndTarget(1, [0, 0])])


def test_a_scene_is_kept_clear_while_the_middle_is_held() -> None:
    rng = np.random.default_rng(21)
    robot = ccik.Robot([1.0, 1.0, 1.0, 1.0], radius=0.05)
    solved = tried = 0
    while tried < 15:
        theta, phi = rng.uniform(0, np.pi / 2, 4), rng.uniform(-np.pi, np.pi, 4)
        F = robot.frames(theta, phi)
        pts = robot.backbone(theta, phi, points_per_segment=9).reshape(-1, 3)
        balls = []
        for p in pts[rng.choice(np.arange(5, len(pts)), 4, replace=False)]:
            d = rng.normal(size=3)
            balls.append(ccik.Sphere(p + 0.25 * d / np.linalg.norm(d), 0.12))
        scene = ccik.Scene(balls)
        if robot.clearance(theta, phi, scene=scene).min() < 0.01:
            continue  # the hidden configuration must be clear
        tried += 1
        targets = [ccik.EndTarget(1, F[1][:3, 3]), ccik.EndTarget(3, F[3])]
        res = ccik.solve_ends(robot, targets, scene=scene,
                              options=ccik.SolveOptions(margin=0.005))
        exact = robot.clearance(res.kappa, res.phi, scene=scene).min()
        assert res.clearance == pytest.approx(exact, abs=1e-12)
        assert exact >= 0.005 - 1e-12  # every answer, converged or not
        solved += res.success
    assert solved >= tried - 1
