"""Task types: lm's verified success on position and pointing targets, n = 1..7, and
the closest answer to unreachable points.

Reachable targets are FK of bending angles U(0, pi/2) and planes U(-pi, pi) on robots
of n x 0.1 m (seed per n); a success is verified by FK: position within 1e-8 x the
total length and (pointing) the tip's z axis within 1e-8 rad of the target direction.
Unreachable points for a one-segment robot (inside its bowl, beyond its reach, behind
its base; 1,000 points uniform in a 0.3 m cube): the returned distance against the
minimum over a dense sample of the tip curve (40,001 angles, refined by scipy).

    python benchmarks/tasks.py [--targets 10000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.optimize import minimize_scalar

import ccik
from ccik.solvers.options import Task


def reachable(robot: ccik.Robot, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = robot.n_segments
    kappa = rng.uniform(0.0, np.pi / 2, (count, n)) / robot.lengths
    return robot.fk(kappa, rng.uniform(-np.pi, np.pi, (count, n)))


def verified(robot: ccik.Robot, batch: ccik.BatchResult, targets: np.ndarray,
             task: str) -> np.ndarray:
    T = robot.fk(batch.kappa, batch.phi, batch.lengths)
    ok = batch.success & (np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
                          < 1e-8 * robot.total_length)
    if task == "pointing":
        cross = np.linalg.norm(np.cross(T[:, :3, 2], targets[:, :3, 2]), axis=1)
        dot = (T[:, :3, 2] * targets[:, :3, 2]).sum(axis=1)
        ok &= np.arctan2(cross, dot) < 1e-8
    result: np.ndarray = ok
    return result


def curve_distance(L: float, point: np.ndarray) -> float:
    rho, z = np.hypot(point[0], point[1]), point[2]
    ts = np.linspace(-2 * np.pi, 2 * np.pi, 40001)
    safe = np.where(np.abs(ts) < 1e-9, 1e-9, ts)
    d = np.hypot(rho - L / safe * (1 - np.cos(safe)), z - L / safe * np.sin(safe))
    i = int(np.argmin(d))

    def dist(t: float) -> float:
        t = t if abs(t) > 1e-9 else 1e-9
        return float(np.hypot(rho - L / t * (1 - np.cos(t)), z - L / t * np.sin(t)))

    refined = minimize_scalar(dist, bounds=(ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]),
                              method="bounded", options={"xatol": 1e-14}).fun
    return float(min(d[i], refined))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10000)
    args = parser.parse_args()
    print("| task | n = 1..7: verified success within 500 iterations [%] / median its |")
    print("| --- | --- |")
    tasks: tuple[Task, ...] = ("position", "pointing")
    for task in tasks:
        cells = []
        for n in range(1, 8):
            robot = ccik.Robot(np.full(n, 0.1))
            targets = reachable(robot, args.targets, seed=n)
            batch = ccik.solve_batch(robot, targets, task=task)
            ok = verified(robot, batch, targets, task)
            cells.append(f"{100 * ok.mean():.2f} / {np.median(batch.iterations):.0f}")
        print(f"| {task} | {' ; '.join(cells)} |", flush=True)
    L = 0.1
    robot = ccik.Robot([L])
    points = np.random.default_rng(0).uniform(-0.15, 0.15, (1000, 3))
    t = time.perf_counter()
    batch = ccik.solve_batch(robot, points, task="position")
    elapsed = time.perf_counter() - t
    truth = np.array([curve_distance(L, p) for p in points])
    gap = (batch.position_error - truth) / L
    print(f"unreachable points (one 0.1 m segment, {len(points)} in a 0.3 m cube): "
          f"{int((~batch.success).sum())} not reached; returned distance - true minimum, "
          f"relative to L: max {gap.max():.2e}, min {gap.min():.2e}; "
          f"within 1e-6: {int((np.abs(gap) <= 1e-6).sum())} of {len(points)} "
          f"({elapsed:.2f} s)")


if __name__ == "__main__":
    main()
