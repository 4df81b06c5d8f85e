"""ccik.pose_error against scipy's matrix logarithm."""

from __future__ import annotations

import numpy as np
import pytest

import ccik
from tests.oracles import log_se3, random_rotation


def random_pose(rng: np.random.Generator) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = rng.normal(size=3)
    return T


def test_matches_norm_of_logm() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        A, B = random_pose(rng), random_pose(rng)
        expected = np.linalg.norm(log_se3(A @ np.linalg.inv(B)))
        assert ccik.pose_error(A, B) == pytest.approx(expected, rel=1e-10, abs=1e-13)


def test_zero_for_equal_poses_and_broadcasting() -> None:
    rng = np.random.default_rng(1)
    A = np.stack([random_pose(rng) for _ in range(3)])
    assert ccik.pose_error(A[0], A[0]) == pytest.approx(0.0, abs=1e-15)
    e = np.asarray(ccik.pose_error(A, A[0]))
    assert e.shape == (3,)
    assert e[0] == pytest.approx(0.0, abs=1e-15)
    assert e[1] == pytest.approx(ccik.pose_error(A[1], A[0]), rel=1e-15)


def test_pure_translation_and_rotation() -> None:
    T = np.eye(4)
    T[:3, 3] = [0.3, 0.4, 0.0]
    assert ccik.pose_error(T, np.eye(4)) == pytest.approx(0.5, rel=1e-15)
    R = np.eye(4)
    R[:2, :2] = [[0.0, -1.0], [1.0, 0.0]]
    assert ccik.pose_error(R, np.eye(4)) == pytest.approx(np.pi / 2, rel=1e-15)


def test_mismatched_batches_raise() -> None:
    with pytest.raises(ccik.ShapeError, match="broadcastable"):
        ccik.pose_error(np.broadcast_to(np.eye(4), (2, 4, 4)),
                        np.broadcast_to(np.eye(4), (3, 4, 4)))


def test_length_unit_matches_the_kernels_error() -> None:
    """pose_error(..., length_unit=robot.length_unit) is the IK's reported e_V, and
    equals scipy's logm of the poses with translations divided by the unit."""
    rng = np.random.default_rng(4)
    A, B = random_pose(rng), random_pose(rng)
    A2, B2 = A.copy(), B.copy()
    A2[:3, 3] /= 25.0
    B2[:3, 3] /= 25.0
    expected = np.linalg.norm(log_se3(A2 @ np.linalg.inv(B2)))
    assert ccik.pose_error(A, B, length_unit=25.0) == pytest.approx(expected, rel=1e-10)
    robot = ccik.Robot([30.0, 25.0, 20.0])
    target = robot.fk([0.02, 0.03, 0.01], [0.0, 1.0, 2.0])
    res = ccik.solve(robot, target, "auto", ccik.SolveOptions(max_iter=2))
    got = ccik.pose_error(target, robot.fk(res.kappa, res.phi), length_unit=robot.length_unit)
    assert got == pytest.approx(res.error, rel=1e-9, abs=1e-15)
    with pytest.raises(ccik.InvalidOptionError, match="length_unit"):
        ccik.pose_error(A, B, length_unit=0.0)
