"""Tendon and bellows lengths against independent computations.

The oracle integrates the path of each tendon numerically: points at radius r and
angle sigma in the disk frames along every arc (from ``Robot.frames`` of partial
segments), summed as a polyline. It shares nothing with the closed form but the
definition of the robot, so it checks the formula, its sign convention (phi = 0 bends
toward +x and shortens the tendon at sigma = 0) and the torsion-free routing.
"""

import numpy as np
import pytest

import ccik
from ccik.actuators.routing import BoundRouting


def _routing(robot: ccik.Robot) -> BoundRouting:
    assert robot.routing is not None
    return robot.routing


def _tendon_length_by_integration(robot_lengths, kappa, phi, radius, sigma, upto,
                                  steps=4000):
    """Length of a fibre at (radius[s], sigma) through segments 0..upto, by a polyline."""
    total = 0.0
    T = np.eye(4)
    for s in range(upto + 1):
        seg = ccik.Robot([robot_lengths[s]])
        t = np.linspace(0.0, 1.0, steps + 1)[1:, None] * robot_lengths[s]
        frames = seg.fk(np.full((steps, 1), kappa[s]), np.full((steps, 1), phi[s]), t)
        local = np.array([radius[s] * np.cos(sigma), radius[s] * np.sin(sigma), 0.0, 1.0])
        pts = np.vstack([(T @ local)[:3], (T @ frames @ local)[:, :3]])
        total += np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
        T = T @ seg.fk([kappa[s]], [phi[s]])
    return total


def test_tendon_lengths_match_path_integration_and_sign_convention():
    L = np.array([0.1, 0.12, 0.08])
    radius = np.array([0.01, 0.008, 0.006])
    robot = ccik.Robot(L, actuators=ccik.Tendons(radius, offsets=[0.0, 0.4, -1.0]))
    kappa = np.array([6.0, -4.0, 9.0])
    phi = np.array([0.3, 2.0, -1.2])
    lengths = robot.actuator_lengths(kappa, phi)
    sigma = _routing(robot).angles
    for i in range(3):
        for j in range(3):
            oracle = _tendon_length_by_integration(L, kappa, phi, radius, sigma[i, j], i)
            assert lengths[i, j] == pytest.approx(oracle, rel=0, abs=2e-8)
    # phi = 0 bends toward +x: the tendon at sigma = 0 shortens
    one = ccik.Robot([0.1], actuators=ccik.Tendons(0.01, count=4))
    t = one.actuator_lengths([5.0], [0.0])[0]
    assert t[0] < 0.1 < t[2]
    assert t[1] == pytest.approx(0.1, abs=1e-15)


def _formula(L, kappa, phi, ell, radius, offsets, count, cumulative):
    """The issue's formula, term by term, in plain Python."""
    n = len(L)
    out = np.zeros((n, count))
    for i in range(n):
        for j in range(count):
            sigma = offsets[i] + 2 * np.pi * j / count
            segs = range(i + 1) if cumulative else [i]
            out[i, j] = sum(ell[s] * (1 - kappa[s] * radius[s] * np.cos(sigma - phi[s]))
                            for s in segs)
    return out


@pytest.mark.parametrize("kind", [ccik.Tendons, ccik.Bellows])
def test_actuator_lengths_match_the_formula_and_round_trip(kind):
    rng = np.random.default_rng(2)
    n, count = 4, 5
    L = rng.uniform(0.05, 0.2, n)
    radius, offsets = rng.uniform(0.005, 0.02, n), rng.uniform(-3, 3, n)
    robot = ccik.Robot(L, length_limits=np.stack([0.5 * L, 2 * L], axis=1),
                       actuators=kind(radius, offsets=offsets, count=count))
    for _ in range(20):
        ell = rng.uniform(0.5, 2.0, n) * L
        kappa = rng.uniform(-1.5, 1.5, n) / ell
        phi = rng.uniform(-np.pi, np.pi, n)
        got = robot.actuator_lengths(kappa, phi, ell)
        want = _formula(L, kappa, phi, ell, radius, offsets, count, kind is ccik.Tendons)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        k2, p2, l2 = robot.configuration_from_actuators(got)
        # the same arcs: (kappa, phi) or (-kappa, phi + pi)
        np.testing.assert_allclose(l2, ell, rtol=0, atol=1e-10)
        np.testing.assert_allclose(k2 * np.cos(p2), kappa * np.cos(phi), rtol=0, atol=1e-9)
        np.testing.assert_allclose(k2 * np.sin(p2), kappa * np.sin(phi), rtol=0, atol=1e-9)


def test_inconsistent_actuator_lengths_give_the_least_squares_configuration():
    robot = ccik.Robot([0.1, 0.1], actuators=ccik.Tendons(0.01, count=6))
    t = robot.actuator_lengths([4.0, 2.0], [0.5, -0.5])
    noisy = t + np.random.default_rng(0).normal(0, 1e-5, t.shape)
    k, p, ell = robot.configuration_from_actuators(noisy)
    fitted = robot.actuator_lengths(k, p, ell)
    # residual orthogonal to small changes of the configuration: no nearby fit is better
    base = np.sum((fitted - noisy) ** 2)
    for d in np.eye(4) * 1e-4:
        nearby = robot.actuator_lengths(k + d[:2], p + d[2:], ell)
        assert np.sum((nearby - noisy) ** 2) >= base - 1e-18


def test_ik_results_carry_actuator_lengths_within_their_limits():
    robot = ccik.Robot.from_file("examples/robots/tendon-3section.toml")
    target = robot.fk(np.array([5.0, 8.0, 3.0]), np.array([0.3, -1.0, 2.0]))
    res = ccik.solve(robot, target)
    assert res.success
    assert res.actuators is not None
    np.testing.assert_allclose(res.actuators, robot.actuator_lengths(res.kappa, res.phi),
                               rtol=0, atol=1e-15)
    disp = res.actuators - _routing(robot).nominal[:, None]
    assert (np.abs(disp) <= 0.08).all()
