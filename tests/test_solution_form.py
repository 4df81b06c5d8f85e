"""What a solve returns: the best iterate of a failed run, and the canonical form."""

from __future__ import annotations

import numpy as np
import pytest

import ccik
from ccik import paper_case
from tests.oracles import fk_expm, tip_errors


def unreachable_target(robot: ccik.Robot) -> np.ndarray:
    """A pose 3 total lengths above the base: never reachable, so lm restarts."""
    T = np.eye(4)
    T[2, 3] = 3.0 * robot.total_length
    return T


def test_best_iterate_is_the_closest_of_the_whole_run() -> None:
    """With the twist criterion (lm: no lengths) the returned configuration is the
    iterate of smallest e_V, checked against the history and by scipy's kinematics
    (without lm's closing polish, so that both runs take the same iterates)."""
    robot = ccik.Robot([1.0, 1.0, 1.0])
    T = unreachable_target(robot)
    no_polish = ccik.LMOptions(polish=0)
    res = ccik.solve(robot, T, "lm", ccik.SolveOptions(criterion="twist", max_iter=200,
                                                      lm=no_polish), history=True)
    raw = ccik.solve(robot, T, "lm", ccik.SolveOptions(criterion="twist", max_iter=200,
                                                      best_iterate=False, canonical=False,
                                                      lm=no_polish))
    assert not res.success
    assert res.history is not None
    k = int(np.argmin(res.history.error))
    assert res.error == res.history.error[k]
    assert res.error < raw.error  # the last iterate is not the best one here
    np.testing.assert_array_equal(raw.kappa, res.history.kappa[-1])
    best = fk_expm(res.history.kappa[k], res.history.phi[k], res.history.lengths[k])
    mine = fk_expm(res.kappa, res.phi, res.lengths)
    np.testing.assert_allclose(mine, best, rtol=0, atol=1e-12)


def test_best_iterate_with_the_tip_criterion() -> None:
    """No iterate of the history is closer to success (max of the error/tolerance
    ratios, by independent kinematics) than the returned configuration."""
    robot = ccik.Robot([0.3, 0.25, 0.2])
    T = unreachable_target(robot)
    res = ccik.solve(robot, T, "lm", ccik.SolveOptions(max_iter=120), history=True)
    assert res.history is not None
    assert res.position_tol
    assert res.rotation_tol

    def closeness(kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray) -> float:
        pos, rot = tip_errors(T, fk_expm(kappa, phi, lengths))
        assert res.position_tol
        assert res.rotation_tol
        return max(pos / res.position_tol, rot / res.rotation_tol)

    h = res.history
    mine = closeness(res.kappa, res.phi, res.lengths)
    every = [closeness(h.kappa[k], h.phi[k], h.lengths[k]) for k in range(len(h.error))]
    assert mine <= min(every) * (1 + 1e-9)


def test_the_paper_conventions_return_the_last_iterate() -> None:
    robot = paper_case.robot()
    res = ccik.solve(robot, paper_case.target(), "jacobian", ccik.SolveOptions.paper(),
                     kappa0=paper_case.KAPPA / 2, phi0=paper_case.PHI + np.pi, history=True)
    assert res.history is not None
    np.testing.assert_array_equal(res.kappa, res.history.kappa[-1])
    np.testing.assert_array_equal(res.phi, res.history.phi[-1])


@pytest.mark.parametrize("method", ["jacobian", "dls", "vvl", "lm"])
def test_canonical_form_is_the_same_arcs(method: str) -> None:
    """kappa >= 0, phi in (-pi, pi], and the same backbone as the raw iterate."""
    rng = np.random.default_rng(8)
    robot = ccik.Robot(np.ones(4))
    T = robot.fk(rng.uniform(0, np.pi / 2, (40, 4)), rng.uniform(-np.pi, np.pi, (40, 4)))
    canon = ccik.solve_batch(robot, T, method)
    raw = ccik.solve_batch(robot, T, method, ccik.SolveOptions(canonical=False))
    assert np.all(canon.kappa >= 0)
    assert np.all((canon.phi > -np.pi) & (canon.phi <= np.pi))
    np.testing.assert_array_equal(canon.iterations, raw.iterations)
    a = robot.backbone(canon.kappa, canon.phi, canon.lengths, points_per_segment=5)
    b = robot.backbone(raw.kappa, raw.phi, raw.lengths, points_per_segment=5)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
    flipped = raw.kappa < 0
    assert flipped.any()  # the test exercises the sign convention
    np.testing.assert_allclose(canon.kappa[flipped], -raw.kappa[flipped], rtol=1e-15)


def test_vvl_planes_are_wrapped() -> None:
    """The validation case's vvl run at beta 0.5 drifts to planes such as 36.55 rad."""
    robot, T = paper_case.robot(), paper_case.target()
    raw = ccik.solve(robot, T, "vvl", ccik.SolveOptions(canonical=False))
    canon = ccik.solve(robot, T, "vvl")
    assert np.abs(raw.phi).max() > 2 * np.pi
    assert np.all(np.abs(canon.phi) <= np.pi)
    assert canon.success == raw.success
    pos, rot = tip_errors(robot.fk(canon.kappa, canon.phi, canon.lengths),
                          robot.fk(raw.kappa, raw.phi, raw.lengths))
    assert pos < 1e-13
    assert rot < 1e-13


def test_straight_segment_keeps_its_plane() -> None:
    robot = ccik.Robot([1.0, 1.0])
    T = robot.fk([0.0, 0.7], [0.0, 0.4])
    res = ccik.solve(robot, T, "lm", ccik.SolveOptions(max_iter=0), kappa0=[0.0, 0.7],
                     phi0=[2.5 + 2 * np.pi, 0.4])
    assert res.success
    assert res.kappa[0] == 0.0
    assert res.phi[0] == pytest.approx(2.5, abs=1e-14)
