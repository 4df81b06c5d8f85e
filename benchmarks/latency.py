"""Latency tails of single calls and batch throughput: this tree against a baseline.

Two warm worker processes, one importing this tree's ``ccik`` and one a baseline
checkout's (``--baseline DIR``, its ``src`` on PYTHONPATH; its numba cache warmed
first), take turns (A B B A ...) on blocks of calls, so the machine's load falls on both
alike. Each process runs with default threads (numba's and ccik's defaults: every
core). Cases, one call timed at a time with ``time.perf_counter_ns``:

- ``fk``: ``Robot.fk`` of one configuration (n = 5);
- ``jacobian``: ``Robot.jacobian`` of one configuration;
- ``solve``: ``ccik.solve`` of one target (default method, from the straight start);
- ``step``: ``Solver.step`` along a smooth path (warm starts);

printed: p50 and p99 of each side [us] and p99 / p50 (the target: at most 3). Then the
paired batch throughput: ``solve_batch`` of 200 study targets (``--batch-targets``;
n = 5, lm) on 2 threads
(``--batch-threads``; ``--only-batch`` skips the single calls),
microseconds per solve, each side's median and the median of the paired ratios.
``--load`` starts one CPU-bound process per core beside the benchmark for its whole
run (a busy machine). Calls run back to back, or with ``--rate HZ`` as a control loop
makes them: each call starts on its tick and the process sleeps in between (on a loaded
machine, back-to-back calls share their core with a CPU-bound process in the scheduler's
slices of milliseconds, so a call of tens of microseconds is cut by a switch once every
few hundred calls, whatever the code).

    python benchmarks/latency.py --baseline /tmp/before-firstuse [--load] [--rate 1000]
        [--blocks 20]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks.side_by_side import Worker

HERE = Path(__file__).resolve().parents[1]
CASES = ("fk", "jacobian", "solve", "step")
CALLS = {"fk": 2000, "jacobian": 2000, "solve": 300, "step": 1000}


def worker() -> None:  # pragma: no cover - runs in a subprocess
    import time

    import ccik
    from ccik.bench.measure import study_targets

    n = 5
    robot = ccik.Robot(np.ones(n))
    rng = np.random.default_rng(0)
    kappa = rng.uniform(0.1, 1.0, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    s = np.linspace(0.0, 1.0, 1001)[:, None]
    path = robot.fk(kappa * (0.5 + 0.5 * s), phi + 0.3 * s)
    target = path[500]
    solver = ccik.Solver(robot)
    batch_robot, batch_targets = study_targets(n, int(os.environ["CCIK_BENCH_BATCH"]), 0)
    tick = [0]

    def call(case: str) -> None:
        if case == "fk":
            robot.fk(kappa, phi)
        elif case == "jacobian":
            robot.jacobian(kappa, phi)
        elif case == "solve":
            ccik.solve(robot, target)
        else:
            solver.step(path[tick[0] % len(path)])
            tick[0] += 1

    for case in CASES:  # warm: compiled or loaded from the cache
        for _ in range(20):
            call(case)
    ccik.solve_batch(batch_robot, batch_targets, "lm", threads=2)
    print(json.dumps("ready"), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        case = request["case"]
        if case == "batch":
            # untimed first: the other side's numba OpenMP threads spin for a while after
            # its batch and would slow this one's first batch (a bias against the second)
            for _ in range(3):
                ccik.solve_batch(batch_robot, batch_targets, "lm", threads=request["threads"])
            start = time.perf_counter()
            ccik.solve_batch(batch_robot, batch_targets, "lm", threads=request["threads"])
            print(json.dumps(1e6 * (time.perf_counter() - start) / len(batch_targets)),
                  flush=True)
            continue
        times = []
        clock = time.perf_counter_ns
        period = request["period_ns"]
        tick_at = clock()
        for _ in range(request["calls"]):
            if period:  # a control loop: each call starts on its tick
                tick_at += period
                wait = tick_at - clock()
                if wait > 0:
                    time.sleep(wait / 1e9)
            t0 = clock()
            call(case)
            times.append(clock() - t0)
        print(json.dumps(times), flush=True)


def burn() -> None:  # pragma: no cover - a CPU-bound load process
    x = 0
    while True:
        x = (x * 1103515245 + 12345) % 2147483648


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, required="--worker" not in sys.argv
                        and "--burn" not in sys.argv)
    parser.add_argument("--load", action="store_true",
                        help="one CPU-bound process per core beside the benchmark")
    parser.add_argument("--blocks", type=int, default=20, help="blocks per case and side")
    parser.add_argument("--rate", type=float, default=0.0,
                        help="calls per second, as a control loop makes them (each call "
                             "starts on its tick, sleeping between); 0: back to back")
    parser.add_argument("--batch-threads", type=int, default=2)
    parser.add_argument("--batch-targets", type=int, default=200)
    parser.add_argument("--only-batch", action="store_true", help="skip the single calls")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--burn", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    for flag, value in (("--blocks", args.blocks), ("--batch-threads", args.batch_threads),
                        ("--batch-targets", args.batch_targets)):
        if value < 1:
            parser.error(f"{flag} must be at least 1; got {value}")
    if not 0 <= args.rate <= 1e6:
        parser.error(f"--rate must be in [0, 1e6] calls per second; got {args.rate}")
    if args.worker:
        worker()
        return
    if args.burn:
        burn()
        return
    sides = {"baseline": args.baseline.resolve() / "src", "new": HERE / "src"}
    env = {**os.environ, "CCIK_BENCH_BATCH": str(args.batch_targets)}
    workers = {side: Worker(__file__, src, env) for side, src in sides.items()}
    for w in workers.values():
        assert w.proc.stdout is not None
        json.loads(w.proc.stdout.readline())  # ready: compiled and warm
    load = []
    if args.load:
        load = [subprocess.Popen([sys.executable, __file__, "--burn"])
                for _ in range(os.cpu_count() or 1)]
    period_ns = int(1e9 / args.rate) if args.rate > 0 else 0
    # paced: fewer calls per block, so a block takes about a second
    calls = {c: min(k, max(50, int(args.rate))) if period_ns else k for c, k in CALLS.items()}
    try:
        samples: dict[str, dict[str, list[int]]] = {s: {c: [] for c in CASES} for s in sides}
        ratios: list[float] = []
        batch: dict[str, list[float]] = {s: [] for s in sides}
        for b in range(args.blocks):
            order = list(sides) if b % 2 == 0 else list(reversed(sides))
            for case in () if args.only_batch else CASES:
                for side in order:
                    samples[side][case] += workers[side].ask(
                        {"case": case, "calls": calls[case], "period_ns": period_ns})
            got = {side: workers[side].ask({"case": "batch", "threads": args.batch_threads})
                   for side in order}
            for side in sides:
                batch[side].append(got[side])
            ratios.append(got["new"] / got["baseline"])
    finally:
        for p in load:
            p.kill()
            p.wait()
        for w in workers.values():
            w.close()
    pace = f", {args.rate:g} calls/s" if period_ns else ", back to back"
    print(f"single calls, default threads{', loaded machine' if args.load else ''}{pace} [us]")
    print(f"{'case':10} {'side':9} {'p50':>9} {'p99':>9} {'p99/p50':>8}")
    for case in () if args.only_batch else CASES:
        for side in sides:
            t = np.array(samples[side][case]) / 1000.0
            p50, p99 = np.percentile(t, 50), np.percentile(t, 99)
            print(f"{case:10} {side:9} {p50:9.1f} {p99:9.1f} {p99 / p50:8.2f}")
    print()
    print(f"solve_batch, {args.batch_targets} targets n = 5 lm, threads={args.batch_threads} "
          "[us per solve]: "
          f"baseline {statistics.median(batch['baseline']):.1f}, "
          f"new {statistics.median(batch['new']):.1f}, paired new/baseline median "
          f"{statistics.median(ratios):.3f} (IQR {np.percentile(ratios, 25):.3f}-"
          f"{np.percentile(ratios, 75):.3f})")


if __name__ == "__main__":
    main()
