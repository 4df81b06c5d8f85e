"""Unit-free IK: a robot and its targets scaled by s solve the same way, for every method.

The kernel works in lengths divided by the robot's length unit, so scaling
by a power of two (exact in binary floating point) must leave every
dimensionless output bitwise unchanged, and any other scale must change
nothing beyond rounding where the iteration is well conditioned. From the
exactly singular straight start the paper's undamped methods amplify
rounding-level differences of the target (see the report's perturbation
table), so there only lm is expected to take the same iterations.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import ccik
from tests.oracles import fk_expm, tip_errors

METHODS = ("jacobian", "dls", "vvl", "lm")


def robot_and_targets(lengths: np.ndarray, count: int, seed: int,
                      ) -> tuple[ccik.Robot, np.ndarray, np.ndarray]:
    """Robot, targets (FK of bending angles U(0, pi/2)) and their (theta, phi)."""
    robot = ccik.Robot(lengths)
    rng = np.random.default_rng(seed)
    n = lengths.size
    theta = rng.uniform(0, np.pi / 2, (count, n))
    phi = rng.uniform(-np.pi, np.pi, (count, n))
    return robot, robot.fk(theta / robot.lengths, phi), np.concatenate([theta, phi], axis=1)


def angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| of angles, modulo 2 pi."""
    return np.asarray(np.abs(np.angle(np.exp(1j * (a - b)))))


lengths_strategy = st.integers(2, 7).flatmap(
    lambda n: st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n).map(np.array))


@settings(max_examples=12, deadline=None, derandomize=True)
@given(base=lengths_strategy, k=st.integers(-10, 10), seed=st.integers(0, 2**16))
def test_power_of_two_scales_are_bitwise_invariant(base: np.ndarray, k: int, seed: int) -> None:
    s = 2.0 ** k
    one, T1, _ = robot_and_targets(base, 8, seed)
    big, Ts, _ = robot_and_targets(base * s, 8, seed)
    np.testing.assert_array_equal(Ts[:, :3, 3], T1[:, :3, 3] * s)
    for method in METHODS:
        a = ccik.solve_batch(one, T1, method)
        b = ccik.solve_batch(big, Ts, method)
        np.testing.assert_array_equal(a.iterations, b.iterations)
        np.testing.assert_array_equal(a.first_hit, b.first_hit)
        np.testing.assert_array_equal(a.success, b.success)
        np.testing.assert_array_equal(a.kappa, b.kappa * s)
        np.testing.assert_array_equal(a.phi, b.phi)
        np.testing.assert_array_equal(a.lengths * s, b.lengths)
        np.testing.assert_array_equal(a.error, b.error)
        np.testing.assert_array_equal(a.position_error * s, b.position_error)
        np.testing.assert_array_equal(a.rotation_error, b.rotation_error)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(base=lengths_strategy, log_s=st.floats(-3.0, 3.0), seed=st.integers(0, 2**16))
def test_any_scale_gives_lm_the_same_iterations_and_angles(base: np.ndarray, log_s: float,
                                                          seed: int) -> None:
    """lm from the straight start (restarts included), any scale in [1e-3, 1e3]."""
    s = 10.0 ** log_s
    one, T1, _ = robot_and_targets(base, 12, seed)
    big, Ts, _ = robot_and_targets(base * s, 12, seed)
    a = ccik.solve_batch(one, T1, "lm")
    b = ccik.solve_batch(big, Ts, "lm")
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_array_equal(a.success, b.success)
    assert a.success.all()
    np.testing.assert_allclose(a.kappa * one.lengths, b.kappa * big.lengths, rtol=0, atol=1e-7)
    assert angle_gap(a.phi, b.phi).max() < 1e-7
    np.testing.assert_allclose(b.position_error / s, a.position_error, rtol=0, atol=1e-14)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("s", [1e-3, 0.04, 1e3])
@pytest.mark.parametrize("base", [np.ones(4), np.array([0.3, 0.25, 0.2]) / 0.25,
                                  np.array([1.0, 0.1, 0.6, 0.35, 0.8])])
def test_every_method_is_scale_invariant_near_a_solution(method: str, s: float,
                                                         base: np.ndarray) -> None:
    """Started 0.05 rad from the solution (well conditioned): the same iterations and
    bending angles at every scale, for the paper's methods too."""
    n = base.size
    one, T1, x1 = robot_and_targets(base, 10, 7)
    big, Ts, _ = robot_and_targets(base * s, 10, 7)
    rng = np.random.default_rng(3)
    theta0 = x1[:, :n] + 0.05 * rng.standard_normal((10, n))
    phi0 = x1[:, n:] + 0.05 * rng.standard_normal((10, n))
    a = ccik.solve_batch(one, T1, method, ccik.SolveOptions(vvl=ccik.VVLOptions(length_ratio=0.9)),
                         kappa0=theta0 / one.lengths, phi0=phi0)
    b = ccik.solve_batch(big, Ts, method, ccik.SolveOptions(vvl=ccik.VVLOptions(length_ratio=0.9)),
                         kappa0=theta0 / big.lengths, phi0=phi0)
    assert a.success.all()
    np.testing.assert_array_equal(a.iterations, b.iterations)
    np.testing.assert_allclose(a.kappa * one.lengths, b.kappa * big.lengths, rtol=0, atol=1e-7)
    np.testing.assert_allclose(a.lengths * s, b.lengths, rtol=1e-7, atol=0)


@pytest.mark.parametrize("s", [1e-3, 1.0, 1e3])
def test_default_tolerances_are_relative_to_the_robot(s: float) -> None:
    """position_tol = tol * total length, rotation_tol = tol; every success verified by
    independent kinematics against them."""
    robot, T, _ = robot_and_targets(np.array([0.3, 0.25, 0.2]) * s, 40, 11)
    batch = ccik.solve_batch(robot, T, "auto", ccik.SolveOptions(tol=1e-8))
    assert batch.position_tol == pytest.approx(1e-8 * 0.75 * s, rel=1e-15)
    assert batch.rotation_tol == 1e-8
    assert batch.success.all()
    assert batch.position_tol is not None
    assert batch.rotation_tol is not None
    for i in range(len(batch)):
        pos, rot = tip_errors(T[i], fk_expm(batch.kappa[i], batch.phi[i], batch.lengths[i]))
        assert pos < batch.position_tol * (1 + 1e-4)  # the oracle is good to ~1e-13 relative
        assert rot < batch.rotation_tol * (1 + 1e-4)


def test_explicit_position_and_rotation_tolerances() -> None:
    robot, T, _ = robot_and_targets(np.array([30.0, 25.0, 20.0]), 30, 12)  # millimetres
    loose = ccik.solve_batch(robot, T, "auto",
                             ccik.SolveOptions(position_tol=1e-3, rotation_tol=1e-4))
    strict = ccik.solve_batch(robot, T, "auto",
                              ccik.SolveOptions(position_tol=1e-9, rotation_tol=1e-10))
    assert loose.position_tol == 1e-3
    assert loose.success.all()
    assert strict.success.all()
    assert np.all(loose.position_error < 1e-3)
    assert np.all(loose.rotation_error < 1e-4)
    assert np.all(strict.position_error < 1e-9)
    assert np.all(strict.rotation_error < 1e-10)
    assert np.all(loose.iterations <= strict.iterations)
    # recorded tolerances scale both bounds: tols=(1e-4,) with tol 1e-8 -> 1e4 times looser
    rec = ccik.solve_batch(robot, T, "auto",
                           ccik.SolveOptions(position_tol=1e-9, rotation_tol=1e-10, tols=(1e-4,)))
    assert rec.tols == (1e-4, 1e-8)
    assert np.all(rec.first_hit[:, 0] <= rec.first_hit[:, 1])


def test_twist_criterion_measures_lengths_in_the_length_unit() -> None:
    """The paper's e_V with lengths in units of the mean segment length: e_V of a
    robot in millimetres equals e_V of the same robot in units of its segments."""
    base = np.array([1.2, 1.0, 0.8])
    mm, Tmm, _ = robot_and_targets(base * 25.0, 20, 5)
    unit, Tu, _ = robot_and_targets(base, 20, 5)
    assert mm.length_unit == pytest.approx(25.0)
    a = ccik.solve_batch(mm, Tmm, "lm", ccik.SolveOptions(criterion="twist", max_iter=3))
    b = ccik.solve_batch(unit, Tu, "lm", ccik.SolveOptions(criterion="twist", max_iter=3))
    np.testing.assert_allclose(a.error, b.error, rtol=1e-9)
