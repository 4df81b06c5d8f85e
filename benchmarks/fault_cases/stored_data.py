"""Category 4: stored data that changed, runs that were killed, runs at the same time.

A clean study (n = 2, 3; jacobian and lm; 20 trials in chunks of 5: 8 chunk files) is
the reference. Each case copies it and damages one random chunk: a flipped bit (with
its ``.sha256`` kept, or deleted: the case of issue 26, item 8), several flipped bits,
a truncation, a zeroed range, appended bytes, another chunk's bytes (with or without
that chunk's checksum), a wrong, empty or garbled checksum, or a deleted chunk. Then,
in one child: in a quarter of the cases ``ccik report st`` on the damaged copy, then
``ccik study --resume st``, then the check:

* ``changed data adopted``: the damaged chunk still holds the changed bytes and a
  ``.sha256`` now vouches for them (the detail says whether its rows decode to the
  original ones), or a chunk's rows differ from the clean run's (pyarrow, every column),
  or ccik's reader (``StudyData``, what the report reads) returns other rows, or
  ``summary.csv`` differs, or the report of the damaged copy claims complete results
  and differs from the clean report;
* ``data lost``: a chunk of the plan is missing after the resume;
* ``traceback`` / ``wrong refusal``: the resume or the report exits with a traceback,
  or refuses (exit 2) instead of recomputing.

Killed runs: the study is killed (SIGKILL, by itself, deterministically) at the k-th
atomic write (protocol, chunk or checksum), before it, after it, or half-way through its
temporary file; a few are killed from outside when the k-th chunk file appears. Then the
same command resumes, and the directory must hold exactly the clean rows. Concurrent
runs: two studies started together on one directory (one waits for the other's lock),
two resumes of one damaged copy, a resume beside a report; all must exit 0 and leave the
clean rows. A small sweep (``ccik sweep``) is damaged and rerun the same way.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import sys
import traceback
import uuid
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from benchmarks.fault_cases.cli_inputs import cli_child
from benchmarks.fault_cases.forking import Finished, Job
from benchmarks.fault_cases.outcome import (
    ADOPTED,
    HANG,
    LOST,
    OK,
    TRACEBACK,
    WRONG_REFUSAL,
    Outcome,
)
from benchmarks.fault_cases.workspace import Workspace, ccik_command, copy_tree, remove

CATEGORY = "4 stored data"
PREFIX = "@@verdict "
STUDY_ARGV = ["study", "--segments", "2", "3", "--methods", "jacobian", "lm", "--trials",
              "20", "--groups", "1", "--chunk-trials", "5", "--no-report", "--no-progress",
              "--out", "st"]
RESUME_ARGV = ["study", "--resume", "st", "--no-report", "--no-progress"]
REPORT_ARGV = ["report", "st", "--no-figures"]
KINDS = {  # kind: weight
    "flip, checksum deleted": 30, "flip": 10, "8 flips, checksum deleted": 8,
    "truncate": 5, "truncate, checksum deleted": 5, "zero 64 bytes": 4,
    "zero 64 bytes, checksum deleted": 4, "append bytes": 3,
    "append bytes, checksum deleted": 3, "another chunk's bytes": 4,
    "another chunk's bytes, checksum deleted": 4, "another chunk and its checksum": 4,
    "wrong checksum": 3, "empty checksum": 2, "garbled checksum": 2, "chunk deleted": 2,
    "chunk and checksum deleted": 2,
}


@dataclass
class Damage:
    """What a case changed: the chunk, and its bytes after the change (None: removed)."""

    chunk: str
    data: bytes | None
    what: str
    sidecar_removed: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


def damage(root: Path, kind: str, rng: random.Random) -> Damage:
    """Apply ``kind`` to a random chunk of the study in ``root``."""
    chunks = sorted((root / "chunks").glob("*.parquet"))
    target = rng.choice(chunks)
    sidecar = target.with_suffix(".sha256")
    data = bytearray(target.read_bytes())
    what = kind
    footer = len(data) - 8 - int.from_bytes(data[-8:-4], "little")
    if kind.startswith(("flip", "8 flips")):
        for _ in range(8 if kind.startswith("8") else 1):
            at, bit = rng.randrange(len(data)), rng.randrange(8)
            data[at] ^= 1 << bit
            part = "the footer" if footer <= at < len(data) - 8 else (
                "the pages" if 4 <= at < footer else "the magic or footer length")
            what += f" (byte {at} of {len(data)}, in {part}, bit {bit})"
    elif kind.startswith("truncate"):
        keep = rng.randrange(len(data))
        del data[keep:]
        what += f" (to {keep} bytes)"
    elif kind.startswith("zero"):
        at = rng.randrange(len(data) - 64)
        data[at:at + 64] = bytes(64)
        what += f" (at {at})"
    elif kind.startswith("append"):
        data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 100)))
    elif kind.startswith("another chunk"):
        other = rng.choice([c for c in chunks if c != target])
        data = bytearray(other.read_bytes())
        what += f" ({other.name})"
        if kind == "another chunk and its checksum":
            sidecar.write_bytes(other.with_suffix(".sha256").read_bytes())
    elif kind.endswith("checksum") and kind != "another chunk and its checksum":
        text = {"wrong checksum": "0" * 64, "empty checksum": "",
                "garbled checksum": "\xff\xfe not hex"}[kind]
        sidecar.write_bytes(text.encode("utf-8", "surrogateescape"))
    if kind.startswith("chunk"):
        target.unlink()
        if "checksum" in kind:
            sidecar.unlink()
        return Damage(target.name, None, what, "checksum" in kind)
    target.write_bytes(bytes(data))
    removed = kind.endswith("checksum deleted")
    if removed:
        sidecar.unlink()
    return Damage(target.name, bytes(data), what, removed)


# -- the check, in the child that ran the commands ---------------------------------------------


def verify(root: Path, clean: Path, dmg: Damage | None, clean_report: str,
           report_text: str | None) -> list[tuple[str, str]]:
    """The faults of ``root`` after the commands: (outcome, what) pairs."""
    import pyarrow.parquet as pq

    from ccik.study.data import StudyData

    bad: list[tuple[str, str]] = []
    names = sorted(p.name for p in (clean / "chunks").glob("*.parquet"))
    for name in names:
        path = root / "chunks" / name
        if not path.is_file():
            bad.append((LOST, f"{name} is missing after the resume"))
            continue
        mine, ref = pq.read_table(path), pq.read_table(clean / "chunks" / name)
        if not mine.equals(ref):
            cols = [c for c in ref.column_names if c not in mine.column_names
                    or not mine.column(c).equals(ref.column(c))]
            bad.append((ADOPTED, f"{name}'s rows differ from the clean run's (columns "
                                 f"{cols[:4]})"))
    if dmg is not None and dmg.data is not None:
        path = root / "chunks" / dmg.chunk
        sidecar = path.with_suffix(".sha256")
        clean_bytes = (clean / "chunks" / dmg.chunk).read_bytes()
        if path.is_file() and path.read_bytes() == dmg.data and dmg.data != clean_bytes \
                and sidecar.is_file() and \
                sidecar.read_text().strip() == hashlib.sha256(dmg.data).hexdigest():
            same = pq.read_table(path).equals(pq.read_table(clean / "chunks" / dmg.chunk))
            rows = "rows decode as the original ones" if same else "rows differ"
            bad.append((ADOPTED, f"the changed bytes of {dmg.chunk} were kept and a checksum "
                                 f"now vouches for them ({rows})"))
    try:
        back = StudyData(root).table
        ref_back = StudyData(clean).table
        if not back.equals(ref_back):
            bad.append((ADOPTED, "ccik's reader returns other rows than the clean run's"))
    except Exception as exc:
        bad.append((TRACEBACK, f"reading back: {type(exc).__name__}: {exc}"[:200]))
    summary = root / "summary.csv"
    if summary.is_file() and summary.read_text() != (clean / "summary.csv").read_text():
        bad.append((ADOPTED, "summary.csv differs from the clean run's"))
    if report_text is not None and "Partial results" not in report_text \
            and report_text != clean_report:
        bad.append((ADOPTED, "the report of the damaged copy claims complete results and "
                             "differs from the clean report"))
    final = root / "report.md"
    if clean_report and final.is_file() and final.read_text() != clean_report:
        partial_ = "Partial results" in final.read_text()
        bad.append((LOST if partial_ else ADOPTED, "the report after the resume differs from "
                    f"the clean report{' (partial)' if partial_ else ''}"))
    return bad


def _run_cli(argv: list[str], log: list[str]) -> int:
    """``ccik ARGV`` in this process; its status (stderr lines kept in ``log``)."""
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli_child(argv)
    text = err.getvalue()
    log.append(text)
    if "Traceback" in text:
        return -1000
    return code


def case_child(root: Path, clean: Path, dmg: Damage | None, clean_report: str,
               report_first: bool, commands: list[list[str]]) -> int:
    """Run ``commands`` (and first the report, if asked) in ``root``'s parent; print the
    verdict."""
    os.chdir(root.parent)
    faults: list[tuple[str, str]] = []
    log: list[str] = []
    report_text = None
    try:
        if report_first:
            code = _run_cli(REPORT_ARGV, log)
            if code != 0:
                faults.append(_status_fault("report of the damaged copy", code, log[-1]))
            if (root / "report.md").is_file():
                report_text = (root / "report.md").read_text()
                (root / "report.md").unlink()
        for argv in commands:
            code = _run_cli(argv, log)
            if code != 0:
                faults.append(_status_fault(ccik_command(argv), code, log[-1]))
        faults += verify(root, clean, dmg, clean_report, report_text)
    except Exception as exc:
        faults.append((TRACEBACK, f"the check raised {type(exc).__name__}: {exc}"[:300]))
        traceback.print_exc()
    print(PREFIX + json.dumps(faults), flush=True)
    return 0


def _status_fault(what: str, code: int, err: str) -> tuple[str, str]:
    last = next((ln.strip() for ln in reversed(err.splitlines()) if ln.strip()), "")
    if code == 2:
        return WRONG_REFUSAL, f"{what} exited 2: {last[:200]}"
    return TRACEBACK, f"{what} exited {'with a traceback' if code == -1000 else code}: " \
                      f"{last[:200]}"


def killed_child(argv: list[str], k: int, phase: str) -> int:
    """Run ``ccik ARGV`` and SIGKILL this process at its k-th atomic write (``phase``:
    before it, after it, or half-way through its temporary file)."""
    import ccik.study.storage as storage

    original = storage.atomic_write
    count = [0]

    def atomic_write(path: Path, data: bytes) -> None:
        count[0] += 1
        if count[0] == k:
            if phase == "before":
                os.kill(os.getpid(), signal.SIGKILL)
            if phase == "half-way":
                tmp = path.with_name(f".tmp-{path.name}-{uuid.uuid4().hex}")
                with open(tmp, "wb") as fh:
                    fh.write(data[: len(data) // 2])
                    fh.flush()
                    os.fsync(fh.fileno())
                os.kill(os.getpid(), signal.SIGKILL)
        original(path, data)
        if count[0] == k and phase == "after":
            os.kill(os.getpid(), signal.SIGKILL)

    storage.atomic_write = atomic_write
    return cli_child(argv)


# -- the cases -------------------------------------------------------------------------------


@dataclass
class DataCase:
    id: str
    family: str
    jobs: list[Job]
    """Run one after the other (each starts when the previous has finished)."""
    root: Path
    kept: Path | None
    reproduce: str
    expect_status: list[set[int]] = field(default_factory=list)
    """Exit statuses right for each job but the last (the last prints the verdict)."""
    together: int = 1
    """How many of the first jobs start at the same time."""
    damage: str = ""
    """What was changed (said in the outcome's detail)."""


def run(ctx: Any) -> list[Outcome]:
    from benchmarks.fault_cases.forking import run_jobs

    ws: Workspace = ctx.ws
    clean_dir = ws.inputs / "data-clean"
    clean = clean_dir / "st"
    report_dir = ws.inputs / "data-clean-report"
    setup: list[Finished] = []
    run_jobs([Job("clean", partial(cli_child, STUDY_ARGV), timeout=max(ctx.timeout, 600),
                  cwd=_fresh(clean_dir))], 1, lambda j, f: setup.append(f))
    copy_tree(clean, _fresh(report_dir) / "st")
    run_jobs([Job("clean report", partial(cli_child, REPORT_ARGV), timeout=ctx.timeout,
                  cwd=report_dir)], 1, lambda j, f: setup.append(f))
    if any(f.status != 0 for f in setup):
        bad = next(f for f in setup if f.status != 0)
        return [Outcome(CATEGORY, "data-setup", "the clean run", TRACEBACK,
                        f"the clean study or its report failed: {bad.stderr[-300:]}")]
    clean_report = (report_dir / "st" / "report.md").read_text()
    rng = random.Random(ctx.seed)
    cases = _damage_cases(ctx, clean, clean_report, rng)
    cases += _kill_cases(ctx, clean, clean_report, rng)
    cases += _concurrent_cases(ctx, clean, clean_report)
    cases += _sweep_cases(ctx, rng)
    return _run_cases(ctx, cases)


def _fresh(path: Path) -> Path:
    remove(path)
    path.mkdir(parents=True)
    return path


def _damage_cases(ctx: Any, clean: Path, clean_report: str, rng: random.Random
                  ) -> list[DataCase]:
    ws: Workspace = ctx.ws
    count = 16 if ctx.quick else 160
    kinds = list(KINDS)
    out = []
    for i in range(count):
        kind = rng.choices(kinds, weights=[KINDS[k] for k in kinds])[0]
        case_id = f"data-{i:04d}"
        root = _fresh(ws.scratch / case_id) / "st"
        copy_tree(clean, root)
        dmg = damage(root, kind, rng)
        kept = ws.kept / case_id
        copy_tree(root, kept / "st")
        report_first = i % 4 == 0
        commands = [RESUME_ARGV, REPORT_ARGV] if i % 4 < 2 else [RESUME_ARGV]
        child = partial(case_child, root, clean, dmg, clean_report, report_first, commands)
        steps = ([ccik_command(REPORT_ARGV)] if report_first else []) + \
            [ccik_command(a) for a in commands]
        out.append(DataCase(case_id, f"{kind}{' (report first)' if report_first else ''}",
                            [Job(case_id, child, timeout=ctx.timeout)], root, kept,
                            f"rm -rf {root} && cp -a {kept / 'st'} {root} && cd "
                            f"{root.parent} && " + " && ".join(steps)
                            + f"  # then compare st/chunks with {clean}/chunks",
                            damage=dmg.what))
    return out


def _kill_cases(ctx: Any, clean: Path, clean_report: str, rng: random.Random
                ) -> list[DataCase]:
    ws: Workspace = ctx.ws
    out = []
    writes = 17  # protocol.json, then 8 chunks and their checksums
    phases = ("before", "after", "half-way")
    picks = [(k, p) for k in range(1, writes + 1) for p in phases]
    if ctx.quick:
        picks = rng.sample(picks, 4)
    for k, phase in picks:
        case_id = f"kill-{k:02d}-{phase}"
        root = _fresh(ws.scratch / case_id) / "st"
        kill = Job(f"{case_id}-run", partial(killed_child, STUDY_ARGV, k, phase),
                   timeout=ctx.timeout, cwd=root.parent)
        verify_job = Job(case_id, partial(case_child, root, clean, None, clean_report, False,
                                          [STUDY_ARGV, REPORT_ARGV]), timeout=ctx.timeout)
        out.append(DataCase(case_id, f"SIGKILL {phase} atomic write k", [kill, verify_job],
                            root, None, f"{sys.executable} benchmarks/fault_campaign.py "
                            f"--only 4  # case {case_id}: killed at atomic write {k} "
                            f"({phase}), then: cd {root.parent} && {ccik_command(STUDY_ARGV)}",
                            [{-9, 0}]))
    for k in ((3,) if ctx.quick else (1, 3, 5, 7)):
        case_id = f"kill-outside-{k}"
        root = _fresh(ws.scratch / case_id) / "st"

        def appeared(root: Path = root, k: int = k) -> bool:
            return len(list((root / "chunks").glob("*.parquet"))) >= k \
                if (root / "chunks").is_dir() else False

        kill = Job(f"{case_id}-run", partial(cli_child, STUDY_ARGV), timeout=ctx.timeout,
                   cwd=root.parent, poll=appeared)
        verify_job = Job(case_id, partial(case_child, root, clean, None, clean_report, False,
                                          [STUDY_ARGV, REPORT_ARGV]), timeout=ctx.timeout)
        out.append(DataCase(case_id, "SIGKILL from outside when chunk k appears",
                            [kill, verify_job], root, None,
                            f"cd {root.parent} && ({ccik_command(STUDY_ARGV)} & sleep 3; "
                            f"kill -9 %1); {ccik_command(STUDY_ARGV)}", [{-9, 0}]))
    return out


def _concurrent_cases(ctx: Any, clean: Path, clean_report: str) -> list[DataCase]:
    ws: Workspace = ctx.ws
    out = []
    pairs: dict[str, tuple[list[str], list[str], bool]] = {
        "two studies on a new directory": (STUDY_ARGV, STUDY_ARGV, False),
        "two studies on a new directory (again)": (STUDY_ARGV, STUDY_ARGV, False),
        "two resumes of a damaged copy": (RESUME_ARGV, RESUME_ARGV, True),
        "a resume and a report of a damaged copy": (RESUME_ARGV, REPORT_ARGV, True),
    }
    for i, (name, (a, b, damaged)) in enumerate(pairs.items()):
        if ctx.quick and i % 2:
            continue
        case_id = f"concurrent-{i}"
        root = _fresh(ws.scratch / case_id) / "st"
        if damaged:
            copy_tree(clean, root)
            for chunk in sorted((root / "chunks").glob("*.parquet"))[:3]:
                chunk.write_bytes(chunk.read_bytes()[:-50])
        jobs = [Job(f"{case_id}-{j}", partial(cli_child, argv), timeout=ctx.timeout,
                    cwd=root.parent) for j, argv in enumerate((a, b))]
        jobs.append(Job(case_id, partial(case_child, root, clean, None, clean_report, False,
                                         [REPORT_ARGV]), timeout=ctx.timeout))
        out.append(DataCase(case_id, f"concurrent: {name}", jobs, root, None,
                            f"cd {root.parent} && ({ccik_command(a)} & {ccik_command(b)}; "
                            f"wait)", [{0}, {0}], together=2))
    return out


def _sweep_cases(ctx: Any, rng: random.Random) -> list[DataCase]:
    from benchmarks.fault_cases.cli_inputs import STUDY_FLAGS, SWEEP, _args

    ws: Workspace = ctx.ws
    base: Path = ctx.base_sweep
    argv = ["sweep", *_args(SWEEP, {}), *STUDY_FLAGS]
    out = []
    point = next((base / "points").iterdir()).name
    for i in range(3 if ctx.quick else 20):
        kind = rng.choice(["flip, checksum deleted", "flip", "truncate, checksum deleted",
                           "another chunk's bytes, checksum deleted"])
        case_id = f"sweep-{i:03d}"
        root = _fresh(ws.scratch / case_id) / "sw"
        copy_tree(base, root)
        dmg = damage(root / "points" / point, kind, rng)
        kept = ws.kept / case_id
        copy_tree(root, kept / "sw")
        clean_point = base / "points" / point
        child = partial(_sweep_child, root, clean_point, dmg, argv)
        out.append(DataCase(case_id, f"sweep: {kind}", [Job(case_id, child,
                                                            timeout=ctx.timeout)],
                            root, kept, f"rm -rf {root} && cp -a {kept / 'sw'} {root} && cd "
                            f"{root.parent} && {ccik_command(argv)}", damage=dmg.what))
    return out


def _sweep_child(root: Path, clean_point: Path, dmg: Damage, argv: list[str]) -> int:
    os.chdir(root.parent)
    log: list[str] = []
    faults: list[tuple[str, str]] = []
    code = _run_cli(argv, log)
    if code != 0:
        faults.append(_status_fault(ccik_command(argv), code, log[-1]))
    point = root / "points" / clean_point.name
    try:
        faults += [f for f in verify(point, clean_point, dmg, "", None)
                   if "summary.csv" not in f[1]]
    except Exception as exc:
        faults.append((TRACEBACK, f"the check raised {type(exc).__name__}: {exc}"[:300]))
    print(PREFIX + json.dumps(faults), flush=True)
    return 0


def _run_cases(ctx: Any, cases: list[DataCase]) -> list[Outcome]:
    """Run every case's jobs in order (its first ``together`` at once), cases side by
    side."""
    from benchmarks.fault_cases.forking import run_jobs

    outcomes: list[Outcome] = []
    by_key: dict[str, tuple[DataCase, int]] = {}
    waiting: dict[str, int] = {}
    following: dict[str, int] = {}
    finished: set[str] = set()
    first: list[Job] = []
    for c in cases:
        for i, job in enumerate(c.jobs):
            by_key[job.key] = (c, i)
        first.extend(c.jobs[:c.together])
        waiting[c.id] = c.together
        following[c.id] = c.together
    problems: dict[str, list[tuple[str, str]]] = {c.id: [] for c in cases}
    seconds: dict[str, float] = {c.id: 0.0 for c in cases}

    def done(job: Job, f: Finished) -> list[Job]:
        c, i = by_key[job.key]
        if c.id in finished:
            return []
        seconds[c.id] += f.seconds
        last = i == len(c.jobs) - 1
        if f.hung:
            problems[c.id].append((HANG, f"{job.key} did not finish within "
                                         f"{f.seconds:.0f} s"))
        elif last:
            verdicts = [ln for ln in f.stdout.splitlines() if ln.startswith(PREFIX)]
            if verdicts:
                problems[c.id] += [tuple(x) for x in json.loads(verdicts[-1][len(PREFIX):])]
            else:
                problems[c.id].append((TRACEBACK, f"the check died (status {f.status}): "
                                                  f"{f.stderr.strip()[-200:]}"))
        else:
            allowed = c.expect_status[i] if i < len(c.expect_status) else {0}
            if f.status not in allowed or "Traceback" in f.stderr:
                err = next((ln for ln in reversed(f.stderr.splitlines()) if ln.strip()), "")
                problems[c.id].append((TRACEBACK, f"{job.key} exited {f.status}: "
                                                  f"{err[:200]}"))
        waiting[c.id] -= 1
        if last or f.hung:
            finished.add(c.id)
            outcomes.append(_verdict(c, problems[c.id], seconds[c.id]))
            if not problems[c.id]:
                remove(c.root.parent)
                if c.kept is not None:
                    remove(c.kept)
            return []
        if waiting[c.id] == 0:
            waiting[c.id] = 1
            following[c.id] += 1
            return [c.jobs[following[c.id] - 1]]
        return []

    run_jobs(first, ctx.parallel, done)
    return outcomes


ORDER = (HANG, TRACEBACK, ADOPTED, LOST, WRONG_REFUSAL)


def _verdict(c: DataCase, problems: list[tuple[str, str]], seconds: float) -> Outcome:
    group = c.family.replace(" (report first)", "")
    if not problems:
        return Outcome(CATEGORY, c.id, c.family, OK, "", c.reproduce, round(seconds, 2), group)
    worst = min(problems, key=lambda p: ORDER.index(p[0]) if p[0] in ORDER else len(ORDER))
    detail = "; ".join(w for o, w in problems if o == worst[0])
    if c.damage:
        detail = f"{detail} [{c.damage}]"
    return Outcome(CATEGORY, c.id, c.family, worst[0], detail[:500], c.reproduce,
                   round(seconds, 2), group)

