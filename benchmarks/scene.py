"""lm among obstacles: verified collision-free success, how often plain lm collides, cost.

For each n and each clutter level, every target gets a scene of its own built around a
hidden configuration that reaches it: the study's target distribution (unit segments,
bending angles uniform in [0, pi/2], planes uniform), a body radius of 0.05, and K
spheres (radius 0.05-0.25) each placed at a random point of the hidden body, on a random
side, 0.02-0.15 beyond its surface, kept only if the hidden configuration stays at least
0.01 clear of it. So every target is reachable without collision, and the spheres crowd
the body where it must pass.

A success is verified from outside the solver: the pose by FK (position within 1e-8 x
total length, rotation within 1e-8 rad) and the clearance by the exact query
(``Robot.clearance`` >= margin). Every answer's reported ``clearance`` is compared with
the query, and an answer flagged as success while colliding is counted (it must be 0).
Beside it, plain lm without the scene on the same targets: how often its answer collides.
Times are one solve at a time on one thread: the median of ``Solver.solve`` (the scene's
solver built before timing; the result with its exact clearance included), and the
kernel's cost per iteration (best of 5 runs of the compiled solve alone), each against
the free-space solve of the same targets, timed in turns.

    python benchmarks/scene.py [--targets 200] [--n 2 3 4 5 6 7] [--spheres 5 10 20]
                               [--margin 0.0] [--max-iter 1000] [--seed 0]
                               [--extensible] [--task pose|pointing|position]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

import ccik
from ccik.solvers.engine import START_STRAIGHT

RADIUS = 0.05


def hidden_configurations(rng: np.random.Generator, count: int,
                          n: int) -> tuple[np.ndarray, np.ndarray]:
    theta = rng.uniform(0.0, np.pi / 2, (count, n))
    phi = rng.uniform(-np.pi, np.pi, (count, n))
    return theta, phi  # unit lengths: kappa = theta


def scene_around(robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray, lengths: np.ndarray,
                 spheres: int, rng: np.random.Generator) -> ccik.Scene:
    """``spheres`` spheres crowding the body of the hidden configuration, each at least
    0.01 clear of it."""
    pts = robot.backbone(kappa, phi, lengths, points_per_segment=17).reshape(-1, 3)
    out: list[ccik.scene.Obstacle] = []
    tries = 0
    while len(out) < spheres and tries < 100 * spheres:
        tries += 1
        p = pts[rng.integers(len(pts))]
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        r = rng.uniform(0.05, 0.25)
        gap = rng.uniform(0.02, 0.15)
        sphere = ccik.Sphere(p + d * (RADIUS + gap + r), r)
        if robot.clearance(kappa, phi, lengths, scene=ccik.Scene([sphere]))[0] >= 0.01:
            out.append(sphere)
    return ccik.Scene(out)


def kernel_time(solver: ccik.Solver, target: np.ndarray, repeats: int = 5) -> float:
    """Best of ``repeats`` of the kernel's solve alone (from the straight start, no result
    built), seconds: the two sides taken in turns per target, so the machine's state
    falls on both alike."""
    engine = solver._engine
    engine.put_target(target)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        engine.run(START_STRAIGHT)
        best = min(best, time.perf_counter() - t0)
    return float(best)


def run(n: int, spheres: int, targets: int, margin: float, max_iter: int,
        seed: int, extensible: bool = False, task: str = "pose") -> dict[str, float]:
    robot = ccik.Robot(np.ones(n), radius=RADIUS,
                       length_limits=[0.7, 1.3] if extensible else None)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(n, spheres)))
    kappa, phi = hidden_configurations(rng, targets, n)
    lengths = rng.uniform(0.7, 1.3, (targets, n)) if extensible else np.ones((targets, n))
    kappa = kappa / lengths  # the same bending angles
    poses = robot.fk(kappa, phi, lengths)
    opts = ccik.SolveOptions(max_iter=max_iter, margin=margin, task=task)  # type: ignore[arg-type]
    free_solver = ccik.Solver(robot, options=opts)
    ptol = 1e-8 * robot.total_length
    solved = false_success = misreported = plain_collides = 0
    t_scene: list[float] = []
    t_free: list[float] = []
    it_scene = it_free = 0
    k_scene = k_free = 0.0
    for k in range(targets):
        scene = scene_around(robot, kappa[k], phi[k], lengths[k], spheres, rng)
        solver = ccik.Solver(robot, options=opts, scene=scene)
        t0 = time.perf_counter()
        res = solver.solve(poses[k])
        t_scene.append(time.perf_counter() - t0)
        it_scene += res.iterations
        exact = float(robot.clearance(res.kappa, res.phi, res.lengths, scene=scene).min())
        T = robot.fk(res.kappa, res.phi, res.lengths)
        pos = float(np.linalg.norm(T[:3, 3] - poses[k][:3, 3]))
        if task == "pose":
            rot = float(Rotation.from_matrix(poses[k][:3, :3] @ T[:3, :3].T).magnitude())
        elif task == "pointing":  # the angle between the tip's z axis and the target's
            rot = float(np.arctan2(np.linalg.norm(np.cross(T[:3, 2], poses[k][:3, 2])),
                                   T[:3, 2] @ poses[k][:3, 2]))
        else:
            rot = 0.0
        clear = exact >= margin
        if res.clearance is None or abs(res.clearance - exact) > 1e-12:
            misreported += 1
        if res.success and not clear:
            false_success += 1
        if res.success and clear and pos < ptol and rot < 1e-8:
            solved += 1
        k_scene += kernel_time(solver, poses[k])
        k_free += kernel_time(free_solver, poses[k])
        t0 = time.perf_counter()
        plain = free_solver.solve(poses[k])
        t_free.append(time.perf_counter() - t0)
        it_free += plain.iterations
        if float(robot.clearance(plain.kappa, plain.phi, plain.lengths,
                                 scene=scene).min()) < margin:
            plain_collides += 1
    return {"solved": solved / targets, "false_success": false_success,
            "misreported": misreported, "plain_collides": plain_collides / targets,
            "kernel_ratio": (k_scene / max(it_scene, 1)) / (k_free / max(it_free, 1)),
            "kernel_us": 1e6 * k_scene / max(it_scene, 1),
            "kernel_free_us": 1e6 * k_free / max(it_free, 1),
            "median_ms": 1e3 * float(np.median(t_scene)),
            "free_median_ms": 1e3 * float(np.median(t_free)),
            "iterations": it_scene / targets}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--n", type=int, nargs="+", default=[2, 3, 4, 5, 6, 7])
    parser.add_argument("--spheres", type=int, nargs="+", default=[5, 10, 20])
    parser.add_argument("--margin", type=float, default=0.0)
    parser.add_argument("--max-iter", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--extensible", action="store_true",
                        help="segments extensible in [0.7, 1.3] (the hidden lengths too)")
    parser.add_argument("--task", choices=["pose", "pointing", "position"], default="pose")
    args = parser.parse_args()
    print(f"robot: {'extensible' if args.extensible else 'inextensible'}, task {args.task}")
    ccik.solve(ccik.Robot(np.ones(2)), np.eye(4), scene=ccik.Scene(
        [ccik.Sphere([5.0, 0.0, 0.0], 0.1)]))  # compile or load
    print("| n | spheres | verified success | collision as success | clearance misreported "
          "| plain lm collides | kernel us/iteration (free) | ratio | median ms (free) "
          "| iterations |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in args.n:
        for spheres in args.spheres:
            r = run(n, spheres, args.targets, args.margin, args.max_iter, args.seed,
                    args.extensible, args.task)
            print(f"| {n} | {spheres} | {r['solved']:.1%} | {r['false_success']} | "
                  f"{r['misreported']} | {r['plain_collides']:.1%} | {r['kernel_us']:.2f} "
                  f"({r['kernel_free_us']:.2f}) | {r['kernel_ratio']:.1f}x | {r['median_ms']:.3f} "
                  f"({r['free_median_ms']:.3f}) | {r['iterations']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
