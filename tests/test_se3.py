"""ccik.se3 against scipy's expm/logm, series, finite differences and the group laws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.linalg import expm

from ccik import se3
from ccik.errors import InvalidTransformError, NonFiniteError, ShapeError
from tests.oracles import axis_angle, hat, random_rotation

SCALES = [0.0, 1e-12, 1e-8, 1e-4, 0.1, 0.49, 0.51, 1.0, 2.5, np.pi - 1e-3]


def random_twists(rng: np.random.Generator, count: int) -> np.ndarray:
    """Twists whose rotation angles cover the series switch and the range up to pi."""
    xi = rng.normal(size=(count, 6))
    xi[:, :3] /= np.linalg.norm(xi[:, :3], axis=1, keepdims=True)
    xi[:, :3] *= rng.choice(SCALES, size=(count, 1))
    return xi


def test_hat_vee_round_trip_and_layout() -> None:
    xi = np.arange(1.0, 7.0)
    X = se3.hat(xi)
    np.testing.assert_array_equal(X, hat(xi))
    np.testing.assert_array_equal(se3.vee(X), xi)


def test_exp_matches_scipy_expm() -> None:
    rng = np.random.default_rng(0)
    xi = random_twists(rng, 2000)
    T = se3.exp(xi)
    worst = max(np.abs(T[i] - expm(hat(xi[i]))).max() for i in range(len(xi)))
    assert worst < 1e-13


def test_exp_batch_shape() -> None:
    xi = np.zeros((2, 3, 6))
    assert se3.exp(xi).shape == (2, 3, 4, 4)
    np.testing.assert_array_equal(se3.exp(xi)[1, 2], np.eye(4))


def test_log_inverts_exp() -> None:
    rng = np.random.default_rng(1)
    xi = random_twists(rng, 2000)
    np.testing.assert_allclose(se3.log(se3.exp(xi)), xi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("angle", [np.pi, np.pi - 1e-12, np.pi - 1e-9, np.pi - 1e-6, 2.2])
def test_log_near_pi_returns_the_rotation(angle: float) -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        T = np.eye(4)
        T[:3, :3] = axis_angle(axis, angle)
        T[:3, 3] = rng.normal(size=3)
        xi = se3.log(T)
        assert np.all(np.isfinite(xi))
        assert np.linalg.norm(xi[:3]) == pytest.approx(angle, abs=1e-12)
        np.testing.assert_allclose(expm(hat(xi)), T, atol=1e-12)
        if angle < np.pi - 1e-10:  # the axis sign is determined below pi
            np.testing.assert_allclose(xi[:3], angle * axis, atol=1e-9)


def test_log_of_nearly_orthogonal_matrix() -> None:
    rng = np.random.default_rng(3)
    for angle in (np.pi, np.pi - 1e-9, 1.0, 1e-9, 0.0):
        T = np.eye(4)
        T[:3, :3] = axis_angle(rng.normal(size=3), angle) + 1e-12 * rng.normal(size=(3, 3))
        T[:3, 3] = rng.normal(size=3)
        xi = se3.log(T)
        assert np.all(np.isfinite(xi))
        np.testing.assert_allclose(expm(hat(xi)), T, atol=1e-11)


def test_inverse() -> None:
    rng = np.random.default_rng(4)
    T = se3.exp(random_twists(rng, 50))
    np.testing.assert_allclose(se3.inverse(T) @ T, np.broadcast_to(np.eye(4), T.shape), atol=1e-12)


def test_left_jacobian_matches_series() -> None:
    rng = np.random.default_rng(5)
    xi = random_twists(rng, 500)
    D = se3.left_jacobian(xi)
    A = se3.ad(xi)
    for i in range(len(xi)):
        term = np.eye(6)
        total = np.eye(6)
        for k in range(1, 80):
            term = term @ A[i] / (k + 1)
            total = total + term
        np.testing.assert_allclose(D[i], total, atol=1e-13 * max(1.0, np.abs(total).max()))


def test_left_jacobian_is_the_derivative_of_exp() -> None:
    """d/dt exp(xi + t eta) exp(-xi) at t = 0 equals hat(dexp(xi) eta)."""
    rng = np.random.default_rng(6)
    for xi in random_twists(rng, 60):
        eta = rng.normal(size=6)
        h = 1e-6
        E = expm(hat(xi))
        num = (expm(hat(xi + h * eta)) - expm(hat(xi - h * eta))) @ np.linalg.inv(E) / (2 * h)
        np.testing.assert_allclose(num, hat(se3.left_jacobian(xi) @ eta), atol=1e-8)


def test_ad_is_the_lie_bracket() -> None:
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=(2, 6))
    bracket = hat(a) @ hat(b) - hat(b) @ hat(a)
    np.testing.assert_allclose(hat(se3.ad(a) @ b), bracket, atol=1e-14)


finite = st.floats(-3.0, 3.0, allow_nan=False)
twist = arrays(np.float64, (6,), elements=finite)


@settings(max_examples=200, deadline=None)
@given(twist)
def test_exp_of_negative_is_inverse(a: np.ndarray) -> None:
    np.testing.assert_allclose(se3.exp(a) @ se3.exp(-a), np.eye(4), atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(twist, twist)
def test_adjoint_of_product_is_product_of_adjoints(a: np.ndarray, b: np.ndarray) -> None:
    A, B = se3.exp(a), se3.exp(b)
    np.testing.assert_allclose(se3.adjoint(A @ B), se3.adjoint(A) @ se3.adjoint(B), atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(twist, twist)
def test_adjoint_conjugates_twists(a: np.ndarray, b: np.ndarray) -> None:
    T = se3.exp(a)
    np.testing.assert_allclose(hat(se3.adjoint(T) @ b), T @ hat(b) @ np.linalg.inv(T),
                               atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(twist, twist)
def test_adjoint_identities(a: np.ndarray, b: np.ndarray) -> None:
    """Ad_{exp(a)} = exp(ad_a); ad_a a = 0; Ad_T ad_b Ad_T^-1 = ad_{Ad_T b}."""
    T = se3.exp(a)
    np.testing.assert_allclose(se3.adjoint(T), expm(se3.ad(a)), atol=1e-9)
    np.testing.assert_allclose(se3.ad(a) @ a, np.zeros(6), atol=1e-12)
    AdT = se3.adjoint(T)
    np.testing.assert_allclose(AdT @ se3.ad(b) @ np.linalg.inv(AdT), se3.ad(AdT @ b), atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_log_exp_round_trip_random_rotations(seed: int) -> None:
    rng = np.random.default_rng(seed)
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = rng.normal(size=3)
    np.testing.assert_allclose(se3.exp(se3.log(T)), T, atol=1e-12)


def test_bad_inputs_raise_typed_errors() -> None:
    with pytest.raises(ShapeError, match=r"\(\.\.\., 6\)"):
        se3.exp(np.zeros(5))
    with pytest.raises(NonFiniteError, match="finite"):
        se3.exp([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ShapeError, match=r"\(\.\.\., 4, 4\)"):
        se3.log(np.eye(3))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(InvalidTransformError, match="R\\^T R"):
        se3.log(bad)
    flip = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InvalidTransformError, match="det"):
        se3.log(flip)
    row = np.eye(4)
    row[3, 0] = 0.5
    with pytest.raises(InvalidTransformError, match="last row"):
        se3.log(row)
