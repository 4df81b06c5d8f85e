"""lm's restart patience: failures within 500 iterations and mean iterations per value.

The evidence behind ``LMOptions.patience`` (8 since issue 12; 15 before). Cells: unit
robots without limits, targets from bending angles U(0, pi), U(0, 2 pi) (seed 2), and
0.1 m robots with bending <= pi/2, with and without tendon limits (+-12 mm at 10 mm)
(seed 0), n = 2..7, ``--targets`` per cell. The three rows per cell are read side by
side: fewer failures and fewer iterations are better.

    python benchmarks/patience.py [--targets 5000]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import ccik
from ccik.study.sampling import configurations_within

PATIENCES = (5, 8, 10, 15)


def cells(n: int) -> dict[str, tuple[ccik.Robot, float, int]]:
    L = np.full(n, 0.1)
    return {
        "unlimited, U(0, pi)": (ccik.Robot(np.ones(n)), np.pi, 2),
        "unlimited, U(0, 2 pi)": (ccik.Robot(np.ones(n)), 2 * np.pi, 2),
        "bending <= pi/2": (ccik.Robot(L, max_bending=np.pi / 2), np.pi / 2, 0),
        "tendons +-12 mm": (ccik.Robot(L, max_bending=np.pi / 2, actuators=ccik.Tendons(
            0.01, limits=(-0.012, 0.012))), np.pi / 2, 0),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=5000)
    args = parser.parse_args()
    print("| cell | patience | failures <= 500 its, n = 2..7 | mean iterations, n = 2..7 |")
    print("| --- | --- | --- | --- |")
    for name in cells(2):
        for patience in PATIENCES:
            fails, means = [], []
            for n in range(2, 8):
                robot, hi, seed = cells(n)[name]
                rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(n,)))
                theta, phi, ell = configurations_within(rng, args.targets, robot, (0.0, hi),
                                                        (-np.pi, np.pi))
                targets = robot.fk(theta / ell, phi, ell)
                base = ccik.SolveOptions()
                options = base.replace(lm=dataclasses.replace(base.lm, patience=patience))
                batch = ccik.solve_batch(robot, targets, options=options)
                fails.append(str(int((~batch.success).sum())))
                means.append(f"{batch.iterations.mean():.1f}")
            print(f"| {name} | {patience} | {' '.join(fails)} | {' '.join(means)} |", flush=True)


if __name__ == "__main__":
    main()
