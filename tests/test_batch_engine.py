"""solve and solve_batch run one kernel: results are bitwise independent of batching."""

from __future__ import annotations

import os

import numpy as np
import pytest

import ccik
from ccik import _threads
from ccik._kernels.drivers.kinematics_batch import frames_batch

FIELDS = ("kappa", "phi", "lengths", "status", "iterations", "error", "length_error",
          "first_hit", "pose_first_hit", "max_bending", "position_error", "rotation_error")


def targets_for(n: int, count: int, seed: int) -> tuple[ccik.Robot, np.ndarray]:
    robot = ccik.Robot(np.ones(n))
    rng = np.random.default_rng(seed)
    return robot, robot.fk(rng.uniform(0, np.pi / 2, (count, n)),
                           rng.uniform(-np.pi, np.pi, (count, n)))


def assert_bitwise_equal(a: ccik.BatchResult, ia: int, b: ccik.BatchResult, ib: int) -> None:
    for field in FIELDS:
        x, y = getattr(a, field)[ia], getattr(b, field)[ib]
        assert np.array_equal(x, y), (field, x, y)
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes(), field


@pytest.mark.parametrize("method", ["jacobian", "dls", "vvl", "lm"])
@pytest.mark.parametrize("n", [2, 3, 5, 7])
def test_result_independent_of_batch_size_position_and_threads(method: str, n: int) -> None:
    robot, targets = targets_for(n, 97, seed=n)
    full = ccik.solve_batch(robot, targets, method, ccik.SolveOptions(tols=(1e-4, 1e-6)))
    one_thread = ccik.solve_batch(robot, targets, method, ccik.SolveOptions(tols=(1e-4, 1e-6)),
                                  threads=1)
    two_threads = ccik.solve_batch(robot, targets, method,
                                   ccik.SolveOptions(tols=(1e-4, 1e-6)), threads=2)
    rng = np.random.default_rng(0)
    order = rng.permutation(len(targets))
    shuffled = ccik.solve_batch(robot, targets[order], method, ccik.SolveOptions(tols=(1e-4, 1e-6)))
    chunk = ccik.solve_batch(robot, targets[40:45], method, ccik.SolveOptions(tols=(1e-4, 1e-6)))
    for i in range(len(targets)):
        assert_bitwise_equal(full, i, one_thread, i)
        assert_bitwise_equal(full, i, two_threads, i)
        assert_bitwise_equal(full, order[i], shuffled, i)
    for j in range(5):
        assert_bitwise_equal(full, 40 + j, chunk, j)
    for i in (0, 13, 96):
        single = ccik.solve(robot, targets[i], method, ccik.SolveOptions(tols=(1e-4, 1e-6)))
        got = full[i]
        for field in ("kappa", "phi", "lengths"):
            assert getattr(single, field).tobytes() == getattr(got, field).tobytes()
        assert single.error == got.error
        assert single.iterations == got.iterations
        assert single.first_hit == got.first_hit
        assert single.status is got.status


def test_history_does_not_change_the_result() -> None:
    robot, targets = targets_for(4, 20, seed=1)
    plain = ccik.solve_batch(robot, targets, "vvl",
                             ccik.SolveOptions(canonical=False, best_iterate=False))
    traced = ccik.solve_batch(robot, targets, "vvl",
                              ccik.SolveOptions(canonical=False, best_iterate=False), history=True)
    assert traced.history is not None
    for i in range(20):
        assert_bitwise_equal(plain, i, traced, i)
        k = int(traced.iterations[i])
        np.testing.assert_array_equal(traced.history.kappa[i, k], traced.kappa[i])
        np.testing.assert_array_equal(traced.history.phi[i, k], traced.phi[i])
        np.testing.assert_array_equal(traced.lengths[i], robot.lengths)  # the robot's back
        assert np.all(np.isnan(traced.history.error[i, k + 1:]))


def test_per_target_starts() -> None:
    robot, targets = targets_for(3, 6, seed=2)
    rng = np.random.default_rng(3)
    kappa0 = rng.uniform(-1, 1, (6, 3))
    batch = ccik.solve_batch(robot, targets, "jacobian", kappa0=kappa0)
    for i in range(6):
        single = ccik.solve(robot, targets[i], "jacobian", kappa0=kappa0[i])
        assert single.kappa.tobytes() == batch.kappa[i].tobytes()


def test_single_calls_never_touch_the_pool() -> None:
    robot, targets = targets_for(4, 40, seed=5)
    solver = ccik.Solver(robot)
    before = _threads.pool_tasks()
    ccik.solve(robot, targets[0])
    solver.solve(targets[1])
    solver.step(targets[2])
    robot.fk(np.zeros(4), np.zeros(4))
    robot.jacobian(np.zeros(4), np.zeros(4))
    ccik.solve_batch(robot, targets[:1])
    ccik.solve_batch(robot, targets[:_threads.SOLVES_SERIAL_BELOW - 1])
    ccik.solve_batch(robot, targets, threads=1)
    assert _threads.pool_tasks() == before
    ccik.solve_batch(robot, targets, threads=2)
    assert _threads.pool_tasks() == before + 1  # the calling thread and one worker
    assert _threads.pool_starts() == 1


@pytest.mark.parametrize("threads", [1, 2, 3, 8])
def test_kinematics_batches_independent_of_chunking(threads: int) -> None:
    n = 3
    robot = ccik.Robot(np.ones(n))
    rng = np.random.default_rng(7)
    count = _threads.SERIAL_BELOW + 37  # above the threshold: chunked over the pool
    kappa, phi = rng.uniform(0, 1.5, (count, n)), rng.uniform(-np.pi, np.pi, (count, n))
    frames = robot.frames(kappa, phi)
    jac = robot.jacobian(kappa, phi, wrt_lengths=True)
    for i in (0, 1, count // 2, count - 1):  # one at a time: on the calling thread
        assert robot.frames(kappa[i], phi[i]).tobytes() == frames[i].tobytes()
        assert robot.jacobian(kappa[i], phi[i], wrt_lengths=True).tobytes() == jac[i].tobytes()
    out = np.empty((count, n, 4, 4))
    x = np.ascontiguousarray(np.concatenate([kappa, phi, np.ones((count, n))], axis=1))
    _threads.run_batch(frames_batch, (x, n, out), count, threads, "fk", round_robin=True)
    assert out.tobytes() == frames.tobytes()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="POSIX fork")
def test_a_forked_child_gets_a_pool_of_its_own() -> None:
    robot, targets = targets_for(3, 12, seed=9)
    want = ccik.solve_batch(robot, targets, threads=2)  # the parent's pool exists
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            got = ccik.solve_batch(robot, targets, threads=2)
            ok = got.kappa.tobytes() == want.kappa.tobytes()
            os.write(write, b"1" if ok else b"0")
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as answer:
        assert answer.read() == b"1"  # no hang waiting for the parent's workers
    os.waitpid(pid, 0)


def test_engines_of_one_problem_share_its_preparation_not_its_buffers() -> None:
    """ccik.solve builds an engine per call from one cached preparation per (robot,
    method, options): interleaved solvers give bitwise the answers of fresh ones, and
    other options or another robot are prepared afresh."""
    robot, targets = targets_for(5, 6, seed=3)
    first, second = ccik.Solver(robot), ccik.Solver(robot)
    assert first._engine.settings is second._engine.settings
    answers = []
    for k in range(3):
        answers.append(first.solve(targets[2 * k]))
        second.step(targets[2 * k + 1])
    fresh = ccik.solve_batch(ccik.Robot(np.ones(5)), targets[::2])
    for k in range(3):
        a, b = answers[k], fresh[k]
        assert a.status == b.status
        assert a.iterations == b.iterations
        assert a.kappa.tobytes() == b.kappa.tobytes()
    capped = ccik.solve(robot, targets[0], options=ccik.SolveOptions(max_iter=2))
    assert capped.iterations <= 2
    assert not capped.success
    longer = ccik.Robot(np.full(5, 2.0))
    assert ccik.Solver(longer)._engine.settings is not first._engine.settings
    assert ccik.solve(longer, longer.fk(np.full(5, 0.2), np.zeros(5))).success
