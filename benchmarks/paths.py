"""ccik.Solver on paths: per-call latency, tracking continuity, least bending.

Latency is wall time per call on one thread, Python overhead included, as a control
loop sees it (p50 / p99 / max over the 1,000 calls of a pass, after one warm-up call;
the median over 5 passes, with the passes' range, as the machine's load varies),
side by side with the plain function on the same calls:

- a warm-started tracking step (``Solver.step``) of a 3-segment robot (lengths 0.3,
  0.25, 0.2 m) along the documented path: FK of a straight line in joint space from
  kappa = (2, 1.5, 1) 1/m, phi = (0, 2, -1) rad to kappa + (1, -1, 0.5), phi +
  (0.5, 0.3, -0.4), in 1,000 targets (21 cm of tip travel); baseline ``ccik.solve``
  warm-started from the previous answer;
- ``Solver.solve`` of cold typical 4-segment targets (0.1 m segments, bending angles
  U(0, pi/2), planes U(-pi, pi), seed 0, 1,000 targets); baseline ``ccik.solve``;
- ``Solver.track`` of that path, per step (its total over 1,000).

Tracking: for n = 3..7 pose and n = 2..7 position paths (FK of random straight joint
lines, 1,000 targets, seeds 0..4), success, restarts and the largest per-step change of a
bending vector against the path's own largest per-step joint change; and the largest
jump of ``solve_batch`` on the same path (independent straight starts).

Least bending: the study's n = 5 targets (unit lengths, theta ~ U(0, pi/2), 1,000),
the mean sum of squared bending angles of the plain lm answers and with
``secondary=ccik.LeastBending()``.

    python benchmarks/paths.py
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial

import numpy as np

import ccik
from ccik.bench.measure import study_targets
from ccik.solvers.bending import bending_vectors
from ccik.solvers.options import Task

PASSES = 5


def percentiles(times: np.ndarray) -> np.ndarray:
    """``[p50, p99, max]`` [us] of wall times [s]."""
    return np.percentile(times * 1e6, [50, 99, 100])


def timed(calls: list[Callable[[], object]], before: Callable[[], object] | None = None
          ) -> np.ndarray:
    """Wall time of each call (``PASSES`` passes over them, ``before`` ahead of each pass,
    after one warm-up call of the first): shape (PASSES, calls)."""
    calls[0]()
    out = np.empty((PASSES, len(calls)))
    for p in range(PASSES):
        if before is not None:
            before()
        for k, call in enumerate(calls):
            start = time.perf_counter()
            call()
            out[p, k] = time.perf_counter() - start
    return out


def documented_path(robot: ccik.Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    K = np.array([2.0, 1.5, 1.0]) + t * np.array([1.0, -1.0, 0.5])
    P = np.array([0.0, 2.0, -1.0]) + t * np.array([0.5, 0.3, -0.4])
    return robot.fk(K, P), K, P


def latency() -> None:
    print(f"Per call, median over {PASSES} passes of 1,000 calls (the passes' range in "
          f"brackets):\n")
    print("| call | p50 [us] | p99 [us] | max [us] | baseline p50 / p99 [us] | p50 ratio |")
    print("| --- | --- | --- | --- | --- | --- |")
    robot = ccik.Robot([0.3, 0.25, 0.2])
    path, K, P = documented_path(robot)
    solver = ccik.Solver(robot)

    def rewind() -> None:
        solver.solve(path[0], K[0], P[0])

    steps = timed([partial(solver.step, T) for T in path], rewind)
    previous = [ccik.solve(robot, path[0], kappa0=K[0], phi0=P[0])]

    def plain_step(T: np.ndarray) -> None:
        previous[0] = ccik.solve(robot, T, kappa0=previous[0].kappa, phi0=previous[0].phi)

    def plain_rewind() -> None:
        previous[0] = ccik.solve(robot, path[0], kappa0=K[0], phi0=P[0])

    plain = timed([partial(plain_step, T) for T in path], plain_rewind)
    _row("Solver.step, 3 segments, documented path", steps, plain)
    four = ccik.Robot(np.full(4, 0.1))
    rng = np.random.default_rng(0)
    targets = four.fk(rng.uniform(0, np.pi / 2, (1000, 4)) / 0.1,
                      rng.uniform(-np.pi, np.pi, (1000, 4)))
    cold = ccik.Solver(four)
    solves = timed([partial(cold.solve, T) for T in targets])
    plain_cold = timed([partial(ccik.solve, four, T) for T in targets])
    _row("Solver.solve, 4 segments, cold typical targets", solves, plain_cold)
    kernel = min(_batch_time(four, targets) for _ in range(5))
    print(f"\n(the kernel alone, solve_batch on one thread: {kernel * 1e6:.1f} us per "
          f"4-segment target, best of 5)")
    totals = []
    for _ in range(PASSES):
        start = time.perf_counter()
        tracked = solver.track(path, K[0], P[0])
        totals.append(time.perf_counter() - start)
    print(f"Solver.track of the documented path: {np.median(totals) / len(path) * 1e6:.1f} us "
          f"per step (mean of {len(path)}, median of {PASSES} passes), "
          f"{tracked.success_rate:.1%} solved")


def _row(name: str, times: np.ndarray, baseline: np.ndarray) -> None:
    per_pass = np.array([percentiles(t) for t in times])  # (PASSES, 3)
    base = np.median([percentiles(t) for t in baseline], axis=0)
    mid = np.median(per_pass, axis=0)
    cells = " | ".join(f"{m:.1f} [{lo:.1f}-{hi:.1f}]" for m, lo, hi in
                       zip(mid, per_pass.min(axis=0), per_pass.max(axis=0), strict=True))
    print(f"| {name} | {cells} | {base[0]:.1f} / {base[1]:.1f} | "
          f"{base[0] / mid[0]:.1f}x faster |")


def _batch_time(robot: ccik.Robot, targets: np.ndarray) -> float:
    start = time.perf_counter()
    ccik.solve_batch(robot, targets, threads=1)
    return (time.perf_counter() - start) / len(targets)


def random_path(robot: ccik.Robot, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    k0 = rng.uniform(0.2, np.pi / 2, n) / robot.lengths
    p0 = rng.uniform(-np.pi, np.pi, n)
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    K = k0 + t * rng.uniform(-0.5, 0.5, n) / robot.lengths
    P = p0 + t * rng.uniform(-1.0, 1.0, n)
    return robot.fk(K, P), K, P


def tracking() -> None:
    print("\n| task | n | paths x targets | solved [%] | restarts | largest step change / "
          "path's largest joint step | solve_batch's largest jump [rad] |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    cases: tuple[tuple[Task, range], ...] = (("pose", range(3, 8)), ("position", range(2, 8)))
    for task, sizes in cases:
        for n in sizes:
            robot = ccik.Robot(np.full(n, 0.2))
            solver = ccik.Solver(robot, task=task)
            solved = restarts = 0
            ratio = jump = 0.0
            for seed in range(5):
                path, K, P = random_path(robot, seed)
                targets = path if task == "pose" else path[:, :3, 3]
                tracked = solver.track(targets, K[0], P[0])
                solved += int(tracked.batch.success.sum())
                restarts += tracked.restarts
                w = bending_vectors(K, P, robot.lengths)
                joint = np.linalg.norm(np.diff(w, axis=0), axis=2).max()
                ratio = max(ratio, tracked.max_step_change / joint)
                batch = solver.solve_batch(targets)
                wb = bending_vectors(batch.kappa, batch.phi, batch.lengths)
                jump = max(jump, float(np.linalg.norm(np.diff(wb, axis=0), axis=2).max()))
            print(f"| {task} | {n} | 5 x 1000 | {solved / 50:.2f} | {restarts} | "
                  f"{ratio:.2f} | {jump:.2f} |")


def least_bending() -> None:
    robot, targets = study_targets(5, 1000, 0)
    plain = ccik.solve_batch(robot, targets)
    start = time.perf_counter()
    resolved = ccik.Solver(robot, secondary=ccik.LeastBending()).solve_batch(targets)
    took = time.perf_counter() - start
    both = plain.success & resolved.success
    h0 = ((plain.kappa * plain.lengths) ** 2).sum(axis=1)[both]
    h1 = ((resolved.kappa * resolved.lengths) ** 2).sum(axis=1)[both]
    print(f"\nLeast bending, the study's n = 5 targets (1,000): solved {plain.success.mean():.1%}"
          f" plain, {resolved.success.mean():.1%} resolved; mean sum of squared bending "
          f"angles {h0.mean():.3f} -> {h1.mean():.3f} rad^2 ({1 - h1.mean() / h0.mean():.1%} "
          f"less; lower for {(h1 < h0 - 1e-12).mean():.1%} of the targets, never higher: "
          f"{bool((h1 <= h0 + 1e-12).all())}); {took / len(targets) * 1e3:.2f} ms per target")


def main() -> None:
    latency()
    tracking()
    least_bending()


if __name__ == "__main__":
    main()
