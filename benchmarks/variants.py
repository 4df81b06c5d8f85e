"""The solver's compiled variants on the same problems: cost per iteration of lm.

lm solves the targets of ``benchmarks/limits.py``'s tendon rows (2,000 per n, seed 0)
through each compiled variant of the solver (:mod:`ccik._kernels.solve.variants`) that
can run it: on the robot without limits, the lean variant (no limits, lm's steps only),
the variant with limit code (not used) and the general one (every method's steps); on the
tendon robot, its own variant and the general one. Best of ``--repeats`` timings of each
batch, one thread, timed in turns; printed: microseconds per iteration and the ratio to
the lean variant on the robot without limits. Every variant takes the same iterations
(checked: the results are bitwise equal, ``tests/test_variants.py``).

    python benchmarks/variants.py [--n 5 7] [--targets 2000] [--repeats 20]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.limits import robots, targets_for
from ccik.solvers.engine import Engine
from ccik.solvers.methods import get_method
from ccik.solvers.options import SolveOptions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[5, 7])
    parser.add_argument("--targets", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    lm = get_method("lm")
    options = SolveOptions()
    print("| n | robot | variant (limited, paper, scene) | us/it | ratio to the lean variant |")
    print("| --- | --- | --- | --- | --- |")
    for n in args.n:
        tendons, free = robots(n)["tendons +-12 mm"]
        targets = targets_for(tendons, n, args.targets)
        engines = {
            ("without limits", "its own"): Engine(free, lm, options),
            ("without limits", "limited"): Engine(free, lm, options, variant=(True, None, None)),
            ("without limits", "general"): Engine(free, lm, options, variant=(True, True, None)),
            ("tendons", "its own"): Engine(tendons, lm, options),
            ("tendons", "general"): Engine(tendons, lm, options, variant=(True, True, None)),
        }
        TD = engines["without limits", "its own"].targets(targets)
        best = dict.fromkeys(engines, np.inf)
        iterations: dict[tuple[str, str], int] = {}
        for _ in range(args.repeats):
            for key, engine in engines.items():
                start = time.perf_counter()
                result = engine.solve_batch(TD, None, None, False, 1)
                best[key] = min(best[key], time.perf_counter() - start)
                iterations[key] = int(result.iterations.sum())
        lean = best["without limits", "its own"] / iterations["without limits", "its own"]
        for key, engine in engines.items():
            per = best[key] / iterations[key]
            print(f"| {n} | {key[0]} | {key[1]} {engine.variant} | {per * 1e6:.3f} | "
                  f"{per / lean:.2f} |", flush=True)


if __name__ == "__main__":
    main()
