"""``ccik bench``: speed of the compiled engine, side by side with a plain NumPy loop."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import numba
import tyro
from rich.table import Table

import ccik
from ccik._console import wide_console
from ccik._validation import int_option
from ccik.bench import measure
from ccik.cli.arguments import writable_output
from ccik.errors import InvalidOptionError
from ccik.study.protocol import MAX_SEGMENTS


def bench(segments: tuple[int, ...] = (2, 3, 4, 5, 6, 7),
          methods: tuple[str, ...] = (),
          targets: int = 1000,
          baseline_targets: int = 8,
          scaling_targets: int = 10_000,
          seed: int = 0,
          cold: bool = True,
          out: Annotated[Path | None, tyro.conf.arg(help="also write the figures as JSON")] = None,
          ) -> None:
    """Microseconds per IK iteration per core of the compiled kernel and of a NumPy loop.

    Args:
        segments: robots to measure (unit segment lengths).
        methods: methods to measure (default: every registered method).
        targets: seeded study targets per (n, method) for the kernel timing.
        baseline_targets: first targets of the same batch solved by the NumPy baseline.
        scaling_targets: batch size of the 1-vs-2-thread and memory measurements (n = 7).
        seed: seed of the targets.
        cold: also time a cold numba cache and a warm start in fresh processes.
        out: write every figure to this JSON file.
    """
    _check_options(segments, targets, baseline_targets, scaling_targets, seed, out)
    console = wide_console(110)
    names = methods or ccik.method_names()
    for name in names:
        ccik.get_method(name)
    threads = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    record: dict[str, object] = {"threads_available": threads}

    table = Table(title="Microseconds per IK iteration per core (one thread; best of 3 for "
                        "both), study targets theta ~ U(0, pi/2), straight start, 500 "
                        "iterations")
    for col in ("n", "method", "kernel us/it", "NumPy us/it", "speed-up",
                "same iterations", "success @1e-8"):
        table.add_column(col, justify="right")
    rows = []
    with console.status("timing the kernel and the NumPy baseline..."):
        for n in segments:
            robot, batch = measure.study_targets(n, targets, seed)
            for name in names:
                k = measure.time_kernel(robot, batch, name)
                b = measure.time_baseline(robot, batch[:baseline_targets], name)
                rows.append({"n": n, "method": name, "kernel": dataclasses.asdict(k),
                             "baseline": dataclasses.asdict(b)})
                table.add_row(str(n), name, f"{k.us_per_iteration:.2f}",
                              f"{b.us_per_iteration:.0f}",
                              f"{b.us_per_iteration / k.us_per_iteration:.0f}x",
                              f"{b.same_iterations}/{b.targets}", f"{100 * k.success_rate:.1f}%")
    console.print(table)
    record["per_iteration"] = rows
    cost = {(r["n"], r["method"]): r["kernel"]["us_per_iteration"] for r in rows}  # type: ignore[index]
    if "vvl" in names:
        for name in names:
            if name == "vvl":
                continue
            ratios = ", ".join(f"n = {n}: {cost[(n, name)] / cost[(n, 'vvl')]:.2f}"
                               for n in segments)
            console.print(f"{name} cost per iteration relative to vvl: {ratios}", markup=False)

    n_big = max(segments)
    method_big = "vvl" if "vvl" in names else names[0]
    robot, batch = measure.study_targets(n_big, scaling_targets, seed + 1)
    with console.status(f"thread scaling and memory on {scaling_targets} targets..."):
        scaling = measure.thread_scaling(robot, batch, method_big)
        memory = measure.memory_use(robot, batch, method_big)
    console.print(f"\nThread scaling, n = {n_big}, {method_big}, {scaling.targets} targets: "
                  f"1 thread {scaling.seconds_1:.2f} s, 2 threads {scaling.seconds_2:.2f} s, "
                  f"speed-up {scaling.speedup:.2f}x", markup=False)
    console.print(f"Peak traced memory of that batch: {memory.peak_bytes / 1e6:.1f} MB "
                  f"({memory.bytes_per_target:.0f} bytes per target); with history "
                  f"{memory.peak_bytes_with_history / 1e6:.0f} MB", markup=False)
    record["thread_scaling"] = {**dataclasses.asdict(scaling), "speedup": scaling.speedup}
    record["memory"] = dataclasses.asdict(memory)

    robot4, batch4 = measure.study_targets(4, 200, seed + 2)
    singles: list[dict[str, object]] = []
    for name in names:
        try:
            single = measure.single_solve(robot4, batch4, name)
        except RuntimeError as exc:
            console.print(str(exc), markup=False)
            continue
        console.print(f"ccik.solve, one typical converging 4-segment target ({name}, median "
                      f"{single.iterations} iterations): {single.microseconds:.0f} us in total",
                      markup=False)
        singles.append(dataclasses.asdict(single))
    record["single_solve"] = singles

    if cold:
        with console.status("compiling with an empty numba cache in a fresh process..."):
            start = measure.cold_start()
        console.print(f"Cold numba cache: {start.compile_seconds:.1f} s to import, compile and "
                      f"solve (announced: {'yes' if start.announced else 'no'}); new process "
                      f"with the cache: import + first solve {start.warm_seconds:.2f} s",
                      markup=False)
        record["cold_start"] = dataclasses.asdict(start)
    if out is not None:
        try:
            out.write_text(json.dumps(record, indent=2))
        except OSError as exc:
            raise InvalidOptionError(f"--out {out}: cannot write it ({exc.strerror or exc})") \
                from exc
        console.print(f"figures written to {out}", markup=False)


MAX_TARGETS = 10_000_000
"""Largest batch of a timing (a batch of n = 7 takes about 1 kB per target)."""


def _check_options(segments: tuple[int, ...], targets: int, baseline_targets: int,
                   scaling_targets: int, seed: int, out: Path | None) -> None:
    """Every numeric flag in its range and --out writable, before anything runs."""
    if not segments:
        raise InvalidOptionError("--segments needs at least one segment count")
    for n in segments:
        int_option(n, "--segments entry", low=1, high=MAX_SEGMENTS)
    int_option(targets, "--targets", low=1, high=MAX_TARGETS)
    int_option(baseline_targets, "--baseline-targets", low=1, high=targets,
               why=" (the first targets of the kernel's batch, --targets)")
    int_option(scaling_targets, "--scaling-targets", low=2, high=MAX_TARGETS,
               why=" (about 1 kB of memory per target)")
    int_option(seed, "--seed", low=0)
    if out is not None:
        writable_output(out, "--out")


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and run the benchmark."""
    tyro.cli(bench, args=list(argv), prog=prog)
    return 0
