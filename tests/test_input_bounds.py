"""What the arithmetic cannot hold is refused with a clear error, and what real pipelines
produce is taken (issue 26, items 10 and 15): targets far beyond the robot and robots of
absurd size are refused up front (they broke the kernel: ZeroDivisionError, garbage rows);
rotations rounded to a few decimals or stored in float32 are projected onto the nearest
rotation, and the result says so."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ccik
from tests.oracles import fk_webster_jones, tip_errors

ROBOT = ccik.Robot([1.0, 1.0, 1.0])
TARGET = ROBOT.fk([0.5, 0.3, 0.2], [0.1, 0.5, -1.0])


def far_target(distance: float) -> np.ndarray:
    T = np.eye(4)
    T[0, 3] = distance
    return T


@pytest.mark.parametrize("distance", [1e155, 1e300, -1e20])
def test_a_target_beyond_any_meaning_is_refused_everywhere(distance: float) -> None:
    T = far_target(distance)
    with pytest.raises(ccik.InvalidTransformError, match="robot lengths"):
        ccik.solve(ROBOT, T)
    with pytest.raises(ccik.InvalidTransformError, match=r"targets\[1\] lies"):
        ccik.solve_batch(ROBOT, np.stack([np.eye(4), T, np.eye(4)]))
    solver = ccik.Solver(ROBOT)
    with pytest.raises(ccik.InvalidTransformError, match="robot lengths"):
        solver.step(T)  # the kernel's fast path checks it too
    assert solver.step(TARGET).success  # and the solver is still fine


def test_a_far_but_sensible_unreachable_target_is_solved_to_its_closest() -> None:
    res = ccik.solve(ROBOT, far_target(1e6), task="position")
    assert not res.success
    assert np.isfinite(res.kappa).all()
    assert 1e6 - 3.0 <= res.position_error < 1e6  # the robot (3 long) leans towards it


@pytest.mark.parametrize("lengths", [[1e-300, 1e-300], [1e300, 1.0], [1e-200, 1e200],
                                     [1.0, 1e9]])
def test_robots_beyond_double_precision_are_refused(lengths: list[float]) -> None:
    with pytest.raises(ccik.InvalidLengthError, match="segment"):
        ccik.Robot(lengths)


def test_robots_of_any_ordinary_unit_are_taken() -> None:
    for scale in (1e-9, 1e-3, 1.0, 1e3, 1e9):  # nanometres to gigametres
        robot = ccik.Robot(scale * np.array([1.0, 1.0, 1.0]))
        res = ccik.solve(robot, robot.fk(np.array([0.5, 0.3, 0.2]) / scale,
                                         [0.1, 0.5, -1.0]))
        assert res.success
        assert np.isfinite(res.kappa).all()


def rounded(T: np.ndarray, decimals: int) -> np.ndarray:
    return np.round(T, decimals)


@pytest.mark.parametrize("make", [lambda T: rounded(T, 6), lambda T: T.astype(np.float32),
                                  lambda T: rounded(T, 5)])
def test_near_rotations_are_projected_and_the_result_says_so(
        make: Callable[[np.ndarray], np.ndarray]) -> None:
    given = make(TARGET)
    R = np.asarray(given, dtype=float)[:3, :3]
    assert np.abs(R.T @ R - np.eye(3)).max() > 1e-9  # not a rotation to 1e-9
    nearest = Rotation.from_matrix(R).as_matrix()  # scipy's projection, independently
    res = ccik.solve(ROBOT, given)
    assert res.success
    assert res.projected
    reached = fk_webster_jones(res.kappa, res.phi, ROBOT.lengths)
    goal = np.eye(4)
    goal[:3, :3], goal[:3, 3] = nearest, np.asarray(given, dtype=float)[:3, 3]
    pos, rot = tip_errors(goal, reached)
    assert res.position_tol is not None
    assert res.rotation_tol is not None
    assert pos < res.position_tol
    assert rot < 10 * res.rotation_tol
    solver = ccik.Solver(ROBOT)
    assert solver.solve(np.asarray(given, dtype=float)).projected  # the fast path too
    assert not solver.solve(TARGET).projected
    batch = ccik.solve_batch(ROBOT, np.stack([TARGET, np.asarray(given, dtype=float)]))
    assert batch.projected is not None
    assert batch.projected.tolist() == [False, True]
    assert batch[1].projected
    assert not batch[0].projected


@pytest.mark.parametrize("damage", [1e-3, 0.1])
def test_what_is_not_a_rotation_is_still_refused(damage: float) -> None:
    T = TARGET.copy()
    T[0, 0] += damage
    with pytest.raises(ccik.InvalidTransformError, match="more than the tolerance 1e-05"):
        ccik.solve(ROBOT, T)
    with pytest.raises(ccik.InvalidTransformError):
        ccik.Solver(ROBOT).step(T)
    mirror = TARGET.copy()
    mirror[:3, 0] *= -1.0  # det -1: a reflection, however orthonormal
    with pytest.raises(ccik.InvalidTransformError, match="det"):
        ccik.solve(ROBOT, mirror)


@pytest.mark.parametrize(("field", "value"), [("tol", 1.0), ("tol", 1e30), ("tols", (1e-4, 2.0))])
def test_tolerances_are_relative_and_below_one(field: str, value: Any) -> None:
    with pytest.raises(ccik.InvalidOptionError, match=r"tols?(\[1\])? must be in \(0, 1\)"):
        ccik.SolveOptions(**{field: value})


def test_the_start_length_ratio_is_bounded() -> None:
    with pytest.raises(ccik.InvalidOptionError, match=r"vvl.length_ratio must be in \(0, 100\]"):
        ccik.VVLOptions(length_ratio=1e30)


@pytest.mark.parametrize("call", [
    lambda: ccik.Robot.from_file(None),
    lambda: ccik.Robot([1.0]).to_file(5),
    lambda: ccik.Robot.from_dict({"lengths": [1.0], "tendons": 5}),
    lambda: ccik.Robot.from_dict({"lengths": [1.0], "bellows": {}}),
    lambda: ccik.NearestTo("abc", [0.0]),
    lambda: ccik.NearestTo(cast(Any, [{}]), [0.0]),
    lambda: ccik.DLSOptions(damping=1e-300),
    lambda: ccik.Robot([1.0]).backbone([0.1], [0.0], points_per_segment=2**53),
    lambda: ccik.solve_all(ccik.Robot([1.0]), np.eye(4), seeds=2**53),
], ids=["from_file None", "to_file 5", "tendons 5", "bellows without radius",
        "NearestTo string", "NearestTo dict", "damping 1e-300", "backbone 2**53 points",
        "solve_all 2**53 seeds"])
def test_api_misuse_found_by_the_fault_campaign_is_a_ccik_error(
        call: Callable[[], object]) -> None:
    with pytest.raises(ccik.CcikError):  # was TypeError, ValueError, ZeroDivisionError, MemoryError
        call()


def test_a_boolean_bending_limit_in_degrees_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text("lengths = [1.0]\nmax_bending_deg = true\n")  # was read as 1 degree
    with pytest.raises(ccik.RobotFileError, match="max_bending_deg must be a number"):
        ccik.Robot.from_file(path)


KINEMATICS: dict[str, Callable[..., Any]] = {
    "fk": ROBOT.fk, "jacobian": ROBOT.jacobian, "frames": ROBOT.frames,
    "backbone": ROBOT.backbone}


@pytest.mark.parametrize("call", sorted(KINEMATICS))
@pytest.mark.parametrize(("kappa", "lengths", "error"), [
    ([1e308, 0.0, 0.0], None, ccik.InvalidConfigurationError),  # before: NaN poses
    ([1e200, 1.0, 0.0], None, ccik.InvalidConfigurationError),
    ([1e210, 0.0, 0.0], [1e-100, 1.0, 1.0], ccik.InvalidConfigurationError),
    ([1e101, 0.0, 0.0], None, ccik.InvalidConfigurationError),
    ([1.0, 1.0, 1.0], [1e308, 1.0, 1.0], ccik.InvalidLengthError),
    ([1.0, 1.0, 1.0], [1e200, 1.0, 1.0], ccik.InvalidLengthError),
])
def test_configurations_the_kinematics_cannot_evaluate_are_refused(
        call: str, kappa: list[float], lengths: list[float] | None,
        error: type[Exception]) -> None:
    with pytest.raises(error, match=r"at most 1e\+100 rad|must lie in"):
        KINEMATICS[call](kappa, [0.0, 0.5, 1.0], lengths)


def test_configurations_up_to_the_bound_match_the_closed_form() -> None:
    phi = np.array([0.0, 0.5, 1.0])
    for kappa, lengths in (([9e5, 1e-3, 0.0], [1.0, 1.0, 1.0]),
                           ([1e98, 2.0, 3e-91], [1e-93, 1.0, 1e90])):
        k, ell = np.array(kappa), np.array(lengths)
        T = ROBOT.fk(k, phi, ell)
        assert np.isfinite(T).all()
        assert np.isfinite(ROBOT.jacobian(k, phi, ell)).all()
        expected = fk_webster_jones(k, phi, ell)
        scale = float(np.sum(ell))
        assert np.allclose(T[:3, :3], expected[:3, :3], atol=1e-6)
        assert np.allclose(T[:3, 3], expected[:3, 3], atol=1e-9 * scale)
    # bent 1e99 rad (a diverged run of the paper's methods ends near 1e9): still evaluable
    k = np.array([1e99, 1e-3, 0.0])
    for call in KINEMATICS.values():
        assert np.isfinite(call(k, phi)).all()


@pytest.mark.parametrize("twist", [[1e155, 0, 0, 0, 0, 0], [0, 0, 0, 1e155, 0, 0],
                                   [2e6, 0, 0, 0, 0, 0]])
def test_twists_whose_exponential_overflows_are_refused(twist: list[float]) -> None:
    for f in (ccik.se3.exp, ccik.se3.left_jacobian):  # before: NaN matrices
        with pytest.raises(ccik.InvalidConfigurationError, match=r"\|omega\| <= 1e\+06"):
            f(np.array(twist, dtype=float))


def test_twists_within_the_bound_keep_exp_and_its_jacobian_finite_and_rigid() -> None:
    xi = np.array([[9e5, 0.0, 0.0, 0.0, 0.0, 9e99], [0.0, 3.0, 4.0, 1e50, 0.0, 0.0]])
    T = ccik.se3.exp(xi)
    assert np.isfinite(T).all()
    assert np.isfinite(ccik.se3.left_jacobian(xi)).all()
    R = T[:, :3, :3]
    assert np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9)
    # rotation about x by 9e5 rad (numpy's own reduction of the angle)
    assert np.allclose(R[0], [[1, 0, 0], [0, np.cos(9e5), -np.sin(9e5)],
                              [0, np.sin(9e5), np.cos(9e5)]], atol=1e-9)


def test_a_start_bent_beyond_the_bound_is_refused() -> None:
    with pytest.raises(ccik.InvalidConfigurationError, match="kappa0 bends"):
        ccik.solve(ROBOT, TARGET, kappa0=[1e308, 0.0, 0.0])  # before: NaN errors
    with pytest.raises(ccik.InvalidConfigurationError, match="kappa0 bends"):
        ccik.solve_batch(ROBOT, np.stack([TARGET, TARGET]),
                         kappa0=[[0.0, 0.0, 0.0], [0.0, 2e6, 0.0]])
    assert ccik.solve(ROBOT, TARGET, kappa0=[1e3, 0.0, 0.0]).error >= 0.0  # bent, fine


def test_a_robot_name_is_a_label_of_bounded_length(tmp_path: Path) -> None:
    with pytest.raises(ccik.InvalidOptionError, match="at most 1000 characters"):
        ccik.Robot([1.0], name="r" * 100_000)  # before: ccik demo printed it for minutes
    path = tmp_path / "long.toml"
    path.write_text(f'name = "{"r" * 1001}"\nlengths = [1.0]\n')
    with pytest.raises(ccik.RobotFileError, match="name must be at most 1000"):
        ccik.Robot.from_file(path)
    assert ccik.Robot([1.0], name="r" * 1000).name == "r" * 1000


def test_a_robot_file_is_not_written_into_a_fifo(tmp_path: Path) -> None:
    import os

    fifo = tmp_path / "robot.toml"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # so the old code did not hang
    try:
        with pytest.raises(ccik.RobotFileError, match="not a regular file"):
            ROBOT.to_file(fifo)
        assert os.read(reader, 100) == b""  # nothing was written into it
    finally:
        os.close(reader)
