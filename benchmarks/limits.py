"""lm on robots with limits: verified success, answers within limits, cost per iteration.

For n = 2..7 segments of 0.1 m, targets are FK of configurations drawn uniformly within
the limits (bending angles in [0, pi/2] cut to the limits, extensible lengths uniform in
their ranges, seed 0). Robots: bending limited to pi/2; extensible (0.05-0.15 m) with
that bending limit; tendons (radius 10 mm, displacement +-12 mm) with that bending
limit. A success is verified by FK (position within 1e-8 x total length, rotation
within 1e-8 rad). The cost per iteration is compared, on the same targets, with the
same robot without limits (inextensible, unlimited; best of 3, one thread, side by side):
for the extensible robot the ratio includes its 3n unknowns per step.

    python benchmarks/limits.py [--targets 2000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import ccik
from ccik.study.sampling import configurations_within


def robots(n: int) -> dict[str, tuple[ccik.Robot, ccik.Robot]]:
    L = np.full(n, 0.1)
    free = ccik.Robot(L)
    return {
        "bending <= pi/2": (ccik.Robot(L, max_bending=np.pi / 2), free),
        "extensible 0.05-0.15 m": (ccik.Robot(L, max_bending=np.pi / 2,
                                              length_limits=[0.05, 0.15]), free),
        "tendons +-12 mm": (ccik.Robot(L, max_bending=np.pi / 2,
                                       actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012))),
                            free),
    }


def per_iteration(robot: ccik.Robot, targets: np.ndarray) -> tuple[float, ccik.BatchResult]:
    best = np.inf
    batch = ccik.solve_batch(robot, targets, threads=1)
    for _ in range(3):
        t = time.perf_counter()
        batch = ccik.solve_batch(robot, targets, threads=1)
        best = min(best, time.perf_counter() - t)
    return best / max(int(batch.iterations.sum()), 1) * 1e6, batch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=2000)
    args = parser.parse_args()
    print("| robot | n | targets | verified success <= 500 [%] | answers within limits | "
          "median its | us/it limited | us/it unlimited | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    ratios = []
    for n in range(2, 8):
        for name, (robot, plain) in robots(n).items():
            rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n,)))
            theta, phi, ell = configurations_within(rng, args.targets, robot, (0.0, np.pi / 2),
                                                    (-np.pi, np.pi))
            targets = robot.fk(theta / ell, phi, ell)
            us, batch = per_iteration(robot, targets)
            us_plain, _ = per_iteration(plain, targets)
            T = robot.fk(batch.kappa, batch.phi, batch.lengths)
            pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
            rot = np.array([np.linalg.norm(ccik.se3.log(a @ np.linalg.inv(b))[:3])
                            for a, b in zip(targets, T, strict=True)])
            verified = batch.success & (pos < 1e-8 * robot.total_length) & (rot < 1e-8)
            inside = robot.within_limits(batch.kappa, batch.phi, batch.lengths)
            ratios.append(us / us_plain)
            print(f"| {name} | {n} | {len(targets)} | {100 * verified.mean():.2f} | "
                  f"{inside.sum()} of {inside.size} | {np.median(batch.iterations):.0f} | "
                  f"{us:.2f} | {us_plain:.2f} | {us / us_plain:.2f} |", flush=True)
    print(f"cost per iteration with limits / without: geometric mean "
          f"{np.exp(np.mean(np.log(ratios))):.2f}, max {max(ratios):.2f}")


if __name__ == "__main__":
    main()
