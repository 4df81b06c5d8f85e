"""The fault campaign of issue 26: inject faults, count what ccik does with them.

    python benchmarks/fault_campaign.py [--quick] [--only 1 3] [--out DIR] [--jobs 2]

Five categories, each case in a child process with a deadline (a case that has not
finished after ``--hang`` seconds, 120 by default, is a hang):

1. CLI input: every subcommand with bad numbers, paths, robot files and edited
   ``protocol.json`` / ``sweep.json`` records (``fault_cases/cli_inputs.py``);
2. API input: the public API with bad values, magnitudes and near-rotations
   (``fault_cases/api_inputs.py``);
3. wrong successes: random solves whose success is checked independently
   (``fault_cases/wrong_successes.py``);
4. stored data: flipped bits, lost checksums, truncated and swapped chunks, SIGKILL and
   concurrent runs (``fault_cases/stored_data.py``);
5. threads: one ``ccik.Solver`` shared by several threads (``fault_cases/threads.py``).

Each module's docstring states its rule for each outcome. The campaign prints a table
(cases, tracebacks, silent acceptances, wrong successes, changed data adopted, hangs, other
faults, notes per category) and the distinct faults (cases grouped by what failed and how,
with the variants that show it), one line each with a command that reproduces it, and
writes ``DIR/faults.json`` (default ``results/fault-campaign``) with every failing case
and ``DIR/outcomes.jsonl`` with every case and its time; the inputs of failing cases stay
in ``DIR/inputs`` and ``DIR/kept``. Seeded: the same code gives the same cases.

``--quick`` runs a seeded part of each category (under a minute on two cores, hangs
aside); ``--match TEXT`` only the CLI and API cases whose family holds TEXT; ``--exec``
runs command lines as fresh ``python -m ccik.cli.main`` processes instead of forks of
this one (slower; the same outcomes); ``--replay ID`` runs one API (``api-...``) or
wrong-success (``ws-...``) case in this process and prints its script and what it does.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks.fault_cases import (  # noqa: E402
    api_inputs,
    cli_inputs,
    stored_data,
    threads,
    wrong_successes,
)
from benchmarks.fault_cases.context import Context  # noqa: E402
from benchmarks.fault_cases.forking import Finished, Job, check_fork_safe, run_jobs  # noqa: E402
from benchmarks.fault_cases.outcome import Outcome, distinct, table  # noqa: E402
from benchmarks.fault_cases.workspace import Workspace  # noqa: E402

CATEGORIES = {
    1: (cli_inputs.CATEGORY, lambda ctx: run_cli(ctx)),
    2: (api_inputs.CATEGORY, api_inputs.run),
    3: (wrong_successes.CATEGORY, wrong_successes.run),
    4: (stored_data.CATEGORY, stored_data.run),
    5: (threads.CATEGORY, threads.run),
}


def preload() -> None:
    """Import what the children run and load the serial kernels, so that a fork starts
    warm. Never a parallel kernel (see :mod:`benchmarks.fault_cases.forking`)."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np

    import ccik
    import ccik.cli.bench
    import ccik.cli.demo
    import ccik.cli.main
    import ccik.cli.report
    import ccik.cli.solve
    import ccik.cli.study
    import ccik.cli.sweep
    import ccik.cli.view
    import ccik.report.animation
    import ccik.report.sweep
    import ccik.report.writer

    with contextlib.suppress(ImportError):  # the extra ccik[view]
        import ccik.view.app
    robot = ccik.Robot([1.0, 1.0])
    for method in ccik.method_names():
        for task in ("pose", "position", "pointing"):
            ccik.solve(robot, np.eye(4), method, ccik.SolveOptions(task=task, max_iter=5))


def base_runs(ws: Workspace, timeout: float) -> tuple[Path, Path]:
    """A small stored study and sweep whose copies the cases damage."""
    study = ws.inputs / "base-study"
    sweep = ws.inputs / "base-sweep"
    argvs = {"study": ["study", *cli_inputs._args(cli_inputs.STUDY, {
        "--out": str(study), "--methods": "lm jacobian", "--trials": "6",
        "--chunk-trials": "3"}), *cli_inputs.STUDY_FLAGS],
        "sweep": ["sweep", *cli_inputs._args(cli_inputs.SWEEP, {"--out": str(sweep)}),
                  *cli_inputs.STUDY_FLAGS]}
    failed: list[Finished] = []

    def done(job: Job, f: Finished) -> None:
        if f.status != 0 or f.hung:
            failed.append(f)

    run_jobs([Job(k, lambda a=a: cli_inputs.cli_child(a), timeout=max(timeout, 600),  # type: ignore[misc]
                  cwd=ws.inputs) for k, a in argvs.items()], 2, done)
    if failed:
        raise SystemExit(f"fault campaign: the base runs failed: {failed[0].stderr[-2000:]}")
    return study, sweep


def run_cli(ctx: Context) -> list[Outcome]:
    cases = cli_inputs.build(ctx.ws, ctx.exec_mode, ctx.base_study, ctx.base_sweep)
    cases = ctx.sample(cases, 0.05, lambda c: "control" in c.family)
    jobs, finish = cli_inputs.jobs(cases, ctx.ws, ctx.exec_mode, ctx.timeout)
    return ctx.run(jobs, finish)


def git_commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a seeded part of every category")
    parser.add_argument("--only", type=int, nargs="+", choices=sorted(CATEGORIES),
                        help="run these categories only")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "fault-campaign")
    parser.add_argument("--jobs", type=int, default=2, help="children at a time")
    parser.add_argument("--hang", type=float, default=120.0,
                        help="seconds after which a case counts as hung")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--exec", dest="exec_mode", action="store_true",
                        help="command lines as fresh processes, not forks")
    parser.add_argument("--match", metavar="TEXT",
                        help="only the CLI and API cases whose family holds TEXT")
    parser.add_argument("--replay", metavar="ID", help="run one API or wrong-success case")
    args = parser.parse_args()
    if args.replay:
        return replay(args.replay, Workspace(args.out.resolve(), REPO), args.seed, args.quick)
    started = time.monotonic()
    print("fault campaign: loading ccik...", flush=True)
    preload()
    check_fork_safe()
    ws = Workspace(args.out.resolve(), REPO)
    ws.create()
    chosen = args.only or sorted(CATEGORIES)
    study, sweep = base_runs(ws, args.hang) if {1, 4} & set(chosen) else (ws.inputs,
                                                                          ws.inputs)
    ctx = Context(ws, args.jobs, args.hang, args.quick, args.seed, args.exec_mode, study,
                  sweep, args.match)
    outcomes: list[Outcome] = []
    names = []
    for number in chosen:
        name, run = CATEGORIES[number]
        names.append(name)
        t = time.monotonic()
        print(f"fault campaign: {name}...", flush=True)
        mine = run(ctx)
        outcomes.extend(mine)
        faults = sum(o.is_fault for o in mine)
        print(f"fault campaign: {name}: {len(mine):,} cases, {faults} faults, "
              f"{time.monotonic() - t:.0f} s", flush=True)
    print()
    print(table(outcomes, names))
    groups = distinct(outcomes)
    print(f"\n{len(groups)} distinct faults (count, category, outcome, family: detail; "
          f"reproducer):")
    for count, o, variants in groups:
        where = f" [{', '.join(variants[:12])}{', ...' if len(variants) > 12 else ''}]" \
            if variants else ""
        print(f"- [{count}] {o.category} / {o.outcome} / {o.group or o.family}{where}: "
              f"{o.detail}\n    {o.reproduce}")
    report = {
        "command": " ".join(sys.argv), "commit": git_commit(), "seed": args.seed,
        "quick": args.quick, "seconds": round(time.monotonic() - started, 1),
        "counts": {name: _counts([o for o in outcomes if o.category == name])
                   for name in names},
        "distinct": [{"count": c, "variants": v, **o.to_json()} for c, o, v in groups],
        "failing": [o.to_json() for o in outcomes if o.is_fault],
        "notes": [o.to_json() for o in outcomes if not o.is_fault and o.outcome != "ok"],
    }
    path = ws.root / "faults.json"
    path.write_text(json.dumps(report, indent=1))
    with open(ws.root / "outcomes.jsonl", "w") as fh:  # every case but the threads' calls
        for o in outcomes:
            if not o.case.startswith("threads-"):
                fh.write(json.dumps(o.to_json()) + "\n")
    print(f"\n{sum(o.is_fault for o in outcomes)} failing cases written to {path} "
          f"({time.monotonic() - started:.0f} s in all)")
    return 0


def _counts(outcomes: list[Outcome]) -> dict[str, int]:
    out: dict[str, int] = {"cases": len(outcomes)}
    for o in outcomes:
        out[o.outcome] = out.get(o.outcome, 0) + 1
    return out


def replay(case_id: str, ws: Workspace, seed: int, quick: bool) -> int:
    """Run one API (``api-...``) or wrong-success (``ws-...``) case in this process."""
    if case_id.startswith("api-"):
        return api_inputs.replay(case_id, ws)
    if case_id.startswith("ws-"):
        return wrong_successes.replay(case_id, seed, quick)
    print(f"--replay takes an api-... or ws-... case; the others name their command in "
          f"faults.json; got {case_id!r}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
