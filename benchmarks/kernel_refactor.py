"""The kernels against a frozen copy of them: time per iteration and latency, paired.

Two worker processes, one importing this tree's ``ccik`` and one a frozen copy
(``--before``, a source tree whose ``src`` goes on PYTHONPATH), take turns on each
measurement (A B B A ...), so the machine's load falls on both alike; the ratio of
each pair is this tree over the copy. Printed per case: the median figure of each
side and the median ratio with its interquartile range over the repeats.

Cases: ``solve_batch`` on one thread per iteration for n = 2..7 on the study's targets
(:func:`ccik.bench.measure.study_targets`, seed 0) with jacobian, dls, vvl and lm
(default options); lm on the tendon robot of ``benchmarks/limits.py`` (0.1 m segments,
bending <= pi/2, tendons +-12 mm, targets within the limits); and the median latency
of ``ccik.Solver.step`` along the documented path of ``benchmarks/paths.py`` (1,000
warm-started calls). ``--compile`` times the cold compile of the IK solver (an empty
NUMBA_CACHE_DIR): the first ``Solver.solve`` (the flat entry) and the first
``solve_batch`` (the batch driver), each side in its own fresh process.

    python benchmarks/kernel_refactor.py [--before /tmp/ccik_before] [--repeats 21]
    python benchmarks/kernel_refactor.py --compile
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.side_by_side import Worker

HERE = Path(__file__).resolve().parents[1] / "src"
METHODS = ("jacobian", "dls", "vvl", "lm")
SIZES = range(2, 8)
TARGETS = 200
MIN_SECONDS = 0.03  # a sample repeats its batch until it takes at least this long


def _case(key: tuple[Any, ...]) -> Any:
    """The call of a case and what a sample divides by (iterations, or calls)."""
    import ccik
    from ccik.bench.measure import study_targets

    kind = key[0]
    if kind == "batch":
        _, method, n = key
        robot, targets = study_targets(n, TARGETS, 0)
        its = int(ccik.solve_batch(robot, targets, method, threads=1).iterations.sum())
        return (lambda: ccik.solve_batch(robot, targets, method, threads=1)), its
    if kind == "limits":
        from ccik.study.sampling import configurations_within

        n = key[1]
        robot = ccik.Robot(np.full(n, 0.1), max_bending=np.pi / 2,
                           actuators=ccik.Tendons(0.01, limits=(-0.012, 0.012)))
        rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n,)))
        theta, phi, ell = configurations_within(rng, TARGETS, robot, (0.0, np.pi / 2),
                                                (-np.pi, np.pi))
        targets = robot.fk(theta / ell, phi, ell)
        its = int(ccik.solve_batch(robot, targets, threads=1).iterations.sum())
        return (lambda: ccik.solve_batch(robot, targets, threads=1)), its
    robot = ccik.Robot([0.3, 0.25, 0.2])
    t = np.linspace(0.0, 1.0, 1000)[:, None]
    K = np.array([2.0, 1.5, 1.0]) + t * np.array([1.0, -1.0, 0.5])
    P = np.array([0.0, 2.0, -1.0]) + t * np.array([0.5, 0.3, -0.4])
    path = robot.fk(K, P)
    solver = ccik.Solver(robot)
    solver.step(path[0])
    return (solver, path, K, P), 0


def _sample(case: Any, its: int, reps: int) -> float:
    """One sample [us]: per iteration of a batch (``reps`` batches), or the median
    latency of ``Solver.step`` along the path."""
    if its == 0:
        solver, path, K, P = case
        solver.solve(path[0], K[0], P[0])
        times = np.empty(len(path))
        for k, T in enumerate(path):
            start = time.perf_counter()
            solver.step(T)
            times[k] = time.perf_counter() - start
        return float(np.median(times)) * 1e6
    start = time.perf_counter()
    for _ in range(reps):
        case()
    return (time.perf_counter() - start) / (reps * its) * 1e6


def worker() -> None:
    cases: dict[tuple[Any, ...], tuple[Any, int, int]] = {}
    for line in sys.stdin:
        key = tuple(json.loads(line)["case"])
        if key not in cases:
            call, its = _case(key)
            reps = 1
            if its:
                call()
                start = time.perf_counter()
                call()
                reps = max(1, int(MIN_SECONDS / (time.perf_counter() - start)) + 1)
            cases[key] = (call, its, reps)
        call, its, reps = cases[key]
        print(json.dumps(_sample(call, its, reps)), flush=True)


def paired(before: Path, after: Path, repeats: int, only: str) -> None:
    keys: list[tuple[Any, ...]] = [("batch", m, n) for m in METHODS for n in SIZES]
    keys += [("limits", n) for n in SIZES] + [("step",)]
    keys = [k for k in keys if only in " ".join(map(str, k))]
    a, b = Worker(__file__, before / "src"), Worker(__file__, after)
    print(f"| case | before [us] | after [us] | after / before: median [IQR] "
          f"({repeats} pairs) |")
    print("| --- | --- | --- | --- |")
    every = []
    try:
        for key in keys:
            for w in (a, b):  # prepare and warm up both
                w.ask({"case": key})
            xs, ys = [], []
            for r in range(repeats):
                order = (a, b) if r % 2 == 0 else (b, a)
                got = {id(w): w.ask({"case": key}) for w in order}
                xs.append(got[id(a)])
                ys.append(got[id(b)])
            ratio = np.array(ys) / np.array(xs)
            every.append(float(np.median(ratio)))
            q1, q3 = np.percentile(ratio, [25, 75])
            name = ("Solver.step latency, 3 segments, path" if key[0] == "step" else
                    f"lm, tendons, n = {key[1]}" if key[0] == "limits" else
                    f"{key[1]}, n = {key[2]}")
            print(f"| {name} | {np.median(xs):.3f} | {np.median(ys):.3f} | "
                  f"{np.median(ratio):.3f} [{q1:.3f}-{q3:.3f}] |", flush=True)
    finally:
        a.close()
        b.close()
    print(f"\ngeometric mean of the median ratios: {np.exp(np.mean(np.log(every))):.3f}; "
          f"range {min(every):.3f}-{max(every):.3f}")


_COMPILE_PROBE = """
import json, time
import numpy as np
import ccik
robot = ccik.Robot([1.0, 1.0, 1.0])
target = robot.fk(np.array([0.3, 0.2, 0.1]), np.array([0.1, 0.5, -0.4]))
start = time.perf_counter()
ccik.Solver(robot).solve(target)
flat = time.perf_counter() - start
start = time.perf_counter()
ccik.solve_batch(robot, np.stack([target] * 4))
print(json.dumps([flat, time.perf_counter() - start]))
"""


def compile_times(before: Path, repeats: int) -> None:
    print("| side | first Solver.solve [s] | first solve_batch [s] |")
    print("| --- | --- | --- |")
    for _ in range(repeats):
        for name, src in (("before", before / "src"), ("after", HERE)):
            with tempfile.TemporaryDirectory(prefix="ccik-compile-") as cache:
                env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(src)}
                out = subprocess.run([sys.executable, "-c", _COMPILE_PROBE], env=env,
                                     capture_output=True, text=True, check=True)
            flat, batch = json.loads(out.stdout.strip().splitlines()[-1])
            print(f"| {name} | {flat:.1f} | {batch:.1f} |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, default=Path("/tmp/ccik_before"))
    parser.add_argument("--after", type=Path, default=HERE,
                        help="the src folder of the tree to compare (default: this one)")
    parser.add_argument("--only", default="", help="only the cases whose key contains this")
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--compile", action="store_true",
                        help="time the cold compiles instead (--repeats processes a side)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker()
    elif args.compile:
        compile_times(args.before, args.repeats)
    else:
        paired(args.before, args.after, args.repeats, args.only)


if __name__ == "__main__":
    main()
