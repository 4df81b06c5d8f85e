"""Where the first solve's compile time goes: per kernel function, from a cold cache.

A fresh process with an empty ``NUMBA_CACHE_DIR`` records numba's own compile events
(``numba:compile``, one per compiled function, nested as the calls are; ``numba:llvm_lock``,
LLVM's optimisation and code generation) around the first ``ccik.solve`` of a robot of
``--segments`` segments with ``--method`` (``--limits``: tendons with limits). Printed:
the total, the LLVM share, then the functions by exclusive time (their own typing,
lowering and LLVM, without the functions they compile in turn), with their inclusive
time and how many specialisations each compiled (more than one: the same code compiled
again for other argument types, for example a literal constant).

    python benchmarks/compile_profile.py [--method auto] [--segments 3] [--limits] [--top 25]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

PROBE = r"""
import collections, json, sys, time
import numpy as np
from numba.core import event
compiles, llvm = event.RecordingListener(), event.RecordingListener()
event.register("numba:compile", compiles)
event.register("numba:llvm_lock", llvm)
import ccik
method, n, limits = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
extra = dict(max_bending=np.pi / 2, actuators=ccik.Tendons(0.01, limits=(-0.02, 0.02))) \
    if limits else {}
robot = ccik.Robot(np.full(n, 0.1), **extra)
target = robot.fk(np.full(n, 3.0), np.linspace(0.0, 1.0, n))
start = time.perf_counter()
ccik.solve(robot, target, method)
total = time.perf_counter() - start

def name(e):
    f = e.data["dispatcher"].py_func
    return f"{f.__module__.removeprefix('ccik._kernels.')}.{f.__name__}"

events = sorted([(t, "c", e) for t, e in compiles.buffer] + [(t, "l", e) for t, e in llvm.buffer],
                key=lambda item: item[0])
stack, rows, llvm_total, opened = [], {}, 0.0, None
for t, kind, e in events:
    if kind == "l":
        if e.is_start:
            opened = t
        else:
            llvm_total += t - opened
            if stack:
                stack[-1][3] += t - opened
        continue
    if e.is_start:
        stack.append([name(e), t, 0.0, 0.0])
        continue
    key, t0, children, own_llvm = stack.pop()
    row = rows.setdefault(key, [0.0, 0.0, 0.0, 0])
    row[0] += (t - t0) - children
    row[1] += t - t0
    row[2] += own_llvm
    row[3] += 1
    if stack:
        stack[-1][2] += t - t0
print(json.dumps({"total": total, "llvm": llvm_total, "rows": rows}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--method", default="auto")
    parser.add_argument("--segments", type=int, default=3)
    parser.add_argument("--limits", action="store_true", help="tendons with limits")
    parser.add_argument("--top", type=int, default=25, help="functions listed")
    parser.add_argument("--src", type=Path, default=HERE / "src",
                        help="the ccik source tree to profile (another checkout's src)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(args.src), "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", PROBE, args.method, str(args.segments),
                              "1" if args.limits else "0"], env=env, capture_output=True,
                             text=True, check=True)
    data = json.loads(out.stdout.strip().splitlines()[-1])
    rows = sorted(data["rows"].items(), key=lambda item: -item[1][0])
    again = [key for key, row in rows if row[3] > 1 and not key.startswith("numba.")]
    print(f"first ccik.solve ({args.method}, n = {args.segments}, "
          f"{'limits' if args.limits else 'no limits'}) from a cold cache: "
          f"{data['total']:.1f} s, of which LLVM {data['llvm']:.1f} s; "
          f"{len(rows)} functions, {sum(r[3] for _, r in rows)} compiles")
    print(f"{'exclusive s':>11} {'inclusive s':>11} {'LLVM s':>7} {'compiles':>8}  function")
    for key, (own, inclusive, llvm, count) in rows[:args.top]:
        print(f"{own:11.2f} {inclusive:11.2f} {llvm:7.2f} {count:8d}  {key}")
    if again:
        print("compiled more than once (other argument types): " + ", ".join(again))


if __name__ == "__main__":
    main()
