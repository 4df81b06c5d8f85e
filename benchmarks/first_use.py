"""First use from a cold cache: this tree against a baseline checkout, side by side.

Each measurement is a fresh process with an empty ``NUMBA_CACHE_DIR`` (nothing compiled,
nothing cached), importing ``ccik`` from this tree's ``src`` or from the baseline's
(``--baseline DIR``, a checkout whose ``src`` goes on PYTHONPATH, e.g.
``git worktree add --detach /tmp/before-firstuse main``). Measured in it, one after the
other: ``import ccik`` and the first ``ccik.solve`` (the default method, a 3-segment
robot), then the first ``ccik.solve_batch`` of 8 targets after it, then the first
``Robot.fk``/``jacobian`` of a batch (already compiled by then or not, depending on
the side). With ``--study``, the first ``ccik study`` of the smallest run (one group of
five trials at n = 3, every method) in another fresh process with an empty cache.
In each of ``--repeats`` rounds the two sides run at the same time, one process each
(so the machine's load falls on both alike; ``--one-at-a-time`` runs them in turn);
printed: each figure per side (the median over the rounds), and this tree over the
baseline.

    python benchmarks/first_use.py --baseline /tmp/before-firstuse [--repeats 1] [--study]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

PROBE = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import ccik
robot = ccik.Robot(np.ones(3))
target = np.array([[0.87, -0.12, 0.48, 0.9], [0.21, 0.97, -0.13, 0.4],
                   [-0.45, 0.21, 0.87, 2.6], [0.0, 0.0, 0.0, 1.0]])
target[:3, :3] = np.linalg.qr(target[:3, :3])[0]
target[:3, :3] *= np.sign(np.linalg.det(target[:3, :3]))
t1 = time.perf_counter()
ccik.solve(robot, target)
t2 = time.perf_counter()
ccik.solve_batch(robot, np.stack([target] * 8))
t3 = time.perf_counter()
robot.fk(np.full((4096, 3), 0.1), np.zeros((4096, 3)))
robot.jacobian(np.full((4096, 3), 0.1), np.zeros((4096, 3)))
t4 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "solve": t2 - t0, "batch": t3 - t2, "kinematics": t4 - t3}))
"""


def probe(src: Path) -> dict[str, float]:
    """The first-use times of one fresh process importing ccik from ``src``."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                             text=True, check=True)
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def study(src: Path) -> float:
    """Seconds of the smallest ``ccik study`` in a fresh process with an empty cache."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": cache}
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import sys; from ccik.cli.main import main; "
                        "sys.exit(main())", "study", "--groups", "1", "--trials", "5",
                        "--segments", "3", "--out", str(Path(out) / "run")], env=env,
                       capture_output=True, text=True, check=True)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required=True,
                        help="a checkout to compare against (its src goes on PYTHONPATH)")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--study", action="store_true", help="also the first ccik study")
    parser.add_argument("--one-at-a-time", action="store_true",
                        help="run the sides in turn rather than at the same time")
    args = parser.parse_args()
    sides = {"baseline": args.baseline.resolve() / "src", "new": HERE / "src"}
    runs: dict[str, list[dict[str, float]]] = {side: [] for side in sides}

    def measure(src: Path) -> dict[str, float]:
        got = probe(src)
        if args.study:
            got["study"] = study(src)
        return got

    for r in range(args.repeats):
        with ThreadPoolExecutor(1 if args.one_at_a_time else len(sides)) as pool:
            found = dict(zip(sides, pool.map(measure, sides.values()), strict=True))
        for side, got in found.items():
            runs[side].append(got)
            print(f"round {r + 1} {side}: " + ", ".join(f"{k} {v:.1f} s"
                                                        for k, v in got.items()), flush=True)
    print()
    print(f"{'first use (cold cache) [s]':34} {'baseline':>9} {'new':>9} {'new/base':>9}")
    rows = [("import ccik + first ccik.solve", "solve"), ("first solve_batch after it", "batch"),
            ("first fk + jacobian of a batch", "kinematics")]
    if args.study:
        rows.append(("first ccik study (smallest)", "study"))
    for label, key in rows:
        base = statistics.median(run[key] for run in runs["baseline"])
        new = statistics.median(run[key] for run in runs["new"])
        print(f"{label:34} {base:9.1f} {new:9.1f} {new / base:9.2f}")
    for side in sides:
        solve = statistics.median(run["solve"] for run in runs[side])
        batch = statistics.median(run["batch"] for run in runs[side])
        print(f"{side}: the first solve_batch adds {100 * batch / solve:.0f} % to the first solve")


if __name__ == "__main__":
    main()
