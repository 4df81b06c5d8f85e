"""A prototype outside the library: a clear start in the pipe by inserting the robot.

The pipe of ``benchmarks/scene.py --scene pipe`` is a duct closed around the whole body of
a hidden configuration, so the clear configurations are a thin tube around it that lm's
random restarts and its push along the solutions do not find from n = 4 (issue 28). This
script grows the robot into the duct segment by segment: segment i is grown in ``--steps``
equal steps to its length, and at each step the bending vectors ``kappa (cos phi, sin phi)``
of the growing segment (and, with ``--joint``, of the one before it) are chosen to
maximise the least clearance of the grown part of the body (Nelder-Mead from scipy on the
exact query ``Robot.clearance``, the scene moved into the frame at the part's base). The
grown configuration is then handed to ``ccik.solve`` as its start (``kappa0``, ``phi0``)
with the scene. Per target it prints the grown configuration's clearance and lm's status;
then how many grown starts were clear and how many targets were solved.

It is slow (Python around the compiled query: 10-30 s a target at n = 5) and is not part
of ccik: it measures whether an insertion start would reach the pipe's answers, before
one is built into the kernel.

    python benchmarks/pipe_insertion.py [--n 5] [--targets 6] [--steps 4] [--joint]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

import ccik

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.scene import RADIUS, hidden_configurations, pipe_around


def moved(scene: ccik.Scene, frame: np.ndarray) -> ccik.Scene:
    """The pipe's boxes in the frame ``frame`` (4, 4)."""
    R, p = frame[:3, :3], frame[:3, 3]
    boxes = []
    for box in scene:
        assert isinstance(box, ccik.Box)
        boxes.append(ccik.Box(R.T @ (np.asarray(box.center) - p), box.half_extents,
                              R.T @ np.asarray(box.rotation)))
    return ccik.Scene(boxes)


def bending(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(kappa, phi)`` of bending vectors ``w`` (2k,) (unit segments: kappa = theta)."""
    pairs = w.reshape(-1, 2)
    return np.hypot(pairs[:, 0], pairs[:, 1]), np.arctan2(pairs[:, 1], pairs[:, 0])


def grow(n: int, scene: ccik.Scene, steps: int, joint: bool) -> np.ndarray:
    """The grown bending vectors (n, 2) of a robot of n unit segments in ``scene``."""
    W = np.zeros((0, 2))
    for i in range(n):
        first = max(0, i - 1) if joint else i  # the segments chosen at this step
        base = np.eye(4) if first == 0 else ccik.Robot(np.ones(first)).fk(*bending(W[:first]))
        local = moved(scene, base)
        W = np.vstack([W, np.zeros(2)])
        for t in np.linspace(1.0 / steps, 1.0, steps):
            part = ccik.Robot(np.r_[np.ones(i - first), t], radius=RADIUS)

            def worst(w: np.ndarray, part: ccik.Robot = part,
                      local: ccik.Scene = local) -> float:
                return -float(part.clearance(*bending(w), scene=local).min())

            w0 = W[first:].ravel()
            simplex = np.vstack([w0, w0 + 0.2 * np.eye(len(w0))])
            best = minimize(worst, w0, method="Nelder-Mead",
                            options={"xatol": 1e-5, "fatol": 1e-7, "maxfev": 400 * len(w0),
                                     "initial_simplex": simplex})
            W[first:] = best.x.reshape(-1, 2)
    return W


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=5)
    parser.add_argument("--targets", type=int, default=6)
    parser.add_argument("--steps", type=int, default=4, help="growth steps per segment")
    parser.add_argument("--joint", action="store_true",
                        help="choose the previous segment's bending with the growing one's")
    args = parser.parse_args()
    n = args.n
    robot = ccik.Robot(np.ones(n), radius=RADIUS)
    rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n, 0)))  # scene.py's
    kappa, phi = hidden_configurations(rng, args.targets, n)
    poses = robot.fk(kappa, phi)
    clear = solved = 0
    t0 = time.perf_counter()
    for k in range(args.targets):
        scene, _ = pipe_around(robot, kappa[k], phi[k], np.ones(n))
        k0, p0 = bending(grow(n, scene, args.steps, args.joint).ravel())
        margin = float(robot.clearance(k0, p0, scene=scene).min())
        clear += margin >= 0.0
        res = ccik.solve(robot, poses[k], scene=scene, kappa0=k0, phi0=p0,
                         options=ccik.SolveOptions(max_iter=1000))
        solved += res.success
        print(f"target {k}: grown clearance {margin:+.4f}, lm {res.status.name} in "
              f"{res.iterations} iterations", flush=True)
    print(f"n = {n}: {clear} of {args.targets} grown starts clear, {solved} solved; "
          f"{(time.perf_counter() - t0) / args.targets:.1f} s a target")


if __name__ == "__main__":
    main()
