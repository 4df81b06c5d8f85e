"""Where a scene solve's time goes inside the compiled kernel, function by function.

numba's compiled code has no symbols a profiler can see, so this runs the solves of one
row of ``benchmarks/scene.py`` (``--n`` segments, ``--spheres`` spheres, 200 targets,
each solved ``--passes`` times from the straight start) in a child process under Linux
``perf record`` (``-k CLOCK_MONOTONIC``), with an empty ``NUMBA_CACHE_DIR`` so that every
kernel is compiled afresh and its object code is at hand. After the passes the child
writes ``/tmp/perf-<pid>.map``: each compiled function's address (numba's
``get_pointer_to_function``) and size (``nm -S`` on its object code), which is how
``perf report`` names code it did not load from a file. Printed: the share of the
samples taken during the passes (not the compile) by function, numba's name mangling
cut to ``module.function``. A function inlined into its caller (``inline="always"``,
or by LLVM) counts as the caller's. ``--free`` profiles the same solves without the
scene.

    python benchmarks/kernel_profile.py [--n 3] [--spheres 10] [--passes 300] [--top 30]
                                        [--free]

Needs ``perf`` and ``nm`` (Debian: linux-perf, binutils) and minutes for the compile.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

CHILD = r"""
import os, subprocess, sys, tempfile, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import ccik
from numba.core.registry import CPUDispatcher
from benchmarks.scene import RADIUS, hidden_configurations, scene_around
from ccik.solvers.engine import START_STRAIGHT

n, spheres, passes, free = int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "1"
robot = ccik.Robot(np.ones(n), radius=RADIUS)
rng = np.random.default_rng(np.random.SeedSequence(0, spawn_key=(n, spheres)))
kappa, phi = hidden_configurations(rng, 200, n)
poses = robot.fk(kappa, phi)
engines = []
for k in range(200):
    scene = scene_around(robot, kappa[k], phi[k], np.ones(n), spheres, rng)
    solver = ccik.Solver(robot, scene=None if free else scene)
    solver.solve(poses[k])  # compiled here
    engines.append(solver._engine)
start = time.monotonic()
for _ in range(passes):
    for k in range(200):
        engines[k].put_target(poses[k])
        engines[k].run(START_STRAIGHT)
end = time.monotonic()
rows = set()
for name, module in list(sys.modules.items()):
    if not name.startswith("ccik"):
        continue
    for attr in dir(module):
        dispatcher = getattr(module, attr)
        if not isinstance(dispatcher, CPUDispatcher):
            continue
        for result in dispatcher.overloads.values():
            library = result.library
            try:
                code = library._get_compiled_object()
            except RuntimeError:  # loaded from a cache: no object code
                continue
            with tempfile.NamedTemporaryFile(suffix=".o") as f:
                f.write(code)
                f.flush()
                listing = subprocess.run(["nm", "-S", "--defined-only", f.name],
                                         capture_output=True, text=True).stdout
            for line in listing.splitlines():
                parts = line.split()
                if len(parts) == 4 and parts[2] in "tT":
                    try:
                        address = library.get_pointer_to_function(parts[3])
                    except Exception:
                        continue
                    if address:
                        rows.add((address, int(parts[1], 16), parts[3]))
with open(f"/tmp/perf-{os.getpid()}.map", "w") as f:
    for address, size, symbol in sorted(rows):
        f.write(f"{address:x} {size:x} {symbol}\n")
print(f"WINDOW {start:.6f} {end:.6f}", flush=True)
"""

def readable(symbol: str) -> str:
    """``module.function`` of a numba symbol: the last two names of its nested name
    (``_ZN4ccik8_kernels5solve10collisions10clearancesB...``: length-prefixed names up
    to the first that is not), else the symbol as it is."""
    if not symbol.startswith("_ZN"):
        return symbol
    names, at = [], 3
    while at < len(symbol) and symbol[at].isdigit():
        digits = re.match(r"\d+", symbol[at:])
        assert digits is not None
        width = int(digits.group())
        at += len(digits.group())
        names.append(symbol[at:at + width])
        at += width
    return ".".join(names[-2:]) if names else symbol


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=3)
    parser.add_argument("--spheres", type=int, default=10)
    parser.add_argument("--passes", type=int, default=300)
    parser.add_argument("--top", type=int, default=30)
    parser.add_argument("--free", action="store_true", help="the same solves without the scene")
    args = parser.parse_args()
    for tool in ("perf", "nm"):
        if shutil.which(tool) is None:
            sys.exit(f"kernel_profile: needs `{tool}` on PATH (Debian: linux-perf, binutils)")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"))
        child = subprocess.run(
            ["perf", "record", "-q", "-k", "CLOCK_MONOTONIC", "-F", "2000", "-o", data,
             sys.executable, "-c", CHILD, str(HERE), str(args.n), str(args.spheres),
             str(args.passes), "1" if args.free else "0"],
            env=env, capture_output=True, text=True)
        window = [line for line in child.stdout.splitlines() if line.startswith("WINDOW")]
        if child.returncode != 0 or not window:
            sys.exit(f"kernel_profile: the profiled run failed:\n{child.stderr[-2000:]}")
        _, start, end = window[0].split()
        report = subprocess.run(
            ["perf", "report", "-i", data, "--time", f"{start},{end}", "--no-children",
             "--sort", "sym", "--stdio", "-q"], capture_output=True, text=True).stdout
    shares: dict[str, float] = {}
    for line in report.splitlines():
        fields = line.split()
        if len(fields) >= 3 and fields[0].endswith("%"):
            name = readable(fields[-1])
            shares[name] = shares.get(name, 0.0) + float(fields[0].rstrip("%"))
    what = "without the scene" if args.free else f"{args.spheres} spheres"
    print(f"n = {args.n}, {what}, {args.passes} passes of 200 solves "
          f"({float(end) - float(start):.1f} s): share of the samples by function")
    for name, share in sorted(shares.items(), key=lambda item: -item[1])[:args.top]:
        print(f"{share:6.2f}%  {name}")


if __name__ == "__main__":
    main()
