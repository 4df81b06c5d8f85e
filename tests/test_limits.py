"""Robots with limits: bending, curvature, extensible lengths, actuator displacements.

Checked against invariants independent of the kernel: every returned configuration
lies within the limits (``Robot.within_limits``, recomputed in NumPy), success is
verified by forward kinematics, and unreachable targets never give an answer outside.
"""

import numpy as np
import pytest

import ccik
from ccik.study.sampling import configurations_within


def _targets(robot, count, seed=0):
    rng = np.random.default_rng(seed)
    theta, phi, ell = configurations_within(rng, count, robot, (0.0, np.pi / 2), (-np.pi, np.pi))
    return robot.fk(theta / ell, phi, ell), (theta, phi, ell)


def _check_inside(robot, batch):
    assert robot.within_limits(batch.kappa, batch.phi, batch.lengths).all()
    theta = np.abs(batch.kappa * batch.lengths)
    assert (theta <= robot.limits.max_bending).all()
    lo, hi = robot.limits.length_limits.T
    assert ((batch.lengths >= lo) & (batch.lengths <= hi)).all()


def _verified(robot, batch, targets):
    T = robot.fk(batch.kappa, batch.phi, batch.lengths)
    pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
    return batch.success & (pos < 1e-7 * robot.total_length)


ROBOTS = {
    "bending": lambda: ccik.Robot([0.1, 0.08, 0.06], max_bending=np.pi / 2),
    "curvature": lambda: ccik.Robot([0.1, 0.08, 0.06], max_curvature=12.0),
    "extensible": lambda: ccik.Robot([0.2, 0.2, 0.2], length_limits=[0.1, 0.3],
                                     max_bending=np.pi / 2),
    "tendons": lambda: ccik.Robot([0.1, 0.1, 0.1], max_bending=np.pi / 2,
                                  actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012))),
    "bellows": lambda: ccik.Robot([0.2, 0.2], length_limits=[0.1, 0.3],
                                  actuators=ccik.Bellows(0.05, limits=(-0.09, 0.09))),
}


@pytest.mark.parametrize("name", sorted(ROBOTS))
@pytest.mark.parametrize("method", ["lm", "jacobian", "dls"])
def test_answers_lie_within_limits_and_reachable_targets_are_solved(name, method):
    robot = ROBOTS[name]()
    targets, _ = _targets(robot, 150)
    batch = ccik.solve_batch(robot, targets, method)
    _check_inside(robot, batch)
    if method == "lm":
        assert _verified(robot, batch, targets).mean() >= 0.97


def test_extensible_lengths_are_unknowns_of_the_ik():
    robot = ROBOTS["extensible"]()
    targets, (_, _, _ell) = _targets(robot, 100, seed=3)
    batch = ccik.solve_batch(robot, targets)
    assert _verified(robot, batch, targets).mean() >= 0.97
    # the solved lengths differ from the nominal ones (they are real unknowns)
    assert np.abs(batch.lengths - robot.lengths).max() > 0.05
    assert (batch.length_error == 0.0).all()


def test_unreachable_target_returns_a_configuration_within_limits():
    robot = ccik.Robot([0.1, 0.1, 0.1], max_bending=0.3)
    far = robot.fk(np.full(3, 20.0), np.zeros(3))  # bent far past the limit
    beyond = np.eye(4)
    beyond[2, 3] = 0.5  # beyond the robot's length
    batch = ccik.solve_batch(robot, np.stack([far, beyond]))
    assert not batch.success.any()
    assert (batch.status == ccik.Status.MAX_ITERATIONS).all()
    _check_inside(robot, batch)
    # the closest configuration found: straight for the point straight ahead
    assert batch.position_error[1] == pytest.approx(0.2, abs=1e-6)


def test_a_start_outside_the_limits_is_moved_inside():
    robot = ccik.Robot([0.1, 0.1], max_bending=0.5, length_limits=[0.05, 0.15])
    target = robot.fk(np.array([3.0, 2.0]), np.array([0.3, 1.0]))
    res = ccik.solve(robot, target, kappa0=[100.0, -100.0], phi0=[0.0, 0.0],
                     options=ccik.SolveOptions(max_iter=0))
    assert robot.within_limits(res.kappa, res.phi, res.lengths)


def test_unlimited_robot_is_not_limited():
    robot = ccik.Robot([1.0, 1.0])
    assert not robot.has_limits
    assert np.isinf(robot.limits.max_bending).all()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"max_bending": -1.0}, "max_bending must be > 0"),
    ({"max_bending": [1.0, 2.0, 3.0]}, "shape (2,)"),
    ({"length_limits": [0.5, 0.9]}, "do not contain its nominal length"),
    ({"length_limits": [[0.5, 2.0]]}, "shape (2, 2)"),
    ({"max_curvature": float("nan")}, "must not be NaN"),
    ({"actuators": ccik.Tendons(0.1, limits=(0.01, 0.02))}, "low <= 0 <= high"),
    ({"actuators": ccik.Tendons(0.1, count=2, offsets=0.0),
      "length_limits": [0.5, 2.0]}, "180 degrees apart and leave the bending plane"),
    ({"actuators": "tendons"}, "must be a ccik.Tendons"),
])
def test_bad_limits_are_refused_with_a_clear_message(kwargs, message):
    with pytest.raises(ccik.CcikError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ccik.Robot([1.0, 1.0], **kwargs)


def test_vvl_refuses_extensible_robots():
    robot = ROBOTS["extensible"]()
    with pytest.raises(ccik.InvalidOptionError, match="extensible"):
        ccik.solve(robot, np.eye(4), "vvl")


def test_unlimited_results_are_unchanged_by_the_limit_machinery():
    """Limits that are never active (huge bounds) give the unlimited iterations."""
    free = ccik.Robot([1.0, 1.0, 1.0])
    loose = ccik.Robot([1.0, 1.0, 1.0], max_bending=4 * np.pi)  # the largest finite limit
    rng = np.random.default_rng(5)
    targets = free.fk(rng.uniform(0, 1.5, (50, 3)), rng.uniform(-3, 3, (50, 3)))
    a = ccik.solve_batch(free, targets)
    b = ccik.solve_batch(loose, targets)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_allclose(a.kappa, b.kappa, rtol=0, atol=1e-9)


def test_bending_coordinates_match_finite_differences_of_fk():
    """The step's Jacobian in (theta, phi, l), theta = kappa l, against central
    differences of FK (spatial twist of T(q + h dq) T(q)^-1)."""
    from ccik._kernels.solve.limits import bending_coordinates

    robot = ccik.Robot([0.1, 0.15, 0.08], length_limits=[0.05, 0.2])
    rng = np.random.default_rng(11)
    kappa, phi, ell = rng.uniform(-8, 8, 3), rng.uniform(-3, 3, 3), rng.uniform(0.06, 0.18, 3)
    J = robot.jacobian(kappa, phi, ell, wrt_lengths=True)
    x = np.concatenate([kappa, phi, ell])
    bending_coordinates(J, x, 3)
    theta = kappa * ell
    h = 1e-6
    for j in range(9):
        q = np.concatenate([theta, phi, ell])
        qp, qm = q.copy(), q.copy()
        qp[j] += h
        qm[j] -= h
        Tp = robot.fk(qp[:3] / qp[6:], qp[3:6], qp[6:])
        Tm = robot.fk(qm[:3] / qm[6:], qm[3:6], qm[6:])
        twist = ccik.se3.log(Tp @ np.linalg.inv(Tm)) / (2 * h)
        np.testing.assert_allclose(J[:, j], twist, atol=1e-6 * max(1.0, np.abs(twist).max()))


def test_targets_on_the_edge_of_the_actuator_limits_are_solved():
    """Configurations whose largest tendon displacement is 99.9% of its limit: the
    solution lies on (or next to) an actuator bound, where a step that ignores the
    bound zig-zags against it."""
    limit = 0.008
    robot = ccik.Robot(np.full(5, 0.1), max_bending=np.pi / 2,
                       actuators=ccik.Tendons(0.01, limits=(-limit, limit)))
    rng = np.random.default_rng(4)
    theta = rng.uniform(0.2, 1.2, (200, 5))
    phi = rng.uniform(-np.pi, np.pi, (200, 5))
    ell = np.full((200, 5), 0.1)
    straight = robot.actuator_lengths(np.zeros((200, 5)), phi)
    shift = np.abs(robot.actuator_lengths(theta / ell, phi) - straight).max(axis=(1, 2))
    theta *= (0.999 * limit / shift)[:, None]  # displacement is linear in theta
    targets = robot.fk(theta / ell, phi)
    batch = ccik.solve_batch(robot, targets)
    _check_inside(robot, batch)
    assert _verified(robot, batch, targets).mean() >= 0.99


def test_the_movement_bound_that_skips_actuator_checks_holds():
    """While the iterate is far from its actuator bounds the kernel skips evaluating the
    displacements, trusting a bound per displacement on how far it can have moved; check
    those bounds against the displacements' true change (NumPy's actuator lengths) on
    random moves, small to past a half turn of the planes and through straight (kappa
    changing sign, where the bound's theta theta' < 0 branch applies)."""
    from ccik._kernels.solve.limits import ACT_FIRST, ACT_LAST, movement_reach

    robot = ccik.Robot([1.0, 1.0, 1.0], length_limits=[0.5, 1.5],
                       actuators=ccik.Tendons([0.1, 0.08, 0.05], offsets=[0.0, 0.7, 1.9],
                                              limits=(-0.3, 0.3)))
    seg, _, bounds, _ = robot.kernel_limits
    first = bounds[:, ACT_FIRST].astype(int)
    last = bounds[:, ACT_LAST].astype(int)
    reach = np.empty(4)
    rng = np.random.default_rng(8)
    for scale in (1e-6, 1e-3, 0.1, 1.0, 4.0):
        for _ in range(200):
            a = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-4, 4, 3),
                                rng.uniform(0.5, 1.5, 3)])
            x = a + scale * rng.normal(size=9)
            x[6:] = np.clip(x[6:], 0.5, 1.5)
            moved = np.abs(robot.actuator_lengths(x[:3], x[3:6], x[6:])
                           - robot.actuator_lengths(a[:3], a[3:6], a[6:])).reshape(-1)
            movement_reach(x, a, 3, seg, reach)
            bound = reach[last + 1] - reach[first]
            assert np.all(moved <= bound * (1 + 1e-12) + 1e-15)
    assert (first == 0).all()
    assert (last == np.repeat([0, 1, 2], 3)).all()


def test_projection_onto_actuator_limits_tracks_displacements():
    """The alternating projections update the displacements through the Gram matrix
    instead of re-evaluating them: check the tracked values against NumPy's M @ z, and
    that a converged projection lands inside every tightened limit."""
    from ccik._kernels.solve.limits import (
        ACT_HI_T,
        ACT_LO_T,
        SEG_BENDING,
        _project,
        actuators_within,
    )

    robot = ccik.Robot([1.0, 1.0, 1.0], max_bending=1.2, length_limits=[0.5, 1.5],
                       actuators=ccik.Tendons([0.1, 0.08, 0.05], offsets=[0.0, 0.7, 1.9],
                                              limits=(-0.15, 0.15)))
    seg, matrix, bounds, gram = robot.kernel_limits
    L = robot.lengths
    disp = np.empty(matrix.shape[0])
    rng = np.random.default_rng(3)
    converged = outside = 0
    for _ in range(300):
        z = rng.uniform(-0.05, 0.05, 9) + 0.3 * rng.normal(size=9)  # as a step leaves
        outside += not actuators_within(z, matrix, bounds, 0, 1, disp)
        if _project(z, 3, L, seg, matrix, bounds, gram, disp):
            converged += 1
            d = matrix @ z
            np.testing.assert_allclose(disp, d, rtol=0, atol=1e-12)
            assert np.all(d >= bounds[:, ACT_LO_T] - 1e-12)
            assert np.all(d <= bounds[:, ACT_HI_T] + 1e-12)
            assert np.all(np.hypot(z[3:6], z[6:]) <= seg[:, SEG_BENDING] * (1 + 1e-12))
            assert np.all((z[:3] >= 0.5 - 1 - 1e-12) & (z[:3] <= 1.5 - 1 + 1e-12))
    assert outside >= 250
    assert converged >= 150
