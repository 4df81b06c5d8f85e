"""lm on robots with limits: verified success, answers within limits, cost per iteration.

For n = 2..7 segments of 0.1 m, targets are FK of configurations drawn uniformly within
the limits (bending angles in [0, pi/2] cut to the limits, extensible lengths uniform in
their ranges, seed 0). Robots: bending limited to pi/2; extensible (0.05-0.15 m) with
that bending limit; tendons (radius 10 mm, displacement +-12 mm) with that bending
limit. A success is verified by FK (position within 1e-8 x total length, rotation
within 1e-8 rad). The cost per iteration is compared, on the same targets, with the
same robot without limits (inextensible, unlimited; best of 30, one thread, timed in
turns): for the extensible robot the ratio includes its 3n unknowns per step, and a
second row compares it with a robot of the same 3n unknowns whose limits never bind.

    python benchmarks/limits.py [--targets 2000] [--repeats 30]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import ccik
from ccik.study.sampling import configurations_within


def robots(n: int) -> dict[str, tuple[ccik.Robot, ccik.Robot]]:
    """Each limited robot with its reference: the same robot without limits
    (inextensible, unlimited), and for the extensible robot also one with the same 3n
    unknowns whose limits never bind (lengths 0.01-100 x L, no bending limit)."""
    L = np.full(n, 0.1)
    free = ccik.Robot(L)
    extensible = ccik.Robot(L, max_bending=np.pi / 2, length_limits=[0.05, 0.15])
    return {
        "bending <= pi/2": (ccik.Robot(L, max_bending=np.pi / 2), free),
        "extensible 0.05-0.15 m": (extensible, free),
        "extensible, vs 3n unknowns": (extensible, ccik.Robot(L, length_limits=[0.001, 10.0])),
        "tendons +-12 mm": (ccik.Robot(L, max_bending=np.pi / 2,
                                       actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012))),
                            free),
    }


def per_iteration(robots: tuple[ccik.Robot, ...], targets: np.ndarray,
                  repeats: int) -> tuple[list[float], ccik.BatchResult]:
    """Best time per iteration [us] of each robot on the targets, timed in turns (one
    thread), and the first robot's batch."""
    batches = [ccik.solve_batch(r, targets, threads=1) for r in robots]
    best = [np.inf] * len(robots)
    for _ in range(repeats):
        for k, robot in enumerate(robots):
            t = time.perf_counter()
            ccik.solve_batch(robot, targets, threads=1)
            best[k] = min(best[k], time.perf_counter() - t)
    return ([b / max(int(batch.iterations.sum()), 1) * 1e6
             for b, batch in zip(best, batches, strict=True)], batches[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=30,
                        help="timings per robot, the best counts (the machine is noisy)")
    args = parser.parse_args()
    print("| robot | n | targets | verified success <= 500 [%] | answers within limits | "
          "median its | us/it limited | us/it unlimited | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    ratios: dict[str, list[float]] = {}
    for n in range(2, 8):
        for name, (robot, plain) in robots(n).items():
            rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n,)))
            theta, phi, ell = configurations_within(rng, args.targets, robot, (0.0, np.pi / 2),
                                                    (-np.pi, np.pi))
            targets = robot.fk(theta / ell, phi, ell)
            (us, us_plain), batch = per_iteration((robot, plain), targets, args.repeats)
            T = robot.fk(batch.kappa, batch.phi, batch.lengths)
            pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
            rot = np.array([np.linalg.norm(ccik.se3.log(a @ np.linalg.inv(b))[:3])
                            for a, b in zip(targets, T, strict=True)])
            verified = batch.success & (pos < 1e-8 * robot.total_length) & (rot < 1e-8)
            inside = robot.within_limits(batch.kappa, batch.phi, batch.lengths)
            ratios.setdefault(name, []).append(us / us_plain)
            print(f"| {name} | {n} | {len(targets)} | {100 * verified.mean():.2f} | "
                  f"{inside.sum()} of {inside.size} | {np.median(batch.iterations):.0f} | "
                  f"{us:.2f} | {us_plain:.2f} | {us / us_plain:.2f} |", flush=True)
    for name, values in ratios.items():
        print(f"cost per iteration, {name}: geometric mean "
              f"{np.exp(np.mean(np.log(values))):.2f}, max {max(values):.2f}")


if __name__ == "__main__":
    main()
