"""IK in any length unit: lm's verified success and iterations at every scale, and the
paper's methods' success against scale.

    python benchmarks/units.py [--targets 10000]

For n = 2..7, the same joint-space targets (theta_i ~ U(0, pi/2), phi_i ~ U(-pi, pi),
seeded) are solved on robots of segment length 0.001, 0.04, 1 and 1000, on mixed
lengths in metres (from 0.3 down to 0.2 m) and on seeded random lengths in millimetres
(10 to 80 mm). lm runs with ccik's defaults (tol 1e-8: tip within 1e-8 x the total length
and 1e-8 rad); a success is *verified* when the returned configuration's forward kinematics
is within 1e-8 rad and 1e-8 x the total length of the target, computed by ccik's FK for
every target and by the Webster-Jones closed form of the test suite for a sample. Then the
paper's methods under the study's protocol (their criterion e_V < 1e-8, straight start),
whose success should not depend on the unit.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.oracles import fk_webster_jones, tip_errors

import ccik
from ccik.study.sampling import joint_space_samples

TOL = 1e-8
ORACLE_SAMPLE = 300

LengthRule = Callable[[int], np.ndarray]
ROBOTS: dict[str, LengthRule] = {
    "L = 0.001": lambda n: np.full(n, 1e-3),
    "L = 0.04": lambda n: np.full(n, 0.04),
    "L = 1": lambda n: np.ones(n),
    "L = 1000": lambda n: np.full(n, 1e3),
    "0.3 .. 0.2 m": lambda n: np.linspace(0.3, 0.2, n),
    "10-80 mm": lambda n: np.random.default_rng(n).uniform(10.0, 80.0, n),
}


def joint_targets(n: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(np.random.SeedSequence(2026, spawn_key=(n,)))
    return joint_space_samples(rng, count, n, (0.0, np.pi / 2), (-np.pi, np.pi))


def tip_error_arrays(robot: ccik.Robot, targets: np.ndarray,
                     batch: ccik.BatchResult) -> tuple[np.ndarray, np.ndarray]:
    """Position [length] and rotation [rad] errors of every returned configuration by FK."""
    T = robot.fk(batch.kappa, batch.phi, batch.lengths)
    pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
    R = np.einsum("nij,nkj->nik", targets[:, :3, :3], T[:, :3, :3])
    cos = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    skew = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]],
                    axis=1)
    rot = np.arctan2(0.5 * np.linalg.norm(skew, axis=1), cos)
    return pos, rot


def lm_table(count: int) -> None:
    print(f"lm (ccik defaults), {count:,} targets per cell: verified success within 500 "
          "iterations [%] / within 100 [%] / median iterations; flagged = successes beyond "
          "their stated tolerance")
    header = f"{'robot':<14}" + "".join(f"{'n = ' + str(n):>22}" for n in range(2, 8))
    print(header + f"{'flagged':>9}{'max pos / total':>17}")
    medians: dict[tuple[str, int], float] = {}
    oracle_worst = 0.0
    for label, rule in ROBOTS.items():
        cells, flagged, worst = [], 0, 0.0
        for n in range(2, 8):
            robot = ccik.Robot(rule(n))
            theta, phi = joint_targets(n, count)
            targets = robot.fk(theta / robot.lengths, phi)
            batch = ccik.solve_batch(robot, targets, "auto", ccik.SolveOptions(tol=TOL))
            pos, rot = tip_error_arrays(robot, targets, batch)
            verified = batch.success & (pos <= TOL * robot.total_length) & (rot <= TOL)
            assert batch.position_tol is not None
            assert batch.rotation_tol is not None
            flagged += int(np.sum(batch.success & ((batch.position_error >= batch.position_tol)
                                                   | (batch.rotation_error >= batch.rotation_tol))))
            worst = max(worst, float((pos[batch.success] / robot.total_length).max()))
            hits = batch.first_hit[:, list(batch.tols).index(TOL)]
            within_100 = verified & (hits >= 0) & (hits <= 100)
            med = float(np.median(batch.iterations[verified]))
            medians[(label, n)] = med
            cells.append(f"{100 * verified.mean():.2f} / {100 * within_100.mean():.2f} / {med:.0f}")
            for i in np.random.default_rng(n).choice(count, min(ORACLE_SAMPLE, count),
                                                     replace=False):
                p, r = tip_errors(targets[i], fk_webster_jones(batch.kappa[i], batch.phi[i],
                                                               batch.lengths[i]))
                if batch.success[i]:
                    oracle_worst = max(oracle_worst, p / (TOL * robot.total_length), r / TOL)
        print(f"{label:<14}" + "".join(f"{c:>22}" for c in cells)
              + f"{flagged:>9}{worst:>17.2e}", flush=True)
    spread = max(abs(medians[(label, n)] - medians[("L = 1", n)])
                 for label in ROBOTS for n in range(2, 8) if not label.startswith("10-80")
                 and not label.startswith("0.3"))
    print(f"largest difference of a median from L = 1's (equal-length robots): {spread:.1f} "
          "iterations")
    print(f"Webster-Jones check of {ORACLE_SAMPLE} targets per cell: worst success error is "
          f"{oracle_worst:.3g} of its tolerance")


def paper_table(count: int) -> None:
    print(f"\nthe paper's methods, study protocol (e_V < 1e-8, straight start, beta 0.5, 500 "
          f"iterations), {count:,} targets per cell: success [%] at L = 1 / 0.001 / 0.04 / "
          "1000, and targets whose iteration count differs from L = 1's")
    print(f"{'method':<10}" + "".join(f"{'n = ' + str(n):>30}" for n in range(2, 8)))
    scales = ("L = 1", "L = 0.001", "L = 0.04", "L = 1000")
    for method in ("jacobian", "dls", "vvl", "lm"):
        cells = []
        for n in range(2, 8):
            theta, phi = joint_targets(n, count)
            rates, iters = [], []
            for label in scales:
                robot = ccik.Robot(ROBOTS[label](n))
                targets = robot.fk(theta / robot.lengths, phi)
                b = ccik.solve_batch(robot, targets, method, ccik.SolveOptions.paper())
                rates.append(f"{100 * b.success_rate:.1f}")
                iters.append(b.iterations)
            differ = max(int(np.sum(it != iters[0])) for it in iters[1:])
            cells.append("/".join(rates) + f" ({differ})")
        print(f"{method:<10}" + "".join(f"{c:>30}" for c in cells), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000, help="targets per lm cell")
    parser.add_argument("--paper-targets", type=int, default=2_000,
                        help="targets per cell of the paper's methods")
    args = parser.parse_args()
    start = time.perf_counter()
    lm_table(args.targets)
    paper_table(args.paper_targets)
    print(f"\n{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
