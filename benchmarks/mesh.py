"""Meshes as obstacles: the exact query's cost against the number of faces, and lm among
meshes.

Query: 400 random configurations of a 3-segment robot (unit segments, bending angles in
[0, 1.5], body radius 0.05) against a polyhedral ball (trimesh's icosphere, radius 0.3)
with 20 to 5,120 faces, and against the box primitive (the batch on the default threads).

IK: for each target a hidden configuration (the study's distribution) and a closed
polyhedral ball (radius 0.25) placed 0.05 beyond the body's surface at a random point of
it, kept when the hidden configuration is at least 0.01 clear; success is verified from
outside (FK to 1e-8, the exact clearance >= 0), beside plain lm's collisions.

    python benchmarks/mesh.py [--targets 50] [--subdivisions 1 2 3] [--seed 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

import ccik


def query_cost(subdivisions: list[int], seed: int) -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0], radius=0.05)
    rng = np.random.default_rng(seed)
    kappa = rng.uniform(0.0, 1.5, (400, 3))
    phi = rng.uniform(-np.pi, np.pi, (400, 3))
    print("| faces | query ms per configuration |\n| --- | --- |")
    box = ccik.Scene([ccik.Box([-0.5, 0.3, 2.0], [0.2, 0.2, 0.2])])
    scenes = [("box primitive", box)]
    for sub in range(5):
        ball = trimesh.creation.icosphere(sub, radius=0.3)
        ball.apply_translation([-0.5, 0.3, 2.0])
        scenes.append((str(len(ball.faces)), ccik.Scene([ccik.Mesh(ball.vertices, ball.faces)])))
    for name, scene in scenes:
        robot.clearance(kappa[:2], phi[:2], scene=scene)  # compiled
        t = time.perf_counter()
        robot.clearance(kappa, phi, scene=scene)
        print(f"| {name} | {(time.perf_counter() - t) / 400 * 1e3:.3f} |")


def ik(targets: int, subdivisions: list[int], seed: int) -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0], radius=0.05)
    print("\n| faces | targets | verified success | collision as success | plain lm collides "
          "| median ms |\n| --- | --- | --- | --- | --- | --- |")
    for sub in subdivisions:
        rng = np.random.default_rng(seed)
        ball = trimesh.creation.icosphere(sub, radius=0.25)
        ok = bad = collides = count = 0
        times: list[float] = []
        while count < targets:
            theta = rng.uniform(0.0, np.pi / 2, 3)
            phi = rng.uniform(-np.pi, np.pi, 3)
            pts = robot.backbone(theta, phi, points_per_segment=17).reshape(-1, 3)
            d = rng.normal(size=3)
            part = ball.copy()
            part.apply_translation(pts[rng.integers(5, len(pts))] + 0.35 * d / np.linalg.norm(d))
            scene = ccik.Scene([ccik.Mesh(part.vertices, part.faces)])
            if robot.clearance(theta, phi, scene=scene).min() < 0.01:
                continue
            count += 1
            target = robot.fk(theta, phi)
            t = time.perf_counter()
            res = ccik.solve(robot, target, scene=scene)
            times.append(time.perf_counter() - t)
            exact = robot.clearance(res.kappa, res.phi, scene=scene).min()
            reached = robot.fk(res.kappa, res.phi)
            gap = float(np.linalg.norm(reached[:3, 3] - target[:3, 3]))
            turn = float(Rotation.from_matrix(reached[:3, :3].T @ target[:3, :3]).magnitude())
            verified = gap <= 1e-8 * robot.total_length and turn <= 1e-8
            ok += bool(verified and exact >= 0.0)
            bad += bool(res.success and exact < 0.0)
            free = ccik.solve(robot, target)
            collides += bool(robot.clearance(free.kappa, free.phi, scene=scene).min() < 0.0)
        print(f"| {len(ball.faces)} | {count} | {100 * ok / count:.1f}% | {bad} | "
              f"{100 * collides / count:.1f}% | {1e3 * float(np.median(times[1:])):.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=50)
    parser.add_argument("--subdivisions", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    query_cost(args.subdivisions, args.seed)
    ik(args.targets, args.subdivisions, args.seed)


if __name__ == "__main__":
    main()
