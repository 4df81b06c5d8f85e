"""Several segment-end targets at once (``ccik.solve_ends``): verified success and time.

For each n, targets from hidden configurations (the study's distribution: unit segments,
bending angles uniform in [0, pi/2], planes uniform): the middle segment's end at the
hidden one's point and the tip at its pose, in free space and, with ``--spheres K``, among
K spheres (radius 0.12) each 0.25 from a random point of the hidden body (body radius 0.05;
kept when the hidden configuration is at least 0.01 clear). Success is verified from
outside: both ends by FK (position within 1e-8 x total length, the tip's rotation within
1e-8 rad) and, with spheres, the exact clearance >= 0.

    python benchmarks/ends.py [--targets 200] [--n 3 4 5 6 7] [--spheres 0 4] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

import ccik


def run(n: int, spheres: int, targets: int, seed: int) -> str:
    rng = np.random.default_rng(seed)
    robot = ccik.Robot([1.0] * n, radius=0.05)
    mid = (n - 1) // 2
    ok = bad = count = 0
    times: list[float] = []
    iterations: list[int] = []
    while count < targets:
        theta, phi = rng.uniform(0, np.pi / 2, n), rng.uniform(-np.pi, np.pi, n)
        F = robot.frames(theta, phi)
        scene = None
        if spheres:
            pts = robot.backbone(theta, phi, points_per_segment=9).reshape(-1, 3)
            balls = []
            for p in pts[rng.choice(np.arange(5, len(pts)), spheres, replace=False)]:
                d = rng.normal(size=3)
                balls.append(ccik.Sphere(p + 0.25 * d / np.linalg.norm(d), 0.12))
            scene = ccik.Scene(balls)
            if robot.clearance(theta, phi, scene=scene).min() < 0.01:
                continue
        count += 1
        ends = [ccik.EndTarget(mid, F[mid][:3, 3]), ccik.EndTarget(n - 1, F[n - 1])]
        t = time.perf_counter()
        res = ccik.solve_ends(robot, ends, scene=scene)
        times.append(time.perf_counter() - t)
        iterations.append(res.iterations)
        G = robot.frames(res.kappa, res.phi)
        tol = 1e-8 * robot.total_length
        turn = Rotation.from_matrix(G[n - 1][:3, :3].T @ F[n - 1][:3, :3]).magnitude()
        verified = (np.linalg.norm(G[mid][:3, 3] - F[mid][:3, 3]) <= tol
                    and np.linalg.norm(G[n - 1][:3, 3] - F[n - 1][:3, 3]) <= tol
                    and turn <= 1e-8)
        if scene is not None:
            verified = verified and robot.clearance(res.kappa, res.phi, scene=scene).min() >= 0
        ok += bool(verified)
        bad += bool(res.success and not verified)
    return (f"| {n} | {spheres} | {count} | {100 * ok / count:.1f}% | {bad} | "
            f"{1e3 * float(np.median(times[1:])):.2f} | {np.median(iterations):.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--n", type=int, nargs="+", default=[3, 4, 5, 6, 7])
    parser.add_argument("--spheres", type=int, nargs="+", default=[0, 4])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| n | spheres | targets | verified success | success not verified | median ms "
          "| median iterations |\n| --- | --- | --- | --- | --- | --- | --- |")
    for spheres in args.spheres:
        for n in args.n:
            print(run(n, spheres, args.targets, args.seed), flush=True)


if __name__ == "__main__":
    main()
