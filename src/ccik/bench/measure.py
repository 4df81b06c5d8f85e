"""Measurements of ``ccik bench``: each returns plain numbers, printed by the CLI.

Times are wall-clock, best of a few repeats (the machines are shared and
noisy; the minimum is the least disturbed run). "Per core" figures are
measured on one thread.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

import ccik
from ccik.bench import numpy_baseline
from ccik.study.sampling import joint_space_samples, targets_from_joints

T = TypeVar("T")

THETA_RANGE = (0.0, np.pi / 2)
PAPER = ccik.SolveOptions.paper()
"""The options of the kernel-against-NumPy comparison (the baseline's conventions)."""


def best_of(repeats: int, run: Callable[[], T]) -> tuple[float, T]:
    """The smallest wall time of ``repeats`` (>= 1) calls of ``run``, and its last result."""
    start = time.perf_counter()
    result = run()
    best = time.perf_counter() - start
    for _ in range(repeats - 1):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result
PHI_RANGE = (-np.pi, np.pi)


def study_targets(n: int, count: int, seed: int) -> tuple[ccik.Robot, np.ndarray]:
    """Seeded targets of the study's default protocol (unit lengths, theta ~ U(0, pi/2))."""
    robot = ccik.Robot(np.ones(n))
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(n,)))
    theta, phi = joint_space_samples(rng, count, n, THETA_RANGE, PHI_RANGE)
    return robot, targets_from_joints(robot, theta, phi)


@dataclass(frozen=True)
class KernelTiming:
    """Compiled kernel on one thread: total time and iterations of a batch."""

    us_per_iteration: float
    iterations: int
    success_rate: float


def time_kernel(robot: ccik.Robot, targets: np.ndarray, method: str, *, threads: int = 1,
                repeats: int = 3) -> KernelTiming:
    """Best-of-``repeats`` wall time of ``solve_batch`` per iteration, on ``threads`` threads,
    with the paper's criterion (as the NumPy baseline)."""
    ccik.solve_batch(robot, targets[:2], method, PAPER, threads=threads)  # compile / load
    best, batch = best_of(repeats, lambda: ccik.solve_batch(robot, targets, method, PAPER,
                                                            threads=threads))
    iters = int(batch.iterations.sum())
    return KernelTiming(best / max(iters, 1) * 1e6 * threads, iters, batch.success_rate)


@dataclass(frozen=True)
class BaselineTiming:
    """The NumPy baseline on the first targets of the same batch."""

    us_per_iteration: float
    iterations: int
    same_iterations: int
    """Targets on which the baseline took exactly as many iterations as the kernel."""
    targets: int


def time_baseline(robot: ccik.Robot, targets: np.ndarray, method: str,
                  repeats: int = 3) -> BaselineTiming:
    """Best-of-``repeats`` wall time per iteration of :mod:`ccik.bench.numpy_baseline`."""
    kernel = ccik.solve_batch(robot, targets, method, PAPER)
    best, iters = best_of(repeats, lambda: [numpy_baseline.solve(robot.lengths, t, method,
                                                                 PAPER)[0] for t in targets])
    total = sum(iters)
    same = sum(int(i == k) for i, k in zip(iters, kernel.iterations, strict=True))
    return BaselineTiming(best / max(total, 1) * 1e6, total, same, len(targets))


@dataclass(frozen=True)
class ThreadScaling:
    """Wall time of one batch on 1 and on 2 threads."""

    targets: int
    seconds_1: float
    seconds_2: float

    @property
    def speedup(self) -> float:
        return self.seconds_1 / self.seconds_2


def thread_scaling(robot: ccik.Robot, targets: np.ndarray, method: str,
                   repeats: int = 3) -> ThreadScaling:
    """Best-of-``repeats`` wall time of one ``solve_batch`` on 1 and 2 threads."""
    def timed(threads: int) -> float:
        ccik.solve_batch(robot, targets[:4], method, threads=threads)
        best, _ = best_of(repeats, lambda: ccik.solve_batch(robot, targets, method,
                                                            threads=threads))
        return best

    return ThreadScaling(len(targets), timed(1), timed(2))


@dataclass(frozen=True)
class MemoryUse:
    """Peak memory of one ``solve_batch``, traced by tracemalloc (NumPy allocations)."""

    targets: int
    peak_bytes: int
    peak_bytes_with_history: int

    @property
    def bytes_per_target(self) -> float:
        return self.peak_bytes / self.targets


def memory_use(robot: ccik.Robot, targets: np.ndarray, method: str) -> MemoryUse:
    """Peak traced memory of a batch without and with history (the O(N) and
    O(N * max_iter) cases); kernel workspaces are per target and freed."""
    peaks = []
    for history in (False, True):
        tracemalloc.start()
        ccik.solve_batch(robot, targets, method, history=history)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    return MemoryUse(len(targets), peaks[0], peaks[1])


@dataclass(frozen=True)
class SingleSolve:
    """``ccik.solve`` of one typical converging target, Python overhead included."""

    method: str
    n_segments: int
    iterations: int
    microseconds: float


def single_solve(robot: ccik.Robot, targets: np.ndarray, method: str,
                 repeats: int = 200) -> SingleSolve:
    """Time ``solve`` on the converging target with the median iteration count."""
    batch = ccik.solve_batch(robot, targets, method)
    ok = np.flatnonzero(batch.success)
    if ok.size == 0:
        raise RuntimeError(f"no target of the batch converged with {method!r}")
    order = ok[np.argsort(batch.iterations[ok], kind="stable")]
    i = int(order[len(order) // 2])
    target = targets[i]
    ccik.solve(robot, target, method)

    def many() -> None:
        for _ in range(repeats):
            ccik.solve(robot, target, method)

    best, _ = best_of(5, many)
    return SingleSolve(method, robot.n_segments, int(batch.iterations[i]),
                       best / repeats * 1e6)


@dataclass(frozen=True)
class ColdStart:
    """Fresh processes with an empty numba cache, then with the cache filled."""

    compile_seconds: float
    """First process: import, first solve and first batch (compiles both kernels)."""
    warm_seconds: float
    """Second process: import ccik plus the first solve, loading the cache."""
    announced: bool
    """Whether the first process printed that it was compiling."""


_PROBE = """
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import ccik
from ccik import paper_case
r = ccik.solve(paper_case.robot(), paper_case.target())
t1 = time.perf_counter()
if sys.argv[1] == "cold":
    ccik.solve_batch(paper_case.robot(), np.stack([paper_case.target()] * 4))
print(json.dumps({"seconds": time.perf_counter() - t0, "first_solve": t1 - t0}))
"""


def cold_start() -> ColdStart:
    """Run two fresh interpreters sharing a new, empty NUMBA_CACHE_DIR."""
    with tempfile.TemporaryDirectory(prefix="ccik-cold-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        runs = []
        for mode in ("cold", "warm"):
            proc = subprocess.run([sys.executable, "-c", _PROBE, mode], env=env,
                                  capture_output=True, text=True, check=True)
            runs.append((json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr))
    announced = "compiling" in runs[0][1]
    return ColdStart(runs[0][0]["seconds"], runs[1][0]["first_solve"], announced)
