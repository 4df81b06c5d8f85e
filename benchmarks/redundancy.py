"""Redundancy resolution: time per target and the objective's reduction, side by side with
a baseline checkout.

For each case, the study's targets (:func:`ccik.bench.measure.study_targets`: unit
lengths, theta ~ U(0, pi/2), seed 0) are solved plain (``ccik.solve_batch``) and by
``ccik.Solver(robot, secondary=...)``: ``solve_batch`` over all of them (wall time per
target, the plain solve included, after a warm-up call) and ``solve`` one by one (per
call). The reduction is ``1 - mean h(resolved) / mean h(plain)`` over the targets both
solve, h the secondary's objective; "never higher" checks h target by target.

Cases: ``LeastBending`` at n = 5 (1,000 targets; the issue's figure) and n = 3, 7 (200),
``NearestTo(theta_i = 0.5 rad, phi_i = 0)`` at n = 5 (200). Each pass runs the new code
and the baseline in fresh subprocesses one after the other (alternating which goes
first), so their timings are paired; the table gives the median over the passes of each
figure and of the per-pass ratio baseline / new.

    python benchmarks/redundancy.py [--baseline /tmp/before-redundancy/src] [--passes 3]

The table is printed after every pass (the baseline takes 15-60 s per pass on a busy
machine).

(the baseline: ``git worktree add /tmp/before-redundancy main``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

CASES = (("LeastBending", 5, 1000), ("LeastBending", 3, 200), ("LeastBending", 7, 200),
         ("NearestTo", 5, 200))
SINGLE = 200
"""Targets of the one-by-one ``Solver.solve`` timing (n = 5, LeastBending)."""


def worker() -> None:
    """Measure every case with the ``ccik`` on ``sys.path``; print one JSON line."""
    import ccik
    from ccik.bench.measure import study_targets
    from ccik.solvers.redundancy import objective

    out = {}
    for name, n, count in CASES:
        robot, targets = study_targets(n, count, 0)
        secondary = (ccik.LeastBending() if name == "LeastBending" else
                     ccik.NearestTo(np.full(n, 0.5) / robot.lengths, np.zeros(n)))
        ref = secondary.reference(robot.lengths)
        plain = ccik.solve_batch(robot, targets)
        solver = ccik.Solver(robot, secondary=secondary)
        solver.solve_batch(targets[:2])
        start = time.perf_counter()
        resolved = solver.solve_batch(targets)
        took = (time.perf_counter() - start) / count
        start = time.perf_counter()
        ccik.solve_batch(robot, targets)
        plain_took = (time.perf_counter() - start) / count
        both = np.flatnonzero(plain.success & resolved.success)
        h0 = np.array([objective(plain.kappa[i], plain.phi[i], plain.lengths[i], ref)
                       for i in both])
        h1 = np.array([objective(resolved.kappa[i], resolved.phi[i], resolved.lengths[i],
                                 ref) for i in both])
        out[f"{name} n={n}"] = {
            "batch_ms": took * 1e3, "plain_ms": plain_took * 1e3,
            "reduction": float(1 - h1.mean() / h0.mean()),
            "never_higher": bool((h1 <= h0 + 1e-12).all()),
            "success": float(resolved.success.mean()), "plain_success": float(
                plain.success.mean())}
    robot, targets = study_targets(5, SINGLE, 0)
    solver = ccik.Solver(robot, secondary=ccik.LeastBending())
    solver.solve(targets[0])
    start = time.perf_counter()
    for target in targets:
        solver.solve(target)
    out["single"] = {"solve_ms": (time.perf_counter() - start) / SINGLE * 1e3}
    print(json.dumps(out))


def run(src: str) -> dict[str, dict[str, float]]:
    """One worker with ``src`` first on ``PYTHONPATH``."""
    env = dict(os.environ, PYTHONPATH=src, NUMBA_NUM_THREADS=os.environ.get(
        "NUMBA_NUM_THREADS", "2"))
    done = subprocess.run([sys.executable, __file__, "--worker"], env=env, check=True,
                          capture_output=True, text=True)
    result: dict[str, dict[str, float]] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="/tmp/before-redundancy/src")
    parser.add_argument("--passes", type=int, default=3)
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker()
        return
    new_src = str(Path(__file__).resolve().parents[1] / "src")
    runs: dict[str, list[dict[str, dict[str, float]]]] = {"new": [], "base": []}

    def report() -> None:
        def med(label: str, case: str, key: str) -> float:
            return float(np.median([r[case][key] for r in runs[label]]))

        def ratio(case: str, key: str) -> float:
            return float(np.median([b[case][key] / a[case][key]
                                    for a, b in zip(runs["new"], runs["base"], strict=True)]))

        print(f"Redundancy resolution, {len(runs['new'])} paired pass(es) (medians), baseline "
              f"{args.baseline}\n")
        print("| case | targets | baseline ms/target | new ms/target | ratio | reduction "
              "baseline | reduction new | never higher | success |")
        print("|---|---|---|---|---|---|---|---|---|")
        for name, n, count in CASES:
            case = f"{name} n={n}"
            new = runs["new"][0][case]
            print(f"| {case} | {count} | {med('base', case, 'batch_ms'):.2f} | "
                  f"{med('new', case, 'batch_ms'):.3f} | {ratio(case, 'batch_ms'):.0f}x | "
                  f"{runs['base'][0][case]['reduction']:.1%} | {new['reduction']:.1%} | "
                  f"{bool(new['never_higher'])} | {new['success']:.1%} |")
        case = "LeastBending n=5"
        print(f"\nof which the plain solve_batch (n = 5): {med('new', case, 'plain_ms'):.3f} "
              f"ms/target (new checkout), {med('base', case, 'plain_ms'):.3f} (baseline)")
        print(f"Solver.solve one by one, LeastBending n = 5 ({SINGLE} targets): baseline "
              f"{med('base', 'single', 'solve_ms'):.2f} ms, new "
              f"{med('new', 'single', 'solve_ms'):.3f} ms per call "
              f"({ratio('single', 'solve_ms'):.0f}x)")

    for p in range(args.passes):
        order = [("new", new_src), ("base", args.baseline)]
        for label, src in order if p % 2 == 0 else order[::-1]:
            runs[label].append(run(src))
        print(f"pass {p + 1}/{args.passes} done", file=sys.stderr, flush=True)
        report()


if __name__ == "__main__":
    main()
