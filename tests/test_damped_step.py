"""The damped step of DLS and lm (``ccik._kernels.linalg.damped``) against NumPy's least squares.

``dy = A^T (A A^T + lambda^2 I)^-1 V`` is the minimiser of ``|A dy - V|^2 +
lambda^2 |dy|^2``, which ``np.linalg.lstsq`` of the stacked ``[A; lambda I]`` computes
by an SVD (an independent method). The normal equations are used only where their bound
holds; a QR route otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest

from ccik._kernels.linalg.damped import damped_step


def reference(A: np.ndarray, V: np.ndarray, damping: float) -> np.ndarray:
    m = A.shape[1]
    stacked = np.vstack([A, damping * np.eye(m)])
    solution: np.ndarray = np.linalg.lstsq(stacked, np.concatenate([V, np.zeros(m)]),
                                           rcond=None)[0]
    return solution


def kernel(A: np.ndarray, V: np.ndarray, damping: float) -> tuple[np.ndarray, bool]:
    m = A.shape[1]
    dy = np.empty(m)
    normal = damped_step(A, m, V, damping, np.empty((6, m)), np.empty((6, 6)), np.empty(6),
                         np.empty((6, 12)), np.empty((6, 6)), np.empty(6), np.empty(12),
                         np.empty(6), dy)
    return dy, bool(normal)


@pytest.mark.parametrize("m", [6, 8, 14, 21])
@pytest.mark.parametrize("damping", [1.0, 1e-2, 1e-6])
def test_matches_least_squares_where_the_normal_equations_are_certified(
        m: int, damping: float) -> None:
    rng = np.random.default_rng(m)
    eps = np.finfo(float).eps
    for _ in range(20):
        A = rng.standard_normal((6, m))
        V = rng.standard_normal(6)
        dy, normal = kernel(A, V, damping)
        trace = float((A * A).sum())
        assert normal == ((m + 20) * eps * (trace + 6 * damping**2) <= damping**2 / 2)
        want = reference(A, V, damping)
        assert np.abs(dy - want).max() <= 1e-11 * max(1.0, np.abs(want).max())


@pytest.mark.parametrize("m", [6, 8, 14])
def test_falls_back_to_a_stable_qr_when_the_bound_fails(m: int) -> None:
    """Rank-deficient A, tiny damping: ``A A^T + lambda^2 I`` has condition ~1e18 (its
    Cholesky factorisation breaks down or loses everything); the QR route keeps the
    accuracy of a backward-stable least-squares solve."""
    rng = np.random.default_rng(10 + m)
    damping = 1e-9
    for _ in range(20):
        A = rng.standard_normal((6, m))
        A[5] = A[0] + A[1]  # rank 5
        # V in the range of A: the damped step is the minimum-norm solution, well posed
        V = A @ rng.standard_normal(m)
        dy, normal = kernel(A, V, damping)
        assert not normal
        want = np.linalg.pinv(A, rcond=1e-12) @ V
        assert np.abs(dy - want).max() <= 1e-10 * np.abs(want).max()
        # any V (a residual outside the range makes the step itself ill-conditioned,
        # ~|A| |r| / lambda^2): backward stable, the damped normal equations hold to
        # rounding of the stacked problem [A; lambda I]
        V = rng.standard_normal(6)
        dy, normal = kernel(A, V, damping)
        residual = A.T @ (A @ dy - V) + damping**2 * dy
        norm_a = np.linalg.norm(A, 2)
        scale = norm_a * (norm_a * np.linalg.norm(dy) + np.linalg.norm(V))
        assert np.linalg.norm(residual) <= 1e-13 * scale


def test_bound_decides_by_the_jacobian_norm_and_damping() -> None:
    """Certified exactly when (m + 20) eps (|A|_F^2 + 6 lambda^2) <= lambda^2 / 2."""
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 8))
    V = rng.standard_normal(6)
    trace = float((A * A).sum())
    eps = np.finfo(float).eps
    edge = np.sqrt(2 * 28 * eps * trace / (1 - 12 * 28 * eps))  # lambda at the bound
    assert kernel(A, V, edge * 1.01)[1]
    assert not kernel(A, V, edge * 0.99)[1]
