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

With ``--baseline DIR`` (a checkout of another version, e.g. made by
``git worktree add /tmp/before main``) the same timings of that version's ``ccik``
(``DIR/src``, in a subprocess of this script) alternate with this one's, repeat by
repeat, and the table gains its ratio beside this one's.

    python benchmarks/limits.py [--targets 2000] [--repeats 30] [--quick]
                                [--robot tendons] [--n 5 7] [--baseline DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import IO, Any

import numpy as np

import ccik
from ccik.study.sampling import configurations_within

KINDS = ("bending", "extensible", "tendons")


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


def targets_for(robot: ccik.Robot, n: int, count: int) -> np.ndarray:
    """The benchmark's targets for ``robot`` (seed 0, spawn key n)."""
    rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n,)))
    theta, phi, ell = configurations_within(rng, count, robot, (0.0, np.pi / 2),
                                            (-np.pi, np.pi))
    return np.asarray(robot.fk(theta / ell, phi, ell))


class Case:
    """One row: a limited robot and its reference on the row's targets, compiled."""

    def __init__(self, n: int, name: str, count: int) -> None:
        self.pair = robots(n)[name]
        self.targets = targets_for(self.pair[0], n, count)
        self.batches = [ccik.solve_batch(r, self.targets, threads=1) for r in self.pair]
        self.iterations = [int(b.iterations.sum()) for b in self.batches]

    def timing(self) -> list[float]:
        """One timing [s] of each robot's batch, in turns."""
        times = []
        for robot in self.pair:
            t = time.perf_counter()
            ccik.solve_batch(robot, self.targets, threads=1)
            times.append(time.perf_counter() - t)
        return times


def serve() -> None:
    """The baseline's side (``--serve``): one JSON request a line on stdin, one JSON
    answer a line on stdout. ``{"n", "name", "targets"}`` sets up (and compiles) a row and
    answers its total iterations; ``{}`` answers one timing of the row's robots."""
    case: Case | None = None
    for line in sys.stdin:
        request = json.loads(line)
        if request:
            case = Case(request["n"], request["name"], request["targets"])
            answer: Any = case.iterations
        else:
            assert case is not None
            answer = case.timing()
        print(json.dumps(answer), flush=True)


class Baseline:
    """This script's :func:`serve` running on another checkout's ``src``."""

    def __init__(self, checkout: Path) -> None:
        env = dict(os.environ, PYTHONPATH=str(checkout / "src"), NUMBA_NUM_THREADS="1")
        self.proc = subprocess.Popen([sys.executable, __file__, "--serve"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(self, request: dict[str, Any]) -> Any:
        stdin: IO[str] | None = self.proc.stdin
        stdout: IO[str] | None = self.proc.stdout
        assert stdin is not None
        assert stdout is not None
        stdin.write(json.dumps(request) + "\n")
        stdin.flush()
        return json.loads(stdout.readline())

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait()


def per_iteration(best: list[float], iterations: list[int]) -> list[float]:
    """Best time per iteration [us] of each robot."""
    return [b / max(its, 1) * 1e6 for b, its in zip(best, iterations, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=None, help="per row (2000)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="timings per robot, the best counts (the machine is noisy; 30)")
    parser.add_argument("--quick", action="store_true",
                        help="300 targets and 10 repeats unless given")
    parser.add_argument("--robot", choices=KINDS, action="append",
                        help="only these robots' rows (repeatable)")
    parser.add_argument("--n", type=int, nargs="+", default=list(range(2, 8)))
    parser.add_argument("--baseline", type=Path, default=None,
                        help="a checkout whose ccik (DIR/src) is timed alternately beside this one")
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve()
        return
    count = args.targets or (300 if args.quick else 2000)
    repeats = args.repeats or (10 if args.quick else 30)
    baseline = Baseline(args.baseline) if args.baseline is not None else None
    extra = " | us/it limited, baseline | ratio, baseline" if baseline else ""
    print("| robot | n | targets | verified success <= 500 [%] | answers within limits | "
          f"median its | us/it limited | us/it unlimited | ratio{extra} |")
    print("| --- " * (9 + (2 if baseline else 0)) + "|")
    ratios: dict[str, list[float]] = {}
    old_ratios: dict[str, list[float]] = {}
    try:
        for n in args.n:
            for name in robots(n):
                if args.robot and not any(kind in name for kind in args.robot):
                    continue
                case = Case(n, name, count)
                old_its = baseline.ask({"n": n, "name": name, "targets": count}) if baseline else []
                best = [np.inf, np.inf]
                old_best = [np.inf, np.inf]
                for _ in range(repeats):
                    best = list(np.minimum(best, case.timing()))
                    if baseline:
                        old_best = list(np.minimum(old_best, baseline.ask({})))
                us, us_plain = per_iteration(best, case.iterations)
                robot, batch, targets = case.pair[0], case.batches[0], case.targets
                T = robot.fk(batch.kappa, batch.phi, batch.lengths)
                pos = np.linalg.norm(T[:, :3, 3] - targets[:, :3, 3], axis=1)
                rot = np.array([np.linalg.norm(ccik.se3.log(a @ np.linalg.inv(b))[:3])
                                for a, b in zip(targets, T, strict=True)])
                verified = batch.success & (pos < 1e-8 * robot.total_length) & (rot < 1e-8)
                inside = robot.within_limits(batch.kappa, batch.phi, batch.lengths)
                ratios.setdefault(name, []).append(us / us_plain)
                row = (f"| {name} | {n} | {len(targets)} | {100 * verified.mean():.2f} | "
                       f"{inside.sum()} of {inside.size} | {np.median(batch.iterations):.0f} | "
                       f"{us:.2f} | {us_plain:.2f} | {us / us_plain:.2f}")
                if baseline:
                    old_us, old_plain = per_iteration(old_best, old_its)
                    old_ratios.setdefault(name, []).append(old_us / old_plain)
                    same = "" if old_its == case.iterations else " (other iterations)"
                    row += f" | {old_us:.2f} | {old_us / old_plain:.2f}{same}"
                print(row + " |", flush=True)
    finally:
        if baseline:
            baseline.close()
    for label, table in (("", ratios), (", baseline", old_ratios)):
        for name, values in table.items():
            print(f"cost per iteration{label}, {name}: geometric mean "
                  f"{np.exp(np.mean(np.log(values))):.2f}, max {max(values):.2f}")


if __name__ == "__main__":
    main()
