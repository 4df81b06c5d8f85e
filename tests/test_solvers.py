"""The paper's three IK methods: steps against NumPy, convergence rates, results."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import ccik
from ccik import paper_case, se3
from ccik._kernels.drivers.kinematics_batch import frames_batch, jacobian_batch
from tests.oracles import fk_expm, tip_errors
from tests.solver_oracles import reference_step

PAPER_METHODS = ("jacobian", "dls", "vvl")
METHODS = (*PAPER_METHODS, "lm")


def random_targets(robot: ccik.Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    theta = rng.uniform(0, np.pi / 2, (count, n))
    phi = rng.uniform(-np.pi, np.pi, (count, n))
    kappa = theta / robot.lengths
    return robot.fk(kappa, phi), np.concatenate([kappa, phi], axis=1)


def one_step(robot: ccik.Robot, target: np.ndarray, method: str, x0: np.ndarray,
             beta: float = 0.5) -> np.ndarray:
    n = robot.n_segments
    ratio = float(x0[2 * n] / robot.lengths[0])
    options = ccik.SolveOptions.paper(beta=beta, max_iter=1, tol=1e-300,
                                      vvl=ccik.VVLOptions(length_ratio=ratio))
    res = ccik.solve(robot, target, method, options, kappa0=x0[:n], phi0=x0[n:2 * n],
                     history=True)
    assert res.iterations == 1
    assert res.history is not None
    h = res.history  # the iterate (a vvl answer takes the robot's lengths back)
    return np.concatenate([h.kappa[1], h.phi[1], h.lengths[1]])


def start(n: int, kind: str, rng: np.random.Generator, method: str) -> np.ndarray:
    ratio = 0.4 if method == "vvl" else 1.0
    if kind == "straight":
        return np.concatenate([np.zeros(n), np.zeros(n), np.full(n, ratio)])
    if kind == "straight, random planes":
        return np.concatenate([np.zeros(n), rng.uniform(-np.pi, np.pi, n), np.full(n, ratio)])
    return np.concatenate([rng.uniform(-1.5, 1.5, n), rng.uniform(-np.pi, np.pi, n),
                           np.full(n, ratio)])


@pytest.mark.parametrize("method", PAPER_METHODS)
@pytest.mark.parametrize("kind", ["random", "straight", "straight, random planes"])
def test_step_matches_pinv_of_finite_difference_jacobian(method: str, kind: str) -> None:
    rng = np.random.default_rng(zlib.crc32(f'{method}/{kind}'.encode()))
    for n in (2, 3, 4, 7):
        robot = ccik.Robot(np.ones(n))
        targets, _ = random_targets(robot, 3, seed=n)
        for target in targets:
            x0 = start(n, kind, rng, method)
            got = one_step(robot, target, method, x0)
            rcond = 1e-15 if kind == "random" else 1e-7  # see reference_step
            want = reference_step(method, target, x0, robot.lengths, 0.5, 0.01, rcond=rcond)
            scale = max(1.0, np.abs(want - x0).max())
            # differences are good to ~1e-9; a pseudo-inverse amplifies that by cond(J)
            s = np.linalg.svd(robot.jacobian(x0[:n], x0[n:2 * n], x0[2 * n:]), compute_uv=False)
            cond = s[0] / s[s > 1e-7 * s[0]].min()
            np.testing.assert_allclose(got, want, rtol=0, atol=(1e-7 + 1e-8 * cond) * scale)


@pytest.mark.parametrize("method", ["jacobian", "vvl"])
@pytest.mark.parametrize("curvature", [1e-6, 1e-4])
def test_step_keeps_numpy_pinv_semantics_near_singular(method: str, curvature: float) -> None:
    """Nearly straight starts: tiny singular values, huge steps, same as np.linalg.pinv.

    The reference uses np.linalg.pinv on ccik's analytic Jacobian (itself checked
    against finite differences), because differences cannot resolve singular
    values of 1e-12; agreement is expected to the conditioning limit.
    """
    rng = np.random.default_rng(int(curvature * 1e7))
    for n in (3, 5, 7):
        robot = ccik.Robot(np.ones(n))
        targets, _ = random_targets(robot, 4, seed=10 + n)
        for target in targets:
            x0 = start(n, "random", rng, method)
            x0[:n] = curvature * rng.choice([-1.0, 1.0], n)
            J = robot.jacobian(x0[:n], x0[n:2 * n], x0[2 * n:], wrt_lengths=True)
            A = J if method == "vvl" else J[:, :2 * n]
            M = A
            if method == "vvl":
                M = np.vstack([A, np.hstack([np.zeros((n, 2 * n)), np.eye(n)])])
            s = np.linalg.svd(M, compute_uv=False)
            cond = s[0] / s[s > 1e-15 * s[0]].min()
            got = one_step(robot, target, method, x0)
            want = reference_step(method, target, x0, robot.lengths, 0.5, 0.01, J=J)
            scale = np.abs(want - x0).max()
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * cond * scale + 1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
def test_reported_success_reproduces_the_target(method: str, n: int) -> None:
    """Default (tip) criterion: every success is within its stated position and rotation
    tolerances by independent kinematics (scipy expm), lengths back at L."""
    robot = ccik.Robot(np.ones(n))
    targets, _ = random_targets(robot, 60, seed=100 + n)
    batch = ccik.solve_batch(robot, targets, method, ccik.SolveOptions(tol=1e-8))
    assert batch.success.any()
    assert batch.criterion == "tip"
    assert batch.position_tol == 1e-8 * n
    assert batch.rotation_tol == 1e-8
    for i in np.flatnonzero(batch.success):
        res = batch[i]
        assert res.position_tol is not None
        assert res.rotation_tol is not None
        assert res.position_error < res.position_tol
        assert res.rotation_error < res.rotation_tol
        # the oracle's kinematics (expm) are good to about 1e-13
        pos, rot = tip_errors(targets[i], fk_expm(res.kappa, res.phi, res.lengths))
        np.testing.assert_allclose([res.position_error, res.rotation_error], [pos, rot],
                                   rtol=0, atol=1e-12 * n)
        np.testing.assert_allclose(res.lengths, robot.lengths, rtol=0, atol=1e-8 * n)
        assert res.status is ccik.Status.CONVERGED
    failed = ~batch.success
    assert np.all(batch.status[failed] != ccik.Status.CONVERGED)


@pytest.mark.parametrize("method", METHODS)
def test_twist_criterion_is_the_papers(method: str) -> None:
    """criterion="twist": success is e_V < tol (by scipy's logm) and max |l - L| < tol."""
    robot = ccik.Robot(np.ones(4))
    targets, _ = random_targets(robot, 60, seed=104)
    batch = ccik.solve_batch(robot, targets, method, ccik.SolveOptions.paper(tol=1e-8))
    assert batch.success.any()
    assert batch.position_tol is None
    for i in np.flatnonzero(batch.success):
        res = batch[i]
        T = fk_expm(res.kappa, res.phi, res.lengths)
        assert ccik.pose_error(targets[i], T) < 1e-8
        assert res.error < 1e-8
        assert res.length_error < 1e-8


def near_solution_errors(method: str, beta: float, n: int = 4, seed: int = 0,
                         offset: float = 3e-3) -> np.ndarray:
    robot = ccik.Robot(np.ones(n))
    targets, x_star = random_targets(robot, 1, seed)
    rng = np.random.default_rng(seed)
    kappa0 = x_star[0, :n] + offset * rng.normal(size=n)
    phi0 = x_star[0, n:] + offset * rng.normal(size=n)
    options = ccik.SolveOptions.paper(beta=beta, max_iter=60, tol=1e-14,
                                      vvl=ccik.VVLOptions(length_ratio=1.0 - offset))
    res = ccik.solve(robot, targets[0], method, options, kappa0=kappa0, phi0=phi0,
                     history=True)
    assert res.history is not None
    return res.history.error


@pytest.mark.parametrize("method", ["jacobian", "vvl"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_full_steps_converge_quadratically(method: str, seed: int) -> None:
    trace = near_solution_errors(method, beta=1.0, seed=seed)
    e = trace[trace > 1e-13]  # above the rounding floor
    assert len(e) >= 3
    ratios = e[1:] / e[:-1] ** 2
    assert np.all(ratios < 50.0), ratios
    assert np.nanmin(trace) < 1e-13
    assert len(e) <= 6


def test_dls_full_steps_converge_linearly_at_the_damping_rate() -> None:
    """DLS is not quadratic: near a solution it contracts by about
    lambda^2 / (sigma_min^2 + lambda^2) per step (sigma of J at the solution)."""
    n, seed = 4, 0
    robot = ccik.Robot(np.ones(n))
    _, x_star = random_targets(robot, 1, seed)
    s = np.linalg.svd(robot.jacobian(x_star[0, :n], x_star[0, n:]), compute_uv=False)
    bound = 0.01**2 / (s[-1] ** 2 + 0.01**2)
    e = near_solution_errors("dls", beta=1.0, seed=seed)
    e = e[e > 1e-13]
    ratios = e[1:] / e[:-1]
    assert np.all(ratios[2:] < 1.5 * bound)
    assert np.any(e[1:] / e[:-1] ** 2 > 50.0)  # not quadratic


@pytest.mark.parametrize("method", PAPER_METHODS)
@pytest.mark.parametrize("beta", [0.5, 0.25])
def test_damped_steps_converge_linearly_at_one_minus_beta(method: str, beta: float) -> None:
    e = near_solution_errors(method, beta=beta)
    e = e[e > 1e-12]
    ratios = e[1:] / e[:-1]
    np.testing.assert_allclose(ratios[3:], 1.0 - beta, atol=0.03)


def test_first_hits_are_ordered_and_consistent() -> None:
    robot = paper_case.robot()
    res = ccik.solve(robot, paper_case.target(), "jacobian",
                     ccik.SolveOptions.paper(tols=(1e-4, 1e-6), tol=1e-8), history=True)
    assert res.success
    assert list(res.first_hit) == [1e-4, 1e-6, 1e-8]
    hits = [res.first_hit[t] for t in (1e-4, 1e-6, 1e-8)]
    assert all(h is not None for h in hits)
    assert hits == sorted(hits)  # type: ignore[type-var]
    assert hits[-1] == res.iterations
    assert res.history is not None
    for tol, hit in res.first_hit.items():
        assert hit is not None
        assert res.history.error[hit] < tol
        assert np.all(res.history.error[:hit] >= tol)
    assert res.pose_first_hit == res.first_hit  # lengths never vary


def test_vvl_pose_hit_precedes_length_restoration() -> None:
    """VVL can match the pose before its virtual lengths are back at L."""
    robot = ccik.Robot(np.ones(5))
    targets, _ = random_targets(robot, 200, seed=7)
    batch = ccik.solve_batch(robot, targets, "vvl", ccik.SolveOptions(tols=(1e-4, 1e-8)))
    ok = batch.first_hit[:, 1] >= 0
    assert np.all(batch.pose_first_hit[ok, 1] <= batch.first_hit[ok, 1])
    assert np.all(batch.pose_first_hit[:, 0][batch.first_hit[:, 0] >= 0] >= 0)


def test_non_convergence_is_a_result() -> None:
    robot = paper_case.robot()
    res = ccik.solve(robot, paper_case.target(), "jacobian", ccik.SolveOptions.paper(),
                     kappa0=paper_case.KAPPA / 2, phi0=paper_case.PHI + np.pi)
    assert res.status is ccik.Status.MAX_ITERATIONS
    assert not res.success
    assert res.iterations == 500
    assert res.coiled
    assert res.max_bending > 2 * np.pi
    assert res.first_hit == {1e-8: None}


def test_max_iter_zero_evaluates_the_start() -> None:
    robot = ccik.Robot([1.0, 1.0])
    T = robot.fk([0.5, 0.2], [0.1, 0.3])
    res = ccik.solve(robot, T, "vvl",
                     ccik.SolveOptions(max_iter=0, vvl=ccik.VVLOptions(length_ratio=1.0)),
                     kappa0=[0.5, 0.2], phi0=[0.1, 0.3])
    assert res.iterations == 0
    assert res.success
    assert res.first_hit[1e-8] == 0


def test_results_are_frozen() -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0])
    res = ccik.solve(robot, robot.fk([0.3, 0.2, 0.1], [0, 1, 2]), "jacobian")
    with pytest.raises(AttributeError):
        res.error = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        res.kappa[0] = 1.0
    with pytest.raises(TypeError):
        res.first_hit[1e-8] = 3  # type: ignore[index]


@pytest.mark.parametrize("method", ["jacobian", "vvl"])
@pytest.mark.parametrize("n", [2, 3, 4, 7])
def test_steps_along_failing_runs_match_numpy_pinv(method: str, n: int) -> None:
    """Replays recorded runs, including diverged states with huge curvatures where
    the singular values sit near NumPy's cutoff (and, for VVL, J_a's rank decision
    differs from A's): step k -> k + 1 against np.linalg.pinv on the analytic
    Jacobian (J, or J_a for VVL), to the conditioning limit. Once a segment has
    coiled 1e14 times no independent forward kinematics is meaningful (sin of
    1e14 rad is known to 0.01 rad), so V_D comes from ccik's own kinematics:
    this test is about the linear algebra of the step."""
    robot = ccik.Robot(np.ones(n))
    targets, _ = random_targets(robot, 24, seed=500 + n)
    batch = ccik.solve_batch(robot, targets, method, history=True)
    assert batch.history is not None
    hist = batch.history
    checked = diverged = 0
    for i in range(len(batch)):
        for k in range(0, int(batch.iterations[i]), 23):
            x = np.concatenate([hist.kappa[i, k], hist.phi[i, k], hist.lengths[i, k]])
            x_next = np.concatenate([hist.kappa[i, k + 1], hist.phi[i, k + 1],
                                     hist.lengths[i, k + 1]])
            J = np.empty((1, 6, 3 * n))  # the kernel: virtual lengths may turn <= 0
            jacobian_batch(x[None].copy(), n, 3 * n, J, 0, 1, 1)
            frames = np.empty((1, n, 4, 4))
            frames_batch(x[None].copy(), n, frames, 0, 1, 1)
            V = se3.log(targets[i] @ se3.inverse(frames[0, -1]))
            M = J[0, :, :2 * n]
            if method == "vvl":
                M = np.vstack([J[0], np.hstack([np.zeros((n, 2 * n)), np.eye(n)])])
            s = np.linalg.svd(M, compute_uv=False)
            cond = s[0] / s[s > 1e-15 * s[0]].min()
            want = reference_step(method, targets[i], x, robot.lengths, 0.5, 0.01, J=J[0], V=V)
            scale = np.abs(want - x).max()
            # rounding scales with cond(J_a) and with the size of the state (|kappa| ~ 1e8)
            atol = 1e-12 * cond * scale + 1e-9 * max(scale, 1.0) + 1e-13 * np.abs(x).max()
            np.testing.assert_allclose(x_next, want, rtol=0, atol=atol)
            checked += 1
            diverged += int(np.abs(x[:n] * x[2 * n:]).max() > 100.0)
    assert checked > 30
    if n > 2:
        assert diverged > 5  # the test reaches the hard states
