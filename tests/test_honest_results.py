"""A result is the robot's own: its success is a configuration the robot can take and its
errors are measured on the robot a user has (issue 26, items 3, 4, 5 and 9).

Every check recomputes the tip independently (Webster-Jones arcs, scipy's ``logm`` and
``Rotation``) at the returned curvatures and planes with the robot's nominal lengths.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ccik
from tests.oracles import fk_webster_jones, log_se3, tip_errors

ROBOTS = Path(__file__).resolve().parents[1] / "examples" / "robots"


def nominal_tip(robot: ccik.Robot, res: ccik.IKResult) -> np.ndarray:
    """The tip of the robot (its nominal lengths) at the answer's curvatures and planes."""
    return fk_webster_jones(res.kappa, res.phi, robot.lengths)


def test_a_failed_vvl_run_reports_the_errors_of_the_robot_a_user_has() -> None:
    robot = ccik.Robot([0.05, 0.03])
    target = np.eye(4)
    target[2, 3] = 0.2  # beyond the robot's reach (0.08)
    res = ccik.solve(robot, target, "vvl")
    assert not res.success
    np.testing.assert_array_equal(res.lengths, robot.lengths)
    pos, rot = tip_errors(target, nominal_tip(robot, res))
    assert res.position_error == pytest.approx(pos, rel=1e-9)
    assert res.rotation_error == pytest.approx(rot, abs=1e-9)
    assert res.position_error > 0.1  # the old answer said 0.04: its virtual robot's
    assert res.length_error > 0.01  # vvl stopped with virtual lengths away from L ...
    assert not res.physical  # ... so its last iterate was no configuration of the robot


def test_vvl_answers_keep_the_robot_lengths_and_every_limit() -> None:
    robot = ccik.Robot.from_file(ROBOTS / "tendon-3section.toml")
    rng = np.random.default_rng(5)
    n = robot.n_segments
    theta = rng.uniform(0.0, 1.5, (60, n))  # bending angles within the limit pi / 2
    targets = robot.fk(theta / robot.lengths, rng.uniform(-np.pi, np.pi, (60, n)))
    batch = ccik.solve_batch(robot, targets, "vvl")
    assert batch.success.sum() > 10  # both kinds met
    assert (~batch.success).sum() > 10
    np.testing.assert_array_equal(batch.lengths, np.broadcast_to(robot.lengths, (60, n)))
    assert (np.abs(batch.kappa * robot.lengths) <= np.pi / 2 + 1e-9).all()
    assert robot.within_limits(batch.kappa, batch.phi, batch.lengths).all()
    for i in range(60):
        pos, rot = tip_errors(targets[i], nominal_tip(robot, batch[i]))
        assert batch.position_error[i] == pytest.approx(pos, rel=1e-7, abs=1e-15)
        if batch.success[i]:
            assert batch.position_tol is not None
            assert batch.rotation_tol is not None
            assert pos < batch.position_tol
            assert rot < batch.rotation_tol


def readme_case() -> tuple[ccik.Robot, np.ndarray]:
    robot = ccik.Robot([1.0, 1.0, 1.0, 1.0])
    kappa = np.pi / np.array([2, 3, 4, 5])
    phi = np.array([np.pi / 5, np.pi / 4, np.pi / 2, 3 * np.pi / 4])
    return robot, robot.fk(kappa, phi)


def test_a_coiled_answer_is_no_success_unless_asked() -> None:
    robot, target = readme_case()
    res = ccik.solve(robot, target, "vvl")  # converges to a segment bent past a turn
    bends = np.abs(res.kappa * robot.lengths)
    assert bends.max() > 2 * np.pi
    pos, rot = tip_errors(target, nominal_tip(robot, res))
    assert res.position_tol is not None
    assert res.rotation_tol is not None
    assert pos < res.position_tol  # the pose is met ...
    assert rot < res.rotation_tol
    assert res.status == ccik.Status.COILED  # ... by no real segment
    assert not res.success
    assert str(res.status) == "COILED"
    counted = ccik.solve(robot, target, "vvl", options=ccik.SolveOptions(coiled_success=True))
    assert counted.success
    assert counted.status == ccik.Status.CONVERGED
    assert ccik.SolveOptions.paper().coiled_success  # the study counts it, as the paper
    batch = ccik.solve_batch(robot, target[None], "vvl")
    assert batch.status[0] == ccik.Status.COILED
    assert not batch.success[0]


def test_a_segment_bent_to_lm_s_clamp_of_one_turn_is_not_coiled() -> None:
    """lm clamps every bending angle to one turn (2 pi); an extensible robot's answer can
    sit exactly there, and the product kappa l then rounds an ulp either side of 2 pi. Two
    such targets (of 2,000) were returned as COILED failures; they are converged answers
    (the tip checked by the Webster-Jones arcs at the answer's own lengths)."""
    robot = ccik.Robot(np.ones(5), length_limits=[0.7, 1.3])
    rng = np.random.default_rng(5)
    theta = rng.uniform(0, np.pi / 2, (2000, 5))
    phi = rng.uniform(-np.pi, np.pi, (2000, 5))
    lengths = rng.uniform(0.7, 1.3, (2000, 5))
    targets = robot.fk(theta / lengths, phi, lengths)[[696, 1433]]
    for target in targets:
        res = ccik.solve(robot, target)
        assert res.status == ccik.Status.CONVERGED
        assert res.max_bending == pytest.approx(2 * np.pi, rel=1e-12)  # at the clamp
        assert not res.coiled
        pos, rot = tip_errors(target, fk_webster_jones(res.kappa, res.phi, res.lengths))
        assert pos < 1e-8 * robot.total_length
        assert rot < 1e-8


def test_a_bending_limit_past_a_turn_allows_the_coiled_answer() -> None:
    _, target = readme_case()
    limited = ccik.Robot([1.0] * 4, max_bending=4 * np.pi - 0.1)  # the user allows coils
    res = ccik.solve(limited, target, "jacobian")
    assert res.coiled  # bent past a turn, which the limit allows
    assert np.abs(res.kappa).max() > 2 * np.pi
    assert res.success
    assert res.status == ccik.Status.CONVERGED


@pytest.mark.parametrize(("w_pos", "w_rot"), [(10.0, 1.0), (1.0, 10.0), (0.1, 1.0)])
def test_the_twist_criterion_judges_e_V_whatever_the_weights(w_pos: float, w_rot: float) -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0])
    rng = np.random.default_rng(11)
    targets = robot.fk(rng.uniform(0, 1.2, (40, 3)), rng.uniform(-np.pi, np.pi, (40, 3)))
    opts = ccik.SolveOptions(criterion="twist", tol=1e-8, position_weight=w_pos,
                             rotation_weight=w_rot, max_iter=60)
    for method in ("lm", "dls"):
        batch = ccik.solve_batch(robot, targets, method, options=opts)
        assert batch.success.any()
        for i in range(40):
            e_v = float(np.linalg.norm(log_se3(targets[i] @ np.linalg.inv(
                fk_webster_jones(batch.kappa[i], batch.phi[i], batch.lengths[i])))))
            assert batch.error[i] == pytest.approx(e_v, rel=1e-6, abs=1e-12)
            assert bool(batch.success[i]) == (batch.error[i] < 1e-8)
