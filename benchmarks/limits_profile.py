"""Where the actuator limits' cost per iteration goes (tendon robot of benchmarks/limits.py).

1. The per-iteration check of the displacements (``enforce_limits`` on an iterate that
   stays within the limits: clamping, the movement bound, the displacements it cannot
   skip), timed in isolation: lm's recorded iterates of the benchmark's targets replayed
   through it in a small compiled loop, minus the same loop without the call.
2. The per-target cost outside the iterations: targets at the straight pose (solved at
   iteration 0), kernel (``solve_parallel``) and the whole ``solve_batch`` (with the
   result's actuator lengths), for the tendon robot, the robot with its bending limit
   only and the unlimited robot. ``benchmarks/limits.py`` divides a batch's time by its
   iterations, so this per-target cost is part of its cost per iteration.

    python benchmarks/limits_profile.py [--n 2 4 7] [--targets 300] [--repeats 30]
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ccik
import ccik.solvers.engine as engine_module
from benchmarks.limits import robots, targets_for
from ccik._kernels.solve.limits import LimitArrays, enforce_limits, enforce_limits_afresh
from ccik._kernels.solve.params import PARAM_LENGTH_UNIT
from ccik._kernels.solve.workspace import LimitScratch

KERNEL = "_solve_flat"  # the engine's kernel, timed in place (every call of a batch)
ANNOUNCE = "compiling"


@njit(cache=False)
def _replay(xs, starts, L, limits, scratch, call):
    """Every recorded step ``xs[k] -> xs[k + 1]`` of every run through ``enforce_limits``
    (``call``) or only copied (not ``call``); returns how many ended on a bound."""
    n = L.shape[0]
    x = np.empty(3 * n)
    on_bound = 0
    for t in range(starts.shape[0] - 1):
        a, b = starts[t], starts[t + 1]
        for j in range(3 * n):
            x[j] = xs[a, j]
        if call:
            enforce_limits_afresh(x, x, L, limits, scratch)
        for k in range(a, b - 1):
            for j in range(3 * n):
                x[j] = xs[k + 1, j]
            if call and enforce_limits(x, xs[k], L, limits, scratch):
                on_bound += 1
    return on_bound


def check_cost(n: int, count: int, repeats: int) -> tuple[float, int]:
    """ns per step of the displacement check on lm's iterates, and the steps replayed."""
    robot = robots(n)["tendons +-12 mm"][0]
    solver = ccik.Solver(robot)
    _, params, _, seg, matrix, bounds, gram, _ = solver._engine.settings
    u = params[PARAM_LENGTH_UNIT]
    runs = []
    for target in targets_for(robot, n, count):
        h = solver.solve(target, history=True).history
        assert h is not None
        runs.append(np.hstack([h.kappa * u, h.phi, h.lengths / u]))
    xs = np.vstack(runs)
    starts = np.concatenate([[0], np.cumsum([len(r) for r in runs])])
    K = matrix.shape[0]
    m = 3 * n
    scratch = LimitScratch(np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m), np.zeros(m),
                           np.zeros(K), np.zeros(K), np.zeros(n + 1), np.zeros(m),
                           np.zeros((K, m)), np.zeros(K))
    args = (xs, starts, robot.lengths / u, LimitArrays(seg, matrix, bounds, gram), scratch)
    best = [np.inf, np.inf]
    for _ in range(repeats):
        for k, call in enumerate((True, False)):
            t = time.perf_counter()
            _replay(*args, call)
            best[k] = min(best[k], time.perf_counter() - t)
    return (best[0] - best[1]) / len(xs) * 1e9, len(xs)


def per_target(n: int, repeats: int) -> dict[str, tuple[float, float]]:
    """us per straight target (0 iterations): (kernel, whole solve_batch) per robot."""
    L = np.full(n, 0.1)
    tendons, free = robots(n)["tendons +-12 mm"]
    cases = {"tendons": tendons, "bending only": ccik.Robot(L, max_bending=np.pi / 2),
             "unlimited": free}
    targets = np.repeat(free.fk(np.zeros(n), np.zeros(n))[None], 2000, axis=0)
    kernel = vars(engine_module)[KERNEL]
    spent = [0.0]  # the kernel's time within one solve_batch (all its calls)
    best_kernel = dict.fromkeys(cases, np.inf)

    def timed(*args: Any) -> Any:
        t = time.perf_counter()
        result = kernel(*args)
        spent[0] += time.perf_counter() - t
        return result

    best_total = dict.fromkeys(cases, np.inf)
    for robot in cases.values():
        ccik.solve_batch(robot, targets, threads=1)
    announce = vars(engine_module)[ANNOUNCE]
    setattr(engine_module, KERNEL, timed)
    setattr(engine_module, ANNOUNCE,  # it reads the kernel's cache
            lambda *args: contextlib.nullcontext())
    try:
        for _ in range(repeats):
            for name, robot in cases.items():
                spent[0] = 0.0
                t = time.perf_counter()
                ccik.solve_batch(robot, targets, threads=1)
                best_total[name] = min(best_total[name], time.perf_counter() - t)
                best_kernel[name] = min(best_kernel[name], spent[0])
    finally:
        setattr(engine_module, KERNEL, kernel)
        setattr(engine_module, ANNOUNCE, announce)
    return {name: (best_kernel[name] / len(targets) * 1e6, best_total[name] / len(targets) * 1e6)
            for name in cases}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[2, 4, 7])
    parser.add_argument("--targets", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=30)
    args = parser.parse_args()
    print("| n | steps replayed | displacement check [ns/step] | per straight target, "
          "kernel / solve_batch [us]: tendons | bending only | unlimited |")
    print("| --- " * 6 + "|")
    for n in args.n:
        ns, steps = check_cost(n, args.targets, args.repeats)
        cells = " | ".join(f"{k:.2f} / {t:.2f}" for k, t in per_target(n, args.repeats).values())
        print(f"| {n} | {steps} | {ns:.0f} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
