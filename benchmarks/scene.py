"""lm among obstacles: verified collision-free success, how often plain lm collides, cost.

For each n and each clutter level, every target gets a scene of its own built around a
hidden configuration that reaches it: the study's target distribution (unit segments,
bending angles uniform in [0, pi/2], planes uniform), a body radius of 0.05, and K
spheres (radius 0.05-0.25) each placed at a random point of the hidden body, on a random
side, 0.02-0.15 beyond its surface, kept only if the hidden configuration stays at least
0.01 clear of it. So every target is reachable without collision, and the spheres crowd
the body where it must pass.

With ``--scene pipe`` the same hidden configurations (the targets of ``--spheres 0``) lie
instead in a narrow pipe of oriented boxes (``ccik.Box``) built segment by segment around
the body: a segment's arc is planar, so two side plates beside its bending plane and a
polygon of plates on either side of the arc in that plane make a rectangular duct that
follows it. The arc is cut into the fewest equal pieces (k per segment) for which the
polygon strays at most ``PIPE_SLACK`` = 0.05 beyond ``PIPE_GAP`` = 0.03; every piece has an
outer plate tangent, at the piece's middle, to the circle 0.08 (the body's radius and the
gap) outside the arc, meeting the next piece's at the polygon's vertex, and an inner plate
on the chord of the circle 0.08 inside it, so those walls lie 0.03-0.08 beyond the body's
surface. A segment's side plates are the rectangle covering its plates, turned 0.05 rad
(``PIPE_TILT``) about the duct's axis and set 0.03 beyond the body's surface at the
nearest (0.03-0.045 along the arc): a face exactly parallel to a planar arc was the
clearance query's worst case (its branch and bound could not prune: 0.3-1 s a box, until a
box bounded each arc piece itself; the turn is kept, so the pipe stays the same). The
walls are ``PIPE_WALL`` = 0.05 thick and reach across the duct into each other (its
corners closed); the in-plane plates end at the planes across the backbone at the
segment's ends, where the next segment's duct begins, turned with its bending plane (the
side plates reach a little past them on the inside of a bend). That is 2 + 2k boxes per
segment (about 5.7 on average; 11 per scene at n = 2, 40 at n = 7), open only at the base,
where the body enters, and at the tip, where it leaves. A box that comes within 0.01 of
the hidden body (a coiled body's other part, or the next segment leaving the plane near a
junction) is dropped; the boxes per scene (mean and range) and the dropped ones are
printed. The body can only slide along the duct: the backbone cannot move 0.03-0.08
sideways (a little more into the corners) without the body touching a wall, so lm's
straight start and nearly all its restart draws collide: its free phases (no clear start
needed, an answer kept only if clear) and, once a search of restart draws finds none clear,
the robot inserted into the duct from its base (``ccik._kernels.solve.clear_start``) must
find the way. The column "none clear" counts
the answers with ``Status.COLLISION``: no clear configuration was found in the budget.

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
                               [--scene spheres|pipe] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

import ccik
from ccik.solvers.engine import START_STRAIGHT

RADIUS = 0.05
PIPE_GAP = 0.03  # the pipe's inner wall beyond the body's surface, at least
PIPE_SLACK = 0.05  # the most its polygonal walls add to the gap
PIPE_WALL = 0.05  # the walls' thickness
PIPE_TILT = 0.05  # the side plates' turn off the bending plane [rad]
CLEAR = 0.01  # every obstacle's least clearance from the hidden body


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


def _segment_pieces(kappa: float, length: float, w: float) -> int:
    """The fewest equal pieces of an arc for which the polygonal walls ``w`` from it
    (tangent plates outside, chords inside) stray at most ``PIPE_SLACK`` beyond ``w``."""
    for k in range(1, 65):
        x = kappa * length / (2 * k)  # the half angle of a piece
        if x == 0.0:
            return k
        rho = 1.0 / kappa
        if (rho + w) * (1.0 / np.cos(x) - 1.0) <= PIPE_SLACK and \
                (rho - w) * (1.0 - np.cos(x)) <= PIPE_SLACK:
            return k
    raise ValueError(f"no polygon of 64 pieces fits an arc of curvature {kappa}")


def pipe_around(robot: ccik.Robot, kappa: np.ndarray, phi: np.ndarray,
                lengths: np.ndarray) -> tuple[ccik.Scene, int]:
    """A narrow pipe of boxes around the body of the hidden configuration (the module's
    docstring), and how many of its boxes were dropped for coming within ``CLEAR``."""
    w = RADIUS + PIPE_GAP  # the wall's inner face from the backbone
    t = PIPE_WALL / 2  # the walls' half-thickness
    ct, st = np.cos(PIPE_TILT), np.sin(PIPE_TILT)
    ends = robot.frames(kappa, phi, lengths)
    boxes: list[ccik.scene.Obstacle] = []
    for i in range(robot.n_segments):
        start = np.eye(4) if i == 0 else ends[i - 1]
        p0, t0 = start[:3, 3], start[:3, 2]
        n0 = start[:3, :3] @ np.array([np.cos(phi[i]), np.sin(phi[i]), 0.0])  # the bend's
        b = np.cross(t0, n0)  # the bending plane's normal
        kap, ell = float(kappa[i]), float(lengths[i])

        def frame(s: float, kap: float = kap, p0: np.ndarray = p0, t0: np.ndarray = t0,
                  n0: np.ndarray = n0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            """The backbone point, tangent and normal (towards the bend's centre) at arc
            length ``s`` of the segment (exact as ``kap`` -> 0)."""
            a = kap * s
            sin_k = s * np.sinc(a / np.pi)  # sin(a) / kap
            vers_k = s * np.sin(a / 2) * np.sinc(a / (2 * np.pi))  # (1 - cos a) / kap
            return (p0 + sin_k * t0 + vers_k * n0, np.cos(a) * t0 + np.sin(a) * n0,
                    -np.sin(a) * t0 + np.cos(a) * n0)

        k = _segment_pieces(kap, ell, w)
        ds = ell / k
        x = kap * ds / 2
        sin_k = ds / 2 * np.sinc(x / np.pi)  # sin(x) / kap
        vers_k = ds / 2 * np.sin(x / 2) * np.sinc(x / (2 * np.pi))  # (1 - cos x) / kap
        half_out = sin_k / np.cos(x) + w * np.tan(x)  # (1 / kap + w) tan x
        half_in = sin_k - w * np.sin(x)  # (1 / kap - w) sin x
        sag_in = vers_k - w * (1.0 - np.cos(x))  # (1 / kap - w) (1 - cos x)
        plates = []  # the in-plane plates: centre, half-length, rotation's first columns
        for j in range(k):
            m, tm, nm = frame((j + 0.5) * ds)
            plates.append((m - (w + t) * nm, half_out, tm, nm))  # outside the bend
            plates.append((m + (w + sag_in + t) * nm, half_in, tm, nm))  # inside it
        m, tm, nm = frame(ell / 2)
        rel = np.array([c + su * h * u + sv * t * v - m for c, h, u, v in plates
                        for su in (-1, 1) for sv in (-1, 1)])
        lo = np.array([(rel @ tm).min(), (rel @ nm).min()])
        hi = np.array([(rel @ tm).max(), (rel @ nm).max()])
        mid = m + (lo + hi)[0] / 2 * tm + (lo + hi)[1] / 2 * nm  # the rectangle's centre
        half = (hi - lo) / 2
        arc = np.array([frame(s)[0] for s in np.linspace(0.0, ell, 65)]) - mid
        across = 0.0  # how far from the bending plane the side plates' faces reach
        nt, bt = ct * nm + st * b, ct * b - st * nm  # turned by PIPE_TILT about tm
        for side in (-1, 1):  # the side plates
            face = w + float((arc @ (side * bt)).max())  # PIPE_GAP beyond the body, at least
            boxes.append(ccik.Box(mid + side * (face + t) * bt, [half[0], half[1], t],
                                  np.column_stack([tm, nt, bt])))
            across = max(across, (face + st * half[1]) / ct)
        for c, h, u, v in plates:  # across the duct into the side plates: corners closed
            boxes.append(ccik.Box(c, [h, t, across + t], np.column_stack([u, v, b])))
    clear = robot.clearance(kappa, phi, lengths, scene=ccik.Scene(boxes))
    kept = [ob for ob, c in zip(boxes, clear, strict=True) if c >= CLEAR]
    return ccik.Scene(kept), len(boxes) - len(kept)


def kernel_time(solver: ccik.Solver, target: np.ndarray, repeats: int) -> float:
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
        seed: int, extensible: bool = False, task: str = "pose",
        kind: str = "spheres", repeats: int = 5) -> dict[str, float]:
    """One row: ``spheres`` spheres per scene, or with ``kind="pipe"`` (and spheres 0)
    the pipe."""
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
    solved = false_success = misreported = plain_collides = no_start = 0
    t_scene: list[float] = []
    t_free: list[float] = []
    it_scene = it_free = 0
    k_scene = k_free = 0.0
    counts: list[int] = []
    dropped = 0
    for k in range(targets):
        if kind == "pipe":
            scene, drop = pipe_around(robot, kappa[k], phi[k], lengths[k])
            dropped += drop
        else:
            scene = scene_around(robot, kappa[k], phi[k], lengths[k], spheres, rng)
        counts.append(len(scene))
        solver = ccik.Solver(robot, options=opts, scene=scene)
        t0 = time.perf_counter()
        res = solver.solve(poses[k])
        t_scene.append(time.perf_counter() - t0)
        it_scene += res.iterations
        no_start += res.status == ccik.Status.COLLISION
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
        k_scene += kernel_time(solver, poses[k], repeats)
        k_free += kernel_time(free_solver, poses[k], repeats)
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
            "iterations": it_scene / targets, "obstacles": float(np.mean(counts)),
            "obstacles_min": min(counts), "obstacles_max": max(counts), "dropped": dropped,
            "no_start": no_start / targets}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--n", type=int, nargs="+", default=[2, 3, 4, 5, 6, 7])
    parser.add_argument("--spheres", type=int, nargs="+", default=[5, 10, 20])
    parser.add_argument("--margin", type=float, default=0.0)
    parser.add_argument("--max-iter", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5,
                        help="runs of the kernel alone per target for its time (the best)")
    parser.add_argument("--extensible", action="store_true",
                        help="segments extensible in [0.7, 1.3] (the hidden lengths too)")
    parser.add_argument("--task", choices=["pose", "pointing", "position"], default="pose")
    parser.add_argument("--scene", choices=["spheres", "pipe"], default="spheres",
                        help="spheres crowding the hidden body, or a narrow pipe of boxes "
                             "around it (--spheres ignored)")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1; got {args.repeats}")
    pipe = args.scene == "pipe"
    print(f"robot: {'extensible' if args.extensible else 'inextensible'}, task {args.task}"
          + (f"; pipe: gap {PIPE_GAP:g}-{PIPE_GAP + PIPE_SLACK:g}, walls {PIPE_WALL:g} "
             f"thick, side plates turned {PIPE_TILT:g} rad" if pipe else ""))
    ccik.solve(ccik.Robot(np.ones(2)), np.eye(4), scene=ccik.Scene(
        [ccik.Sphere([5.0, 0.0, 0.0], 0.1)]))  # compile or load
    print(f"| n | {'boxes (range) | dropped' if pipe else 'spheres'} | verified success "
          f"|{' none clear |' if pipe else ''} collision as success | clearance misreported "
          "| plain lm collides | kernel us/iteration (free) | ratio | median ms (free) "
          "| iterations |")
    print(f"| --- | --- |{' --- | --- |' if pipe else ''} --- | --- | --- | --- | --- | --- "
          "| --- | --- |")
    for n in args.n:
        for spheres in [0] if pipe else args.spheres:
            r = run(n, spheres, args.targets, args.margin, args.max_iter, args.seed,
                    args.extensible, args.task, args.scene, args.repeats)
            scene = (f"{r['obstacles']:.1f} ({r['obstacles_min']}-{r['obstacles_max']}) | "
                     f"{r['dropped']}" if pipe else f"{spheres}")
            start = f" {r['no_start']:.1%} |" if pipe else ""
            print(f"| {n} | {scene} | {r['solved']:.1%} |{start} {r['false_success']} | "
                  f"{r['misreported']} | {r['plain_collides']:.1%} | {r['kernel_us']:.2f} "
                  f"({r['kernel_free_us']:.2f}) | {r['kernel_ratio']:.1f}x | {r['median_ms']:.3f} "
                  f"({r['free_median_ms']:.3f}) | {r['iterations']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
