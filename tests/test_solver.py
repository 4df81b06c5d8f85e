"""ccik.Solver: the reusable solver, warm steps, path tracking, redundancy resolution and
several solutions, checked against the batch kernel path, forward kinematics and the
paths' own joint-space motion."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import ccik
from ccik._kernels.solve.collisions import contact_scratch
from ccik._kernels.solve.workspace import carve_contacts, carve_workspace, workspace_size
from ccik.solvers.bending import bending_vectors
from ccik.solvers.options import Task
from ccik.solvers.redundancy import objective
from ccik.solvers.result import Step


def _random_targets(robot: ccik.Robot, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    theta = rng.uniform(0.0, np.pi / 2, (count, n))
    return robot.fk(theta / robot.lengths, rng.uniform(-np.pi, np.pi, (count, n)))


def _fk_errors(robot: ccik.Robot, result: ccik.IKResult | Step,
               target: np.ndarray) -> tuple[float, float]:
    T = robot.fk(np.asarray(result.kappa), np.asarray(result.phi), np.asarray(result.lengths))
    pos = float(np.linalg.norm(T[:3, 3] - target[:3, 3]))
    rot = float(np.linalg.norm(ccik.se3.log(T @ np.linalg.inv(target))[:3]))
    return pos, rot


@pytest.mark.parametrize("method", ["lm", "dls", "vvl", "jacobian"])
def test_solver_solve_is_bitwise_the_batch_kernel(method: str) -> None:
    robot = ccik.Robot([0.3, 0.25, 0.2, 0.15])
    targets = _random_targets(robot, 12, 1)
    solver = ccik.Solver(robot, method)
    batch = ccik.solve_batch(robot, targets, method)
    for i, target in enumerate(targets):
        one = solver.solve(target)
        assert np.array_equal(one.kappa, batch.kappa[i])
        assert np.array_equal(one.phi, batch.phi[i])
        assert np.array_equal(one.lengths, batch.lengths[i])
        assert one.iterations == batch.iterations[i]
        assert one.status == batch.status[i]
        assert one.first_hit == batch[i].first_hit
        assert one.error == batch.error[i]


def test_solver_on_a_limited_tendon_robot_and_a_position_task() -> None:
    robot = ccik.Robot([0.1, 0.1, 0.1], max_bending=np.pi / 2,
                       actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012)))
    targets = _random_targets(robot, 10, 2)[:, :3, 3]
    solver = ccik.Solver(robot, task="position")
    batch = solver.solve_batch(targets)
    for i, point in enumerate(targets):
        one = solver.solve(point)
        assert np.array_equal(one.kappa, batch.kappa[i])
        assert one.actuators is not None
        assert batch.actuators is not None
        assert np.array_equal(one.actuators, batch.actuators[i])
        assert robot.within_limits(one.kappa, one.phi, one.lengths)


def test_step_warm_starts_from_the_previous_answer() -> None:
    robot = ccik.Robot([0.3, 0.25, 0.2])
    a, b = _random_targets(robot, 2, 3)
    solver = ccik.Solver(robot)
    first = solver.solve(a)
    step = solver.step(b)
    reference = ccik.solve(robot, b, kappa0=first.kappa, phi0=first.phi)
    assert np.array_equal(step.kappa, reference.kappa)
    assert step.iterations == reference.iterations
    assert step.success == reference.success
    assert not step.kappa.flags.writeable
    solver.reset()
    assert np.array_equal(solver.step(b).kappa, ccik.solve(robot, b).kappa)


@pytest.mark.parametrize("method", ["vvl", "lm"])
def test_a_solve_after_steps_starts_straight_again(method: str) -> None:
    """A warm step leaves the previous answer's lengths (vvl's virtual ones) in the start;
    the next plain solve must start from the method's straight start, as a batch does."""
    robot = ccik.Robot([1.0, 1.0, 1.0])
    a, b, c = _random_targets(robot, 3, 5)
    solver = ccik.Solver(robot, method)
    solver.solve(a)
    solver.step(b)
    after = solver.solve(c)
    fresh = ccik.solve_batch(robot, c[None], method)
    assert np.array_equal(after.kappa, fresh.kappa[0])
    assert np.array_equal(after.lengths, fresh.lengths[0])
    assert after.iterations == fresh.iterations[0]


def test_a_bad_target_is_explained() -> None:
    solver = ccik.Solver(ccik.Robot([1.0, 1.0]))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ccik.InvalidTransformError, match="rigid"):
        solver.step(bad)
    bad[0, 0] = np.nan
    with pytest.raises(ccik.CcikError):
        solver.solve(bad)
    with pytest.raises(ccik.ShapeError):
        solver.solve(np.eye(3))
    with pytest.raises(ccik.InputTypeError):
        ccik.Solver("robot")  # type: ignore[arg-type]


def test_workspace_size_is_what_the_carving_takes() -> None:
    for method in range(4):
        for n in range(1, 8):
            for free in (False, True):
                for K in (0, 7):
                    size = workspace_size(method, n, free, K)
                    _, used = carve_workspace(method, n, free, K, np.zeros(size))
                    assert used == size


def test_a_scenes_contacts_scratch_follows_the_workspace_and_is_reset() -> None:
    for n in (1, 4):
        for M in (1, 9):
            size = workspace_size(0, n, True, 0)
            total = workspace_size(0, n, True, 0, M)
            buf = np.full(total + 1, 7.0)  # stale values, and one past the end
            con = carve_contacts(M, n, buf, size)
            fresh = contact_scratch(M, n)
            assert sum(a.size for a in con) == total - size  # the contacts' own arrays
            assert sum(a.size for a in fresh) == total - size
            for name in ("seg", "frac", "normal", "active", "q", "known"):
                assert not getattr(con, name).any(), name  # as contact_scratch makes them
            assert buf[-1] == 7.0  # nothing beyond the end


def _smooth_path(robot: ccik.Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray,
                                                                     np.ndarray]:
    """FK of a straight line in (kappa, phi): reachable and continuous by construction."""
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    k0 = rng.uniform(0.5, 1.2, n) / robot.lengths
    p0 = rng.uniform(-np.pi, np.pi, n)
    t = np.linspace(0.0, 1.0, count)[:, None]
    K = k0 + t * rng.uniform(-0.5, 0.5, n) / robot.lengths
    P = p0 + t * rng.uniform(-0.6, 0.6, n)
    return robot.fk(K, P), K, P


@pytest.mark.parametrize(("n", "task"), [(3, "pose"), (4, "pose"), (3, "position")])
def test_tracking_a_smooth_path_stays_on_its_branch(n: int, task: Task) -> None:
    robot = ccik.Robot(np.full(n, 0.2))
    path, K, P = _smooth_path(robot, 300, n)
    solver = ccik.Solver(robot, task=task)
    targets = path if task == "pose" else path[:, :3, 3]
    tracked = solver.track(targets, K[0], P[0])
    assert tracked.success_rate == 1.0
    w = bending_vectors(K, P, robot.lengths)
    joint_step = np.linalg.norm(np.diff(w, axis=0), axis=2).max()
    assert tracked.max_step_change <= 10 * joint_step
    for i in (0, 150, 299):
        pos, _ = _fk_errors(robot, tracked.batch[i], path[i])
        assert pos < 1e-6


def test_tracking_is_a_chain_of_warm_solves_without_restarts() -> None:
    """Each tracked answer is the solve of its target from the previous answer with lm's
    restarts off (patience = max_iter), as the plain function computes it."""
    robot = ccik.Robot([0.3, 0.25, 0.2, 0.2])
    path, K, P = _smooth_path(robot, 40, 21)
    tracked = ccik.Solver(robot).track(path, K[0], P[0])
    assert tracked.warm.all()
    options = ccik.SolveOptions()
    options = options.replace(lm=dataclasses.replace(options.lm, patience=options.max_iter))
    kappa, phi = K[0], P[0]
    for k in range(len(path)):
        one = ccik.solve(robot, path[k], options=options, kappa0=kappa, phi0=phi)
        assert np.array_equal(tracked.batch.kappa[k], one.kappa)
        assert np.array_equal(tracked.batch.phi[k], one.phi)
        assert tracked.batch.iterations[k] == one.iterations
        kappa, phi = one.kappa, one.phi


def test_tracking_recovers_after_a_jump_in_the_path() -> None:
    """A discontinuous path: the warm start may fail at the jump; the fallback still
    solves it, and the steps after it are warm again."""
    robot = ccik.Robot([0.3, 0.25, 0.2])
    a, _, _ = _smooth_path(robot, 50, 11)
    b, _, _ = _smooth_path(robot, 50, 12)
    tracked = ccik.Solver(robot).track(np.concatenate([a, b]))
    assert tracked.success_rate == 1.0
    assert tracked.warm[60:].all()


def test_least_bending_reduces_bending_and_keeps_the_task() -> None:
    robot = ccik.Robot(np.full(5, 0.2))
    targets = _random_targets(robot, 20, 5)
    plain = ccik.solve_batch(robot, targets)
    resolved = ccik.Solver(robot, secondary=ccik.LeastBending()).solve_batch(targets)
    h_plain = (plain.kappa * plain.lengths) ** 2
    h_resolved = (resolved.kappa * resolved.lengths) ** 2
    assert resolved.success.all()
    assert np.all(h_resolved.sum(axis=1) <= h_plain.sum(axis=1) + 1e-12)
    assert h_resolved.sum() < 0.9 * h_plain.sum()
    for i, target in enumerate(targets):
        pos, rot = _fk_errors(robot, resolved[i], target)
        assert resolved.position_tol is not None
        assert resolved.rotation_tol is not None
        assert pos <= resolved.position_tol
        assert rot <= resolved.rotation_tol


def test_nearest_to_moves_towards_the_reference() -> None:
    """Position targets of a 3-segment robot (6 unknowns, 3 equations): the generating
    configuration is a solution at distance 0 from itself as reference, so the resolved
    answer must get closer to it than the plain one."""
    robot = ccik.Robot([0.2, 0.2, 0.2])
    rng = np.random.default_rng(6)
    closer = 0
    for _ in range(10):
        k = rng.uniform(0.5, 1.5, 3) / 0.2
        p = rng.uniform(-np.pi, np.pi, 3)
        point = robot.fk(k, p)[:3, 3]
        plain = ccik.solve(robot, point, task="position")
        solver = ccik.Solver(robot, task="position", secondary=ccik.NearestTo(k, p))
        resolved = solver.solve(point)
        ref = ccik.NearestTo(k, p).reference(robot.lengths)
        h0 = objective(plain.kappa, plain.phi, plain.lengths, ref)
        h1 = objective(resolved.kappa, resolved.phi, resolved.lengths, ref)
        assert resolved.success
        assert h1 <= h0 + 1e-12
        closer += h1 < 0.5 * h0
    assert closer >= 7


def test_solve_all_finds_distinct_verified_solutions_in_order() -> None:
    robot = ccik.Robot([0.3, 0.25, 0.2])
    rng = np.random.default_rng(7)
    theta = rng.uniform(0.2, np.pi / 2, (5, 3))
    phi = rng.uniform(-np.pi, np.pi, (5, 3))
    targets = robot.fk(theta / robot.lengths, phi)
    generators = bending_vectors(theta / robot.lengths, phi, robot.lengths)
    found_generator = 0
    for target, generator in zip(targets, generators, strict=True):
        solutions = ccik.solve_all(robot, target, seeds=48)
        assert len(solutions) >= 1
        w = np.array([bending_vectors(s.kappa, s.phi, s.lengths) for s in solutions])
        for i, solution in enumerate(solutions):
            pos, rot = _fk_errors(robot, solution, target)
            assert pos < 1e-6
            assert rot < 1e-6
            for j in range(i):
                assert np.abs(w[i] - w[j]).max() > 1e-6
        assert np.all(np.diff((w ** 2).sum(axis=(1, 2))) >= 0)  # least bending first
        found_generator += bool((np.abs(w - generator).max(axis=(1, 2)) < 1e-6).any())
    assert found_generator >= 4


def test_secondary_objectives_are_checked() -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0])
    with pytest.raises(ccik.ShapeError):
        ccik.Solver(robot, secondary=ccik.NearestTo([1.0, 2.0], [0.0, 0.0]))
    with pytest.raises(ccik.InputTypeError):
        ccik.Solver(robot, secondary="least")  # type: ignore[arg-type]
    with pytest.raises(ccik.ShapeError):
        ccik.NearestTo([1.0, 2.0], [0.0])


def test_the_largest_step_change_leaves_out_the_jump_from_the_start() -> None:
    # a smooth path tracked from the straight start: the first answer is far from the
    # start, the path's steps are small (issue 26, item 6)
    robot = ccik.Robot(np.full(3, 0.2))
    path, K, P = _smooth_path(robot, 50, 3)
    tracked = ccik.Solver(robot).track(path)
    assert tracked.success_rate == 1.0
    w = bending_vectors(K, P, robot.lengths)
    joint_step = np.linalg.norm(np.diff(w, axis=0), axis=2).max()
    assert tracked.step_change[0] > 10 * joint_step  # the jump from straight
    assert tracked.max_step_change == tracked.step_change[1:].max()
    assert tracked.max_step_change <= 10 * joint_step
    assert ccik.Solver(robot).track(path[:1]).max_step_change == 0.0


def test_a_solver_called_from_a_second_thread_while_solving_refuses() -> None:
    # issue 26, item 11: the second call raises instead of answering the other's target
    import threading
    from dataclasses import dataclass

    inside, proceed = threading.Event(), threading.Event()

    @dataclass(frozen=True)
    class Pausing(ccik.LeastBending):
        def reference(self, lengths: np.ndarray) -> np.ndarray:
            inside.set()  # the first thread is inside a solve
            assert proceed.wait(timeout=600)
            return super().reference(lengths)

    robot = ccik.Robot([1.0, 1.0, 1.0, 1.0])
    solver = ccik.Solver(robot, secondary=Pausing(iterations=1))
    T = robot.fk([0.5, 0.4, 0.3, 0.2], [0.1, 0.2, 0.3, 0.4])
    results: list[ccik.IKResult] = []
    first = threading.Thread(target=lambda: results.append(solver.solve(T)))
    first.start()
    assert inside.wait(timeout=600)
    for call in (lambda: solver.solve(T), lambda: solver.step(T),
                 lambda: solver.solve_batch(T[None]), solver.reset):
        with pytest.raises(ccik.ConcurrentUseError, match="one solver per thread"):
            call()
    proceed.set()
    first.join(timeout=600)
    assert results
    assert results[0].success
    assert solver.step(T).success  # free again once the first call returned


def test_threads_sharing_a_solver_never_get_another_threads_answer() -> None:
    import threading

    robot = ccik.Robot([1.0, 1.0, 1.0])
    solver = ccik.Solver(robot)
    rng = np.random.default_rng(3)
    wrong: list[float] = []
    refused = [0]

    def work(seed: int) -> None:
        local = np.random.default_rng(seed)
        for _ in range(300):
            kappa, phi = local.uniform(0.1, 1.2, 3), local.uniform(-3, 3, 3)
            T = robot.fk(kappa, phi)
            try:
                step = solver.step(T)
            except ccik.ConcurrentUseError:
                refused[0] += 1
                continue
            if step.success:
                tip = robot.fk(step.kappa, step.phi, step.lengths)[:3, 3]
                if np.linalg.norm(tip - T[:3, 3]) > 1e-6:
                    wrong.append(float(np.linalg.norm(tip - T[:3, 3])))

    threads = [threading.Thread(target=work, args=(int(s),)) for s in rng.integers(0, 99, 4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=600)
    assert wrong == []


def test_a_step_with_a_secondary_objective_reports_its_own_answer() -> None:
    # the step's errors are those of the configuration it returns, not of the last
    # trial solve of the null-space search
    robot = ccik.Robot([0.2, 0.2, 0.2])
    solver = ccik.Solver(robot, task="position", secondary=ccik.LeastBending())
    rng = np.random.default_rng(11)
    for _ in range(20):
        point = robot.fk(rng.uniform(0.5, 3.0, 3), rng.uniform(-3, 3, 3))[:3, 3]
        step = solver.step(point)
        reached = robot.fk(step.kappa, step.phi, step.lengths)[:3, 3]
        assert step.position_error == pytest.approx(np.linalg.norm(reached - point),
                                                    rel=1e-3, abs=1e-15)
