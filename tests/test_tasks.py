"""Task types: position-only, pointing (position and the tip's z axis), weighted poses,
and the closest answer to an unreachable target.

Oracles independent of the kernel: central differences of FK for the task Jacobians,
FK-recomputed errors for the reported ones, a dense sample of a one-segment robot's
tip curve (refined by scipy) and the straight robot's reach for unreachable points.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import ccik
from ccik._kernels.solve.tasks import TASK_POINTING, TASK_POSITION, task_jacobian

METHODS = ["jacobian", "dls", "vvl", "lm"]


def _reachable(robot, count, seed):
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    kappa = rng.uniform(0.0, np.pi / 2, (count, n)) / robot.lengths
    return robot.fk(kappa, rng.uniform(-np.pi, np.pi, (count, n)))


def _fk_errors(robot, batch, targets):
    T = robot.fk(batch.kappa, batch.phi, batch.lengths)
    pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
    cos = np.clip((T[:, :3, 2] * targets[:, :3, 2]).sum(axis=1), -1.0, 1.0)
    sin = np.linalg.norm(np.cross(T[:, :3, 2], targets[:, :3, 2]), axis=1)
    return pos, np.arctan2(sin, cos)


@pytest.mark.parametrize("task", [TASK_POSITION, TASK_POINTING])
def test_task_jacobians_match_finite_differences_of_fk(task):
    robot = ccik.Robot([0.1, 0.07, 0.12])
    rng = np.random.default_rng(2)
    kappa, phi = rng.uniform(-9, 9, 3), rng.uniform(-3, 3, 3)
    J = robot.jacobian(kappa, phi, wrt_lengths=True)
    T = robot.fk(kappa, phi)
    task_jacobian(task, 1.0, 1.0, T[:3, :3].copy(), T[:3, 3].copy(), J, 9)
    x = np.concatenate([kappa, phi, robot.lengths])
    h = 1e-6
    for j in range(9):
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        Tp, Tm = robot.fk(xp[:3], xp[3:6], xp[6:]), robot.fk(xm[:3], xm[3:6], xm[6:])
        np.testing.assert_allclose(J[3:, j], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-7)
        if task == TASK_POSITION:
            assert (J[:3, j] == 0.0).all()
        else:  # the rows move z_e by omega x z_e, and hold no rotation about z_e
            dz = (Tp[:3, 2] - Tm[:3, 2]) / (2 * h)
            np.testing.assert_allclose(np.cross(J[:3, j], T[:3, 2]), dz, atol=1e-6)
            assert abs(J[:3, j] @ T[:3, 2]) < 1e-12


@pytest.mark.parametrize("task", ["position", "pointing"])
@pytest.mark.parametrize("n", range(1, 8))
def test_lm_solves_reachable_position_and_pointing_targets(task, n):
    robot = ccik.Robot(np.full(n, 0.05))
    targets = _reachable(robot, 60, seed=n)
    batch = ccik.solve_batch(robot, targets, task=task)
    pos, angle = _fk_errors(robot, batch, targets)
    verified = batch.success & (pos < 1e-8 * robot.total_length)
    if task == "pointing":
        verified &= angle < 1e-8
    assert verified.all()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("task", ["position", "pointing"])
def test_every_method_reports_the_tasks_own_errors(method, task):
    robot = ccik.Robot([0.1, 0.1, 0.1])
    targets = _reachable(robot, 20, seed=9)
    batch = ccik.solve_batch(robot, targets, method, task=task)
    pos, angle = _fk_errors(robot, batch, targets)
    np.testing.assert_allclose(batch.position_error, pos, rtol=1e-6, atol=1e-15)
    if task == "pointing":
        np.testing.assert_allclose(batch.rotation_error, angle, rtol=1e-6, atol=1e-12)
    else:
        assert (batch.rotation_error == 0.0).all()
    assert batch.success.any()  # every method solves some of them


def test_points_are_accepted_for_the_position_task():
    robot = ccik.Robot([0.1, 0.1])
    targets = _reachable(robot, 5, seed=1)
    from_points = ccik.solve_batch(robot, targets[:, :3, 3], task="position")
    from_poses = ccik.solve_batch(robot, targets, task="position")
    np.testing.assert_array_equal(from_points.kappa, from_poses.kappa)
    one = ccik.solve(robot, targets[0, :3, 3], task="position")
    assert one.success
    with pytest.raises(ccik.ShapeError, match=r"\(4, 4\) or \(3,\)"):
        ccik.solve(robot, [0.0, 0.1], task="position")
    with pytest.raises(ccik.ShapeError, match=r"4, 4\) for the pose task; got shape \(5, 3\)"):
        ccik.solve_batch(robot, targets[:, :3, 3], task="pose")
    with pytest.raises(ccik.InvalidOptionError, match="task must be one of"):
        ccik.solve(robot, targets[0], task="orientation")  # type: ignore[arg-type]


def test_pointing_target_is_a_rigid_transform_along_the_direction():
    T = ccik.pointing_target([[1.0, 2.0, 3.0], [0.0, 0.0, 0.0]],
                             [[0.0, 0.0, -2.0], [1.0, 1.0, 0.0]])
    for t, d in zip(T, ([0, 0, -1], np.array([1, 1, 0]) / np.sqrt(2)), strict=True):
        np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-15)
        assert np.linalg.det(t[:3, :3]) == pytest.approx(1.0)
        np.testing.assert_allclose(t[:3, 2], d, atol=1e-15)
    np.testing.assert_allclose(T[0, :3, 3], [1, 2, 3])
    with pytest.raises(ccik.InvalidTransformError, match="direction"):
        ccik.pointing_target([0, 0, 0], [0, 0, 0])


def _one_segment_distance(L, point):
    """Distance from ``point`` to the tip curve of one segment of length L (bending up
    to 2 pi, lm's bound): by symmetry a curve in the (rho, z) half-plane, sampled densely
    and refined."""
    rho, z = np.hypot(point[0], point[1]), point[2]

    def dist(t):
        if abs(t) < 1e-9:
            return np.hypot(rho, z - L)
        return np.hypot(rho - L / t * (1 - np.cos(t)), z - L / t * np.sin(t))

    ts = np.linspace(-2 * np.pi, 2 * np.pi, 40001)
    safe = np.where(np.abs(ts) < 1e-9, 1e-9, ts)
    d = np.hypot(rho - L / safe * (1 - np.cos(safe)), z - L / safe * np.sin(safe))
    i = int(np.argmin(d))
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
    refined = minimize_scalar(dist, bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-14}).fun
    return min(d[i], refined)


@pytest.mark.parametrize("point", [[0.02, 0.01, 0.03], [0.05, 0.0, 0.12], [0.0, 0.03, 0.06],
                                   [0.0, 0.0, 0.05], [0.2, 0.1, -0.05]])
def test_unreachable_points_get_the_closest_answer(point):
    """A one-segment robot reaches only a surface: off it (inside its bowl, beyond its
    reach, behind its base) the answer is the closest tip position, not a failure
    without an answer."""
    L = 0.1
    robot = ccik.Robot([L])
    res = ccik.solve(robot, point, task="position")
    assert not res.success
    assert res.status == ccik.Status.MAX_ITERATIONS
    tip = robot.fk(res.kappa, res.phi)[:3, 3]
    assert res.position_error == pytest.approx(np.linalg.norm(tip - point), abs=1e-15)
    assert abs(res.position_error - _one_segment_distance(L, np.array(point))) <= 1e-6 * L


def test_a_point_beyond_the_reach_gets_the_straight_robot():
    robot = ccik.Robot([0.1, 0.1, 0.1], max_bending=1.0)
    res = ccik.solve(robot, [0.0, 0.0, 0.5], task="position")
    assert not res.success
    assert res.position_error == pytest.approx(0.2, abs=1e-6 * 0.3)
    assert robot.within_limits(res.kappa, res.phi, res.lengths)


def test_weights_trade_position_against_rotation_on_unreachable_poses():
    """A one-segment robot reaches almost no full pose; weighting the position more
    brings the tip closer at the cost of the rotation, and the reverse."""
    robot = ccik.Robot([0.1])
    T = robot.fk([10.0], [0.5])
    T[:3, 3] += [0.01, -0.02, 0.0]  # no arc ends there with that rotation
    position_first = ccik.solve(robot, T, options=ccik.SolveOptions(
        position_weight=100.0, rotation_weight=1.0))
    rotation_first = ccik.solve(robot, T, options=ccik.SolveOptions(
        position_weight=1.0, rotation_weight=100.0))
    assert position_first.position_error < rotation_first.position_error
    assert rotation_first.rotation_error < position_first.rotation_error


def test_weighted_pose_on_reachable_targets_is_still_solved():
    robot = ccik.Robot([0.1, 0.1, 0.1])
    targets = _reachable(robot, 50, seed=4)
    options = ccik.SolveOptions(position_weight=5.0, rotation_weight=0.2)
    batch = ccik.solve_batch(robot, targets, options=options)
    assert batch.success.all()


def test_the_task_is_part_of_the_options_and_their_json():
    options = ccik.SolveOptions(task="pointing", position_weight=2.0)
    assert ccik.SolveOptions.from_json(options.to_json()) == options
    with pytest.raises(ccik.InvalidOptionError, match="position_weight"):
        ccik.SolveOptions(position_weight=0.0)


def test_unreachable_points_on_an_actuator_limited_robot_stay_within_its_limits():
    """Points mostly out of reach of a tendon robot: lm restarts, then polishes from an
    earlier iterate; every answer must still lie within the tendon limits."""
    robot = ccik.Robot(np.full(3, 0.1), max_bending=np.pi / 2,
                       actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012)))
    points = np.random.default_rng(3).uniform(-0.3, 0.3, (300, 3))
    batch = ccik.solve_batch(robot, points, task="position")
    assert (~batch.success).sum() > 250
    assert robot.within_limits(batch.kappa, batch.phi, batch.lengths).all()
    tips = robot.fk(batch.kappa, batch.phi, batch.lengths)[:, :3, 3]
    np.testing.assert_allclose(batch.position_error, np.linalg.norm(tips - points, axis=1),
                               rtol=1e-9, atol=1e-13)


def test_the_closest_answer_is_the_minimum_for_nearly_every_point():
    """200 random points around a one-segment robot (almost none reachable): the
    returned distance is the true minimum to 1e-6 x L for at least 99% of them, and
    never below it."""
    L = 0.1
    robot = ccik.Robot([L])
    points = np.random.default_rng(12).uniform(-0.15, 0.15, (200, 3))
    batch = ccik.solve_batch(robot, points, task="position")
    truth = np.array([_one_segment_distance(L, p) for p in points])
    gap = (batch.position_error - truth) / L
    assert gap.min() > -1e-12
    assert (gap <= 1e-6).mean() >= 0.99
