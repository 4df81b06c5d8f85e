"""ccik's lm method (beyond the paper) and the auto default."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import kstest

import ccik
from ccik._kernels.solve.counter_rng import uniform
from tests.oracles import fk_expm, jacobian_fd, tip_errors
from tests.solver_oracles import error_twist


def targets(n: int, count: int, seed: int,
            theta_max: float = np.pi / 2) -> tuple[ccik.Robot, np.ndarray]:
    robot = ccik.Robot(np.ones(n))
    rng = np.random.default_rng(seed)
    return robot, robot.fk(rng.uniform(0, theta_max, (count, n)),
                           rng.uniform(-np.pi, np.pi, (count, n)))


def test_auto_is_lm_and_the_default() -> None:
    assert ccik.get_method("auto").name == "lm"
    robot, T = targets(3, 1, 0)
    assert ccik.solve(robot, T[0]).method == "lm"
    assert ccik.solve_batch(robot, T).method == "lm"


@pytest.mark.parametrize("start", ["random", "straight"])
def test_one_step_matches_numpy(start: str) -> None:
    """x + J^T (J J^T + lambda I)^-1 V with lambda = 0.1 e^2 / 2 + 1e-12, full step,
    on a finite-difference Jacobian, then |kappa l| clamped to the bending limit."""
    rng = np.random.default_rng(1)
    for n in (2, 3, 5):
        robot, T = targets(n, 3, n)
        for target in T:
            kappa0 = rng.uniform(-2, 2, n) if start == "random" else np.zeros(n)
            phi0 = rng.uniform(-np.pi, np.pi, n) if start == "random" else np.zeros(n)
            one = ccik.SolveOptions.paper(max_iter=1, tol=1e-300, lm=ccik.LMOptions(patience=0))
            res = ccik.solve(robot, target, "lm", one, kappa0=kappa0, phi0=phi0)
            V = error_twist(target, kappa0, phi0, robot.lengths)
            J = jacobian_fd(kappa0, phi0, robot.lengths)
            lam = 0.1 * 0.5 * float(V @ V) + 1e-12
            dy = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), V)
            want = np.concatenate([kappa0, phi0]) + dy
            limit = 2 * np.pi / robot.lengths
            want[:n] = np.clip(want[:n], -limit, limit)
            np.testing.assert_allclose(np.concatenate([res.kappa, res.phi]), want,
                                       rtol=0, atol=1e-6 * max(1.0, np.abs(dy).max()))


def test_bending_stays_within_the_limit() -> None:
    robot, T = targets(4, 40, 2, theta_max=np.pi)
    batch = ccik.solve_batch(robot, T, "lm",
                             ccik.SolveOptions(lm=ccik.LMOptions(bending_limit=1.5)), history=True)
    assert batch.history is not None
    bend = np.abs(batch.history.kappa * batch.history.lengths)
    assert np.nanmax(bend) <= 1.5 + 1e-12
    assert not batch.coiled.any()


def test_restarts_are_seeded_and_deterministic() -> None:
    robot, T = targets(2, 60, 3, theta_max=np.pi)
    a = ccik.solve_batch(robot, T, "lm", ccik.SolveOptions(lm=ccik.LMOptions(seed=7)))
    b = ccik.solve_batch(robot, T[::-1], "lm", ccik.SolveOptions(lm=ccik.LMOptions(seed=7)))
    np.testing.assert_array_equal(a.kappa, b.kappa[::-1])
    c = ccik.solve_batch(robot, T, "lm", ccik.SolveOptions(lm=ccik.LMOptions(seed=8)))
    restarted = a.iterations > 15  # those runs went through at least one restart
    assert restarted.any()
    assert not np.array_equal(a.iterations[restarted], c.iterations[restarted])
    no_restarts = ccik.solve_batch(robot, T, "lm",
                                   ccik.SolveOptions(lm=ccik.LMOptions(patience=0, seed=7)))
    assert no_restarts.success_rate <= a.success_rate


def test_restart_configuration_range() -> None:
    robot, T = targets(3, 1, 4)
    options = ccik.SolveOptions(max_iter=3, tol=1e-300,
                                lm=ccik.LMOptions(patience=1, restart_range=0.25, floor=1e3))
    res = ccik.solve(robot, T[0], "lm", options, kappa0=[5.0, -5.0, 5.0],
                     phi0=[0.0, 0.0, 0.0], history=True)
    assert res.history is not None
    bend = np.abs(res.history.kappa * res.history.lengths)
    assert np.all(bend[2:] <= 0.25 + 1e-12)  # restarted from |theta| <= 0.25 (tiny steps)


def test_counter_rng_is_uniform_and_deterministic() -> None:
    draws = np.array([uniform(42, k) for k in range(20_000)])
    assert np.all((draws >= 0.0) & (draws < 1.0))
    assert kstest(draws, "uniform").pvalue > 1e-3
    assert uniform(42, 5) == uniform(42, 5)
    assert uniform(42, 5) != uniform(43, 5)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
def test_lm_solves_reachable_targets(n: int) -> None:
    """Fresh seeded targets (not the study's): essentially every one is solved, and
    every reported solution reproduces its target with the lengths at L."""
    robot, T = targets(n, 300, 1000 + n)
    batch = ccik.solve_batch(robot, T, "lm", ccik.SolveOptions(tol=1e-8))
    assert batch.success_rate >= 0.99
    for i in np.flatnonzero(batch.success)[:25]:
        pos, rot = tip_errors(T[i], fk_expm(batch.kappa[i], batch.phi[i], batch.lengths[i]))
        assert pos < 1e-8 * n
        assert rot < 1e-8
    nominal = np.broadcast_to(robot.lengths, batch.lengths.shape)
    np.testing.assert_array_equal(batch.lengths, nominal)


@pytest.mark.parametrize(("options", "pattern"), [
    ({"seed": -1}, "lm.seed must be >= 0"),
    ({"seed": 2**53}, r"lm.seed must be < 2\*\*53"),
    ({"patience": -2}, "lm.patience must be >= 0"),
    ({"bending_limit": 0.0}, "lm.bending_limit must be in"),
    ({"scale": -1.0}, "lm.scale must be in"),
    ({"floor": -1.0}, "lm.floor must be in"),
    ({"scale": 0.0, "floor": 0.0}, "cannot both be 0"),
    ({"restart_range": 0.0}, "lm.restart_range must be in"),
    ({"seed": 1.5}, "lm.seed must be an integer"),
])
def test_bad_lm_options(options: dict[str, object], pattern: str) -> None:
    with pytest.raises(ccik.CcikError, match=pattern):
        ccik.LMOptions(**options)  # type: ignore[arg-type]


def test_unknown_method_message_names_the_alias() -> None:
    robot, T = targets(3, 1, 6)
    with pytest.raises(ccik.UnknownMethodError, match=r"auto \(= lm\)"):
        ccik.solve(robot, T[0], "newton")
