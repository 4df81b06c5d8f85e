"""The compiled redundancy resolution (ccik._kernels.solve.nullspace) against independent
checks: the task's null space against finite differences of the forward kinematics
(projected with numpy's SVD), the gradient against finite differences of the objective,
the resolved answers against the task's tolerance, the robot's limits and h, and the
reduction against scipy's constrained minimisation from the same start."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import ccik
from ccik._kernels.linalg.row_space import null_space_component
from ccik._kernels.solve.nullspace import curvature, gradient, resolve_scratch, task_rows
from ccik._kernels.solve.tasks import TASK_POINTING, TASK_POSE, TASK_POSITION
from ccik.solvers.options import Task
from ccik.solvers.redundancy import objective

H = 1e-6


def _vee_rate(R_plus: np.ndarray, R_minus: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The spatial angular velocity of a central difference of rotations."""
    W = (R_plus - R_minus) / (2 * H) @ R.T
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


def _fd_task(robot: ccik.Robot, task: int, x: np.ndarray) -> np.ndarray:
    """The task's Jacobian over (kappa, phi) by central differences of ``robot.fk``:
    the tip point's velocity and, for the pose, the spatial angular velocity, for
    pointing the z axis's velocity."""
    n = robot.n_segments
    T = robot.fk(x[:n], x[n:2 * n], x[2 * n:])
    cols = []
    for j in range(2 * n):
        e = np.zeros(3 * n)
        e[j] = H
        Tp = robot.fk((x + e)[:n], (x + e)[n:2 * n], (x + e)[2 * n:])
        Tm = robot.fk((x - e)[:n], (x - e)[n:2 * n], (x - e)[2 * n:])
        rows = [(Tp[:3, 3] - Tm[:3, 3]) / (2 * H)]
        if task == TASK_POSE:
            rows.append(_vee_rate(Tp[:3, :3], Tm[:3, :3], T[:3, :3]))
        elif task == TASK_POINTING:
            rows.append((Tp[:3, 2] - Tm[:3, 2]) / (2 * H))
        cols.append(np.concatenate(rows))
    return np.array(cols).T


@pytest.mark.parametrize(("task", "n", "rank"), [
    (TASK_POSE, 5, 6), (TASK_POSE, 2, 4), (TASK_POSITION, 3, 3), (TASK_POINTING, 4, 5)])
def test_null_space_component_is_the_finite_difference_tasks(task: int, n: int,
                                                             rank: int) -> None:
    robot = ccik.Robot(np.linspace(0.2, 0.3, n))
    engine = ccik.Solver(robot)._engine
    rs = resolve_scratch(engine.settings, n, engine.workspace)
    rng = np.random.default_rng(n + 10 * task)
    for _ in range(3):
        x = np.concatenate([rng.uniform(0.5, 4.0, n), rng.uniform(-np.pi, np.pi, n),
                            robot.lengths])
        g = rng.normal(size=2 * n)
        out = np.empty(2 * n)
        task_rows(x, n, task, rs)
        assert null_space_component(rs.J, 6, 2 * n, g, out, rs.rows) == rank
        J = _fd_task(robot, task, x)
        _, s, Vt = np.linalg.svd(J)
        r = int((s > 1e-6 * s[0]).sum())
        assert r == rank
        N = Vt[r:].T
        np.testing.assert_allclose(out, N @ (N.T @ g), atol=1e-6)
        again = np.empty(2 * n)
        null_space_component(rs.J, 6, 2 * n, out, again, rs.rows)
        np.testing.assert_allclose(again, out, atol=1e-12)


def test_gradient_is_the_finite_difference_of_the_objective() -> None:
    n = 4
    lengths = np.array([0.2, 0.3, 0.25, 0.22])
    rng = np.random.default_rng(3)
    ref = rng.normal(size=(n, 2))
    for x in [np.concatenate([rng.uniform(-3, 3, n), rng.uniform(-7, 7, n), lengths])
              for _ in range(3)]:
        g = np.empty(2 * n)
        gradient(x, n, ref, g)
        fd = np.empty(2 * n)
        for j in range(2 * n):
            e = np.zeros(3 * n)
            e[j] = H
            hp = objective((x + e)[:n], (x + e)[n:2 * n], lengths, ref)
            hm = objective((x - e)[:n], (x - e)[n:2 * n], lengths, ref)
            fd[j] = (hp - hm) / (2 * H)
        np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-8)


def test_curvature_is_the_second_difference_of_the_objective() -> None:
    n = 3
    lengths = np.array([0.2, 0.3, 0.25])
    rng = np.random.default_rng(4)
    for ref in (np.zeros((n, 2)), rng.normal(size=(n, 2))):
        x = np.concatenate([rng.uniform(-3, 3, n), rng.uniform(-7, 7, n), lengths])
        step = rng.normal(size=2 * n)
        t = 1e-4
        e = np.concatenate([step, np.zeros(n)]) * t
        h0 = objective(x[:n], x[n:2 * n], lengths, ref)
        hp = objective((x + e)[:n], (x + e)[n:2 * n], lengths, ref)
        hm = objective((x - e)[:n], (x - e)[n:2 * n], lengths, ref)
        assert curvature(x, n, ref, step) == pytest.approx((hp - 2 * h0 + hm) / t**2,
                                                           rel=1e-5)


def _targets(robot: ccik.Robot, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    theta = rng.uniform(0.0, np.pi / 2, (count, n))
    return robot.fk(theta / robot.lengths, rng.uniform(-np.pi, np.pi, (count, n)))


@pytest.mark.parametrize("task", ["pose", "position", "pointing"])
def test_resolved_answers_keep_the_task_and_never_raise_h(task: Task) -> None:
    robot = ccik.Robot([0.3, 0.25, 0.2, 0.2, 0.15])
    targets = _targets(robot, 12, 4)
    if task == "position":
        targets = targets[:, :3, 3]
    rng = np.random.default_rng(5)
    k_ref, p_ref = rng.uniform(0, 3, 5), rng.uniform(-np.pi, np.pi, 5)
    plain = ccik.solve_batch(robot, targets, task=task)
    for secondary in (ccik.LeastBending(), ccik.NearestTo(k_ref, p_ref)):
        ref = secondary.reference(robot.lengths)
        solver = ccik.Solver(robot, task=task, secondary=secondary)
        batch = solver.solve_batch(targets)
        assert (batch.success == plain.success).all()
        h0 = np.array([objective(plain.kappa[i], plain.phi[i], plain.lengths[i], ref)
                       for i in range(len(targets))])
        h1 = np.array([objective(batch.kappa[i], batch.phi[i], batch.lengths[i], ref)
                       for i in range(len(targets))])
        assert (h1 <= h0).all()
        assert h1.sum() < 0.95 * h0.sum()
        for i, target in enumerate(targets):
            one = solver.solve(target)
            # the single target runs the same kernel on the same answer: the same bits
            np.testing.assert_array_equal(one.kappa, batch.kappa[i])
            np.testing.assert_array_equal(one.phi, batch.phi[i])
            assert one.position_error == batch.position_error[i]
            assert one.success
            assert one.position_tol is not None
            assert one.rotation_tol is not None
            T = robot.fk(one.kappa, one.phi, one.lengths)
            p = target[:3, 3] if task != "position" else target
            assert np.linalg.norm(T[:3, 3] - p) <= one.position_tol
            if task == "pose":
                rot = np.linalg.norm(ccik.se3.log(T @ np.linalg.inv(target))[:3])
                assert rot <= one.rotation_tol
            elif task == "pointing":
                z, zd = T[:3, 2], target[:3, 2]
                angle = np.arctan2(np.linalg.norm(np.cross(z, zd)), z @ zd)
                assert angle <= one.rotation_tol


def test_resolved_answers_stay_within_limits() -> None:
    robot = ccik.Robot([0.2] * 4, max_bending=1.2)
    rng = np.random.default_rng(8)
    theta = rng.uniform(0.0, 1.1, (10, 4))
    targets = robot.fk(theta / robot.lengths, rng.uniform(-np.pi, np.pi, (10, 4)))[:, :3, 3]
    solver = ccik.Solver(robot, task="position", secondary=ccik.NearestTo(
        np.full(4, 5.9), np.zeros(4)))
    batch = solver.solve_batch(targets)
    assert batch.success.all()
    assert robot.within_limits(batch.kappa, batch.phi, batch.lengths).all()


def test_reduction_is_close_to_scipys_constrained_minimum() -> None:
    """Position targets of a 3-segment robot: SLSQP minimises h subject to the tip
    position from the plain answer; the kernel gets most of the same reduction."""
    robot = ccik.Robot([0.2, 0.2, 0.2])
    points = _targets(robot, 6, 9)[:, :3, 3]
    solver = ccik.Solver(robot, task="position", secondary=ccik.LeastBending(iterations=200))
    zero = np.zeros((3, 2))
    lengths = robot.lengths

    def h(x: np.ndarray) -> float:
        return objective(x[:3], x[3:], lengths, zero)

    got = best = start = 0.0
    for point in points:
        plain = ccik.solve(robot, point, task="position")
        x0 = np.concatenate([plain.kappa, plain.phi])
        tip = {"type": "eq", "fun": lambda x, p=point: robot.fk(x[:3], x[3:], lengths)[:3, 3] - p}
        ref = minimize(h, x0, method="SLSQP", constraints=[tip],
                       options={"ftol": 1e-12, "maxiter": 500})
        resolved = solver.solve(point)
        start += h(x0)
        best += min(ref.fun, h(x0))
        got += objective(resolved.kappa, resolved.phi, resolved.lengths, zero)
    assert got <= start
    assert start - got >= 0.8 * (start - best)
