"""Category 1: bad input to every ``ccik`` subcommand.

Each case is one command line (run in a forked child, or with ``--exec`` as a fresh
``python -m ccik.cli.main``) in its own scratch directory, with a set of exit statuses
that are right for it:

* a bad value (negative, zero or astronomically large where the flag's documented range
  excludes it, NaN, infinity, not a number, a path that is not what the flag needs, a
  robot file the robot-file rules refuse, an edited ``protocol.json`` / ``sweep.json``
  that is not a valid record) must exit 2 with a message;
* a valid value must exit 0 (``ccik solve``: 0 or 1, 1 meaning out of reach);
* a target no robot reaches (``--position 1e300 0 0``) may exit 1 or 2, never 0;
* where the documentation leaves it open, any of 0, 1 and 2 is right.

Outcomes: ``traceback`` (stderr holds "Traceback" or a line starting with a Python
exception name, or the status is not 0, 1 or 2), ``hang`` (not finished within the
deadline), ``silent acceptance`` (status 0 or 1 where only 2 is right; for
``ccik view``, serving), ``wrong refusal`` (status 2 where only 0/1 is right),
``garbage`` (``ccik solve --json`` printing NaN or an absurd number). A right exit 2
whose ccik message takes several lines is noted.

``ccik view`` is started with a free port and stopped as soon as it prints that it
serves; a bad host or save directory must make it exit by itself.
"""

from __future__ import annotations

import json
import math
import re
import socket
import sys
import traceback
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from benchmarks.fault_cases.forking import Finished, Job
from benchmarks.fault_cases.outcome import (
    FAULTS,
    GARBAGE,
    HANG,
    MULTILINE,
    OK,
    SILENT,
    TRACEBACK,
    WRONG_REFUSAL,
    Outcome,
)
from benchmarks.fault_cases.robot_files import EITHER, INVALID, VALID, write_robot_files
from benchmarks.fault_cases.workspace import Workspace, ccik_command, copy_tree, remove

CATEGORY = "1 CLI input"
SERVED = 1000
"""Pseudo exit status: ``ccik view`` printed that it serves (and was stopped)."""
SERVING = "(Ctrl-C stops it)"
BAD = frozenset({2})
GOOD = frozenset({0})
SOLVED = frozenset({0, 1})
FAR = frozenset({1, 2})
ANY = frozenset({0, 1, 2})
VIEW_OK = frozenset({SERVED})
KIND = {VALID: GOOD, INVALID: BAD, EITHER: ANY}

_EXCEPTION_LINE = re.compile(r"^(?:[A-Za-z_][\w.]*\.)?[A-Z]\w*(?:Error|Exception)\b",
                             re.MULTILINE)


@dataclass
class CliCase:
    """One command line and the exit statuses that are right for it."""

    id: str
    family: str
    argv: list[str]
    ok: frozenset[int]
    setup: Callable[[Path], None] | None = None
    """Builds the case's input in its scratch directory (kept for a failing case)."""
    timeout: float | None = None
    garbage_check: bool = False
    env: dict[str, str] = field(default_factory=dict)
    group: str = ""
    """Coarser than ``family`` when several cases show one fault (see ``Outcome``)."""
    variant: str = ""


def cli_child(argv: list[str]) -> int:
    """In a forked child: run ``ccik ARGV`` as ``python -m ccik.cli.main`` would."""
    from ccik.cli.main import main

    sys.argv = ["ccik", *argv]
    try:
        code = main(argv)
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:
            print(exc.code, file=sys.stderr)
            code = 1
    except BaseException:
        traceback.print_exc()
        code = 1
    return code


def classify(case: CliCase, f: Finished) -> tuple[str, str]:
    """The outcome of ``case`` from what its child did, and a one-line detail."""
    err = f.stderr
    last = next((ln.strip() for ln in reversed(err.splitlines()) if ln.strip()), "")
    status = SERVED if f.watched else f.status
    if f.hung:
        return HANG, f"no exit within {f.seconds:.0f} s; stderr: {last[:200]}"
    exc = _EXCEPTION_LINE.search(err)
    if "Traceback" in err or exc or status not in (0, 1, 2, SERVED):
        where = exc.group(0) if exc else ""
        return TRACEBACK, f"status {status}; {where}: {last[:200]}".replace(": :", ":")
    if status in case.ok:
        if case.garbage_check and status in (0, 1):
            bad = _garbage_in_json(f.stdout)
            if bad:
                return GARBAGE, bad
        lines = [ln for ln in err.splitlines() if ln.strip()]
        if status == 2 and lines and lines[0].startswith("ccik ") and " error: " in lines[0] \
                and len(lines) > 1:
            return MULTILINE, f"{len(lines)} lines: {lines[0][:160]}"
        return OK, ""
    if status in (0, 1, SERVED):
        what = "served" if status == SERVED else f"exit {status}"
        return SILENT, f"{what}; stdout: {_first_line(f.stdout)[:160]}"
    return WRONG_REFUSAL, f"exit 2: {last[:200]}"


def _first_line(text: str) -> str:
    return next((ln.strip() for ln in text.splitlines() if ln.strip()), "")


def _garbage_in_json(stdout: str) -> str:
    try:
        data = json.loads(stdout)
    except ValueError:
        return ""
    bad: list[str] = []

    def walk(v: object, key: str) -> None:
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, k)
        elif isinstance(v, list):
            for x in v:
                walk(x, key)
        elif isinstance(v, float) and (not math.isfinite(v) or abs(v) > 1e300
                                       or 0 < abs(v) < 1e-300):
            bad.append(f"{key}={v!r}")

    walk(data, "")
    return ("printed " + ", ".join(bad[:4])) if bad else ""


# -- the cases -----------------------------------------------------------------------------


BIG = "1" + "0" * 30
"""10**30."""
HUGE_DIGITS = "9" * 5000
"""More digits than Python's int() takes by default (4300)."""
STUDY = {"--segments": "2", "--methods": "lm", "--trials": "4", "--groups": "1",
         "--chunk-trials": "2", "--out": "st"}
STUDY_FLAGS = ["--no-report", "--no-progress"]
SWEEP = {"--betas": "0.5", "--ratios": "0.5", "--theta-ranges": "0 1.5707963267948966",
         "--segments": "2", "--trials": "4", "--groups": "1", "--chunk-trials": "2",
         "--out": "sw"}
BENCH = {"--segments": "2", "--methods": "lm", "--targets": "10", "--baseline-targets": "2",
         "--scaling-targets": "10"}
BENCH_FLAGS = ["--no-cold"]


def _args(base: dict[str, str], changes: dict[str, str | None]) -> list[str]:
    """``base`` with ``changes`` (None removes a flag; a value is split on spaces, and
    the empty string gives the flag no value)."""
    merged = {**base, **changes}
    out: list[str] = []
    for flag, value in merged.items():
        if value is None:
            continue
        out.append(flag)
        out.extend(value.split(" ") if value else [])
    return out


class Builder:
    """Collects the cases of category 1."""

    def __init__(self, ws: Workspace, exec_mode: bool) -> None:
        self.ws = ws
        self.exec_mode = exec_mode
        self.cases: list[CliCase] = []
        self._port = 20000 + zlib.crc32(str(ws.root).encode()) % 20000

    def add(self, family: str, argv: list[str], ok: frozenset[int], **kw: object) -> None:
        case_id = f"cli-{len(self.cases):04d}"
        self.cases.append(CliCase(case_id, family, argv, ok, **kw))  # type: ignore[arg-type]

    def port(self) -> str:
        """A port nothing listens on now."""
        while True:
            self._port += 1
            with socket.socket() as s:
                try:
                    s.bind(("127.0.0.1", self._port))
                except OSError:
                    continue
                return str(self._port)

    def flag(self, command: str, base: dict[str, str], flags: list[str], flag: str,
             values: dict[str, frozenset[int]], family: str | None = None,
             **kw: object) -> None:
        for value, ok in values.items():
            self.add(family or f"{command} {flag}",
                     [command, *_args(base, {flag: value}), *flags], ok, **kw)


def build(ws: Workspace, exec_mode: bool, base_study: Path, base_sweep: Path) -> list[CliCase]:
    """Every case of category 1 (``base_study``, ``base_sweep``: small stored runs whose
    copies the protocol and sweep edits change)."""
    b = Builder(ws, exec_mode)
    robots = write_robot_files(ws.inputs / "robots")
    repo_robots = sorted((ws.repo / "examples" / "robots").glob("*.toml"))
    bench_robot = str(ws.repo / "examples" / "robots" / "benchmark-2x4cm.toml")
    _solve_cases(b, bench_robot, repo_robots)
    _study_cases(b, base_study)
    _sweep_cases(b)
    _demo_cases(b)
    _bench_cases(b)
    _view_cases(b)
    _robot_file_cases(b, robots)
    _protocol_edits(b, base_study)
    _sweep_edits(b, base_sweep)
    _store_files(b, base_study)
    return b.cases


def _solve_cases(b: Builder, robot: str, repo_robots: list[Path]) -> None:
    base = {"--position": "0.01 0.02 0.07"}
    kw: dict[str, object] = {"garbage_check": True}

    def solve(family: str, changes: dict[str, str | None], ok: frozenset[int],
              file: str = robot) -> None:
        b.add(family, ["solve", file, *_args(base, changes), "--json"], ok, **kw)

    solve("solve (control)", {}, SOLVED)
    for value, ok in {"nan 0 0.07": BAD, "inf 0 0": BAD, "-inf 0 0": BAD, "abc 0 0": BAD,
                      "0 0": BAD, "": BAD, "1e400 0 0": BAD, "1e300 0 0": FAR,
                      "1e155 0 0": FAR, f"{BIG} 0 0": FAR, "1e300 1e300 1e300": FAR,
                      "-0.01 0.02 0.07": SOLVED, "0 0 0": SOLVED, "1e-300 0 0.08": SOLVED,
                      "0 0 0.08": SOLVED}.items():
        solve("solve --position", {"--position": value}, ok)
    for value, ok in {"0 0 0 0": BAD, "nan 0 0 0": BAD, "inf 0 0 0": BAD, "1 0 0": BAD,
                      "abc 0 0 0": BAD, "1 0 0 0": SOLVED, "1e300 0 0 0": SOLVED,
                      "1e-300 0 0 0": SOLVED, "1e300 1e300 1e300 1e300": SOLVED,
                      "1e-320 0 0 0": SOLVED}.items():
        solve("solve --quaternion", {"--quaternion": value}, ok)
    for value, ok in {"nan 0 0": BAD, "inf 0 0": BAD, "abc 0 0": BAD, "0 0": BAD,
                      "0 0 0": SOLVED, "3.14159 0 0": SOLVED, "1e300 0 0": ANY,
                      "1e20 0 0": ANY}.items():
        solve("solve --rotation-vector", {"--rotation-vector": value}, ok)
    for value, ok in {"0 0 0": BAD, "nan 0 1": BAD, "inf 0 0": BAD, "abc 0 1": BAD,
                      "0 0 1": SOLVED, "1e-200 0 1e-200": SOLVED, "1e308 1e308 0": SOLVED,
                      "1e-320 0 0": SOLVED, "-0.0 0 -1": SOLVED}.items():
        solve("solve --direction", {"--direction": value}, ok)
    solve("solve two rotations", {"--quaternion": "1 0 0 0", "--direction": "0 0 1"}, BAD)
    solve("solve two rotations", {"--quaternion": "1 0 0 0", "--rotation-vector": "0 0 0"},
          BAD)
    for value, ok in {"bogus": BAD, "": BAD, "VVL": ANY, "jacobian": SOLVED, "dls": SOLVED,
                      "vvl": SOLVED, "lm": SOLVED, "auto": SOLVED}.items():
        solve("solve --method", {"--method": value}, ok)
    for value, ok in {"-1": BAD, BIG: BAD, "2000000": BAD, "1.5": BAD, "abc": BAD,
                      "nan": BAD, HUGE_DIGITS: BAD, "0": SOLVED, "1": SOLVED}.items():
        solve("solve --max-iter", {"--max-iter": value}, ok)
    for value, ok in {"0": BAD, "-1": BAD, "nan": BAD, "inf": BAD, "abc": BAD, "-0.0": BAD,
                      "1e-300": SOLVED, "0.001": SOLVED, "1e300": ANY}.items():
        solve("solve --tol", {"--tol": value}, ok)
    bellows = next((str(p) for p in repo_robots if "bellows" in p.name), robot)
    solve("solve vvl on an extensible robot", {"--method": "vvl"}, BAD, bellows)
    for path in repo_robots:
        solve("solve example robot", {"--position": "0.05 0.02 0.15"}, SOLVED, str(path))
    for name, path in b.ws.bad_files().items():
        b.add(f"solve ROBOT {name}", ["solve", str(path), *_args(base, {}), "--json"], BAD,
              group="solve ROBOT", variant=name)


def _study_cases(b: Builder, base_study: Path) -> None:
    def flag(name: str, values: dict[str, frozenset[int]]) -> None:
        b.flag("study", STUDY, STUDY_FLAGS, name, values)

    b.add("study (control)", ["study", *_args(STUDY, {}), *STUDY_FLAGS], GOOD)
    ints = {"-1": BAD, "0": BAD, "nan": BAD, "inf": BAD, "1e300": BAD, "1.5": BAD, "abc": BAD,
            "": BAD, BIG: BAD, HUGE_DIGITS: BAD}
    flag("--trials", {**ints, "1": GOOD})
    flag("--groups", {**ints, "40000": BAD, "2": GOOD})
    flag("--segments", {"0": BAD, "-3": BAD, "128": BAD, BIG: BAD, "nan": BAD, "abc": BAD,
                        "": BAD, "1": GOOD, "2 3": GOOD})
    flag("--methods", {"bogus": BAD, "": BAD, "LM": ANY, "jacobian": GOOD, "lm lm": ANY})
    flag("--length", {"-1": BAD, "0": BAD, "-0.0": BAD, "nan": BAD, "inf": BAD, "abc": BAD,
                      "": BAD, "1e300": ANY, "1e-300": ANY, "1e-320": ANY, "1.5e308": BAD,
                      "0.04": GOOD, "0.3 0.25": GOOD, "0.3 0.25 0.2": GOOD})
    flag("--beta", {"-1": BAD, "0": BAD, "nan": BAD, "inf": BAD, "2.5": BAD, "abc": BAD,
                    "1e300": BAD, "2": GOOD, "0.1": GOOD})
    flag("--task", {"bogus": BAD, "": BAD, "position": GOOD, "pointing": GOOD})
    flag("--theta-range", {"nan 1": BAD, "1 0": BAD, "0 inf": BAD, "abc 1": BAD, "0": BAD,
                           "0 1e300": BAD, "-1 1": ANY, "0 100": ANY, "0 3.14": GOOD,
                           "0.5 0.5": ANY})
    flag("--seed", {"-1": BAD, "1.5": BAD, "nan": BAD, "abc": BAD, HUGE_DIGITS: BAD,
                    BIG: ANY, "0": GOOD, "12345": GOOD})
    flag("--chunk-trials", {"0": BAD, "-1": BAD, "nan": BAD, "abc": BAD, BIG: ANY,
                            "1": GOOD, "100": GOOD})
    flag("--workers", {"0": BAD, "-1": BAD, BIG: BAD, "99999999999999999999999999999": BAD,
                       "nan": BAD, "abc": BAD, "100000": BAD})
    flag("--threads", {"0": BAD, "-1": BAD, BIG: ANY, "nan": BAD, "abc": BAD, "1": GOOD,
                       "100000": ANY})
    flag("--dask", {"bogus": BAD, "tcp://127.0.0.1:1": BAD, "": BAD})
    b.add("study --dask with --workers", ["study", *_args(STUDY, {"--dask": "tcp://127.0.0.1:1",
                                                                  "--workers": "1"}),
                                          *STUDY_FLAGS], BAD)
    flag("--preset", {"bogus": BAD, "": BAD})
    for name, path in b.ws.bad_dirs().items():
        b.flag("study", STUDY, STUDY_FLAGS, "--out", {str(path): BAD},
               family=f"study --out {name}", group="study --out", variant=name)
        b.add(f"study --resume {name}", ["study", "--resume", str(path), *STUDY_FLAGS], BAD,
              group="study --resume", variant=name)
    flag("--out", {"new/deeper/st": GOOD})
    for name, path in b.ws.bad_files().items():
        b.flag("study", STUDY, STUDY_FLAGS, "--robot", {str(path): BAD},
               family=f"study --robot {name}", group="study --robot", variant=name)
    b.add("study --resume missing", ["study", "--resume", "nowhere", *STUDY_FLAGS], BAD)
    b.add("study --resume empty dir", ["study", "--resume", "empty", *STUDY_FLAGS], BAD,
          setup=lambda d: (d / "empty").mkdir())

    def copy_study(d: Path) -> None:
        copy_tree(base_study, d / "st")

    b.add("study --resume (control)", ["study", "--resume", "st", *STUDY_FLAGS], GOOD,
          setup=copy_study)
    b.add("study --resume with --trials", ["study", "--resume", "st", "--trials", "9",
                                           *STUDY_FLAGS], BAD, setup=copy_study)
    b.add("study --resume with --out", ["study", "--resume", "st", "--out", "other",
                                        *STUDY_FLAGS], BAD, setup=copy_study)
    b.add("study --resume --chunk-trials", ["study", "--resume", "st", "--chunk-trials", "7",
                                            *STUDY_FLAGS], BAD, setup=copy_study)
    b.add("study into another protocol's directory",
          ["study", *_args(STUDY, {"--trials": "6", "--methods": "jacobian"}), *STUDY_FLAGS],
          BAD, setup=copy_study)
    b.add("study --robot with --length",
          ["study", *_args(STUDY, {"--robot": str(b.ws.repo / "examples" / "robots" /
                                                 "benchmark-2x4cm.toml"),
                                   "--length": "0.04", "--segments": None}), *STUDY_FLAGS],
          BAD)


def _sweep_cases(b: Builder) -> None:
    def flag(name: str, values: dict[str, frozenset[int]]) -> None:
        b.flag("sweep", SWEEP, STUDY_FLAGS, name, values)

    b.add("sweep (control)", ["sweep", *_args(SWEEP, {}), *STUDY_FLAGS], GOOD)
    flag("--betas", {"nan": BAD, "-1": BAD, "0": BAD, "2.5": BAD, "inf": BAD, "abc": BAD,
                     "": BAD, "0.3 0.5": GOOD})
    flag("--ratios", {"nan": BAD, "-1": BAD, "0": BAD, "inf": BAD, "abc": BAD, "": BAD,
                      "1e300": ANY, "5": ANY, "0.25": GOOD})
    flag("--theta-ranges", {"0": BAD, "nan 1": BAD, "1 0": BAD, "0 inf": BAD, "abc 1": BAD,
                            "": BAD, "0 1 0 2": GOOD})
    flag("--segments", {"0": BAD, "-1": BAD, "128": BAD, "abc": BAD, "3": GOOD})
    flag("--groups", {"-1": BAD, "0": BAD, "nan": BAD, BIG: BAD})
    flag("--trials", {"-1": BAD, "0": BAD, "nan": BAD, BIG: BAD, "1.5": BAD})
    flag("--max-iter", {"-1": BAD, "0": BAD, BIG: BAD, "abc": BAD, "1.5": BAD, "100": GOOD,
                        "20": GOOD})
    flag("--seed", {"-1": BAD, "abc": BAD})
    flag("--chunk-trials", {"0": BAD, "-1": BAD})
    flag("--workers", {"0": BAD, BIG: BAD})
    flag("--threads", {"0": BAD, "-2": BAD})
    flag("--dask", {"bogus": BAD})
    flag("--preset", {"bogus": BAD})
    for name, path in b.ws.bad_dirs().items():
        b.flag("sweep", SWEEP, STUDY_FLAGS, "--out", {str(path): BAD},
               family=f"sweep --out {name}", group="sweep --out", variant=name)


def _demo_cases(b: Builder) -> None:
    b.add("demo (control)", ["demo"], GOOD)
    b.add("demo --gif (control)", ["demo", "--gif", "run.gif", "--gif-method", "lm"], GOOD,
          timeout=600.0)
    for name, path in b.ws.bad_outputs(".gif").items():
        b.add(f"demo --gif {name}", ["demo", "--gif", str(path)], BAD, group="demo --gif",
              variant=name)
    b.add("demo --gif not .gif", ["demo", "--gif", "run.png"], BAD)
    b.add("demo --gif empty", ["demo", "--gif", ""], BAD)
    for value in ("bogus", ""):
        b.add("demo --gif-method", ["demo", "--gif", "run.gif", "--gif-method", value], BAD)
    for value in ("nan", "-1", "0", "2.5", "inf", "abc", "1e300"):
        b.add("demo --gif-beta", ["demo", "--gif", "run.gif", "--gif-beta", value], BAD)
    b.add("demo --gif-method without --gif", ["demo", "--gif-method", "lm"], BAD)
    b.add("demo --gif-beta without --gif", ["demo", "--gif-beta", "0.3"], BAD)
    for name, path in b.ws.bad_files().items():
        b.add(f"demo --robot {name}", ["demo", "--robot", str(path)], BAD,
              group="demo --robot", variant=name)


def _bench_cases(b: Builder) -> None:
    def flag(name: str, values: dict[str, frozenset[int]]) -> None:
        b.flag("bench", BENCH, BENCH_FLAGS, name, values, timeout=300.0)

    b.add("bench (control)", ["bench", *_args(BENCH, {}), *BENCH_FLAGS], GOOD, timeout=300.0)
    flag("--targets", {"-5": BAD, "0": BAD, "nan": BAD, "abc": BAD, BIG: BAD,
                       "1000000000000": BAD})
    flag("--baseline-targets", {"-1": BAD, "0": BAD, "11": BAD, "nan": BAD})
    flag("--scaling-targets", {"-1": BAD, "0": BAD, "1": BAD, "1000000000000": BAD,
                               "abc": BAD})
    flag("--segments", {"-3": BAD, "0": BAD, "128": BAD, "abc": BAD, "": BAD})
    flag("--methods", {"bogus": BAD, "": ANY})
    flag("--seed", {"-1": BAD, "nan": BAD, BIG: ANY})
    for name, path in b.ws.bad_outputs(".json").items():
        b.flag("bench", BENCH, BENCH_FLAGS, "--out", {str(path): BAD},
               family=f"bench --out {name}", timeout=300.0, group="bench --out", variant=name)
    flag("--out", {"out.json": GOOD})


def _view_cases(b: Builder) -> None:
    def view(family: str, args: list[str], ok: frozenset[int], variant: str = "") -> None:
        group = " ".join(family.split(" ")[:2]) if variant else ""
        b.add(family, ["view", *args], ok, group=group, variant=variant)

    view("view (control)", ["--port", b.port()], VIEW_OK)
    for value in ("-1", "0", "65536", BIG, "abc", "nan", ""):
        view("view --port", ["--port", value], BAD)
    for value in ("999.1.1.1", "bogus.invalid", "::99999", "1.2.3"):
        view("view --host", ["--host", value, "--port", b.port()], BAD)
    view("view --host localhost", ["--host", "localhost", "--port", b.port()], VIEW_OK)
    for name, path in b.ws.bad_dirs().items():
        view(f"view --save-dir {name}", ["--save-dir", str(path), "--port", b.port()], BAD,
             name)
    view("view --save-dir missing", ["--save-dir", "not-yet", "--port", b.port()],
         VIEW_OK | BAD)
    for name, path in b.ws.bad_files().items():
        view(f"view ROBOT {name}", [str(path), "--port", b.port()], BAD, name)


def _robot_file_cases(b: Builder, robots: dict[str, tuple[Path, str]]) -> None:
    for name, (path, kind) in robots.items():
        p = str(path)
        ok = KIND[kind]
        g = f"robot file ({name})"
        b.add(f"robot file ({name}): solve",
              ["solve", p, "--position", "0.02", "0.01", "0.15", "--json"],
              SOLVED if kind == VALID else (ANY if kind == EITHER else BAD),
              garbage_check=kind != EITHER, group=g, variant="solve")
        b.add(f"robot file ({name}): study",
              ["study", "--robot", p, "--trials", "2", "--groups", "1", "--chunk-trials", "2",
               "--out", "st", *STUDY_FLAGS], ok, group=g, variant="study")
        b.add(f"robot file ({name}): demo", ["demo", "--robot", p], ok, group=g,
              variant="demo")
        if kind != VALID or name in ("plain", "tendons", "bellows-extensible"):
            b.add(f"robot file ({name}): view", ["view", p, "--port", b.port()],
                  VIEW_OK if kind == VALID else (VIEW_OK | BAD if kind == EITHER else BAD),
                  group=g, variant="view")


# -- edited records of stored runs ---------------------------------------------------------


def _edit_json(path: Path, edit: Callable[[dict[str, object]], None]) -> None:
    record = json.loads(path.read_text())
    edit(record)
    path.write_text(json.dumps(record, indent=2))


def _set(*keys: str, value: object) -> Callable[[dict[str, object]], None]:
    def edit(record: dict[str, object]) -> None:
        d: object = record
        for k in keys[:-1]:
            assert isinstance(d, dict)
            d = d[k]
        assert isinstance(d, dict)
        d[keys[-1]] = value

    return edit


def _raw(text: bytes) -> Callable[[Path], None]:
    def write(path: Path) -> None:
        path.write_bytes(text)

    return write


def _replace_with_fifo(path: Path) -> None:
    import os

    path.unlink()
    os.mkfifo(path)


def _replace_with_dir(path: Path) -> None:
    path.unlink()
    path.mkdir()


def _protocol_edits(b: Builder, base: Path) -> None:
    P = "protocol"
    edits: dict[str, tuple[Callable[[Path], None], frozenset[int], frozenset[int]]] = {}

    def js(name: str, edit: Callable[[dict[str, object]], None], resume: frozenset[int],
           report: frozenset[int]) -> None:
        edits[name] = (partial(_edit_json, edit=edit), resume, report)

    js("trials 300.0", _set(P, "trials", value=300.0), BAD, BAD)
    js("trials 6.0 (same number)", _set(P, "trials", value=6.0), ANY, ANY)
    js("groups true", _set(P, "groups", value=True), BAD, BAD)
    js("chunk_trials 0", _set("chunk_trials", value=0), BAD, BAD)
    js("chunk_trials -1", _set("chunk_trials", value=-1), BAD, BAD)
    js("chunk_trials 1.5", _set("chunk_trials", value=1.5), BAD, BAD)
    js("chunk_trials 10**12", _set("chunk_trials", value=10**12), ANY, ANY)
    js("trials 10**12", _set(P, "trials", value=10**12), BAD, ANY)
    js("trials 10**30", _set(P, "trials", value=10**30), BAD, BAD)
    js("trials -1", _set(P, "trials", value=-1), BAD, BAD)
    js("trials 0", _set(P, "trials", value=0), BAD, BAD)
    js("trials '6'", _set(P, "trials", value="6"), BAD, BAD)
    js("trials null", _set(P, "trials", value=None), BAD, BAD)
    # documented: a study's protocol is fixed once it has chunks (the refusal says how to
    # run more trials: a new --out)
    js("trials 12 (more)", _set(P, "trials", value=12), BAD, ANY)
    js("segments []", _set(P, "segments", value=[]), BAD, BAD)
    js("segments [0]", _set(P, "segments", value=[0]), BAD, BAD)
    js("segments [10**30]", _set(P, "segments", value=[10**30]), BAD, BAD)
    js("segments '2'", _set(P, "segments", value="2"), BAD, BAD)
    js("segment_lengths [1]", _set(P, "segment_lengths", value=[1]), GOOD, GOOD)
    js("segment_lengths [-1]", _set(P, "segment_lengths", value=[-1.0]), BAD, BAD)
    js("segment_lengths [0]", _set(P, "segment_lengths", value=[0.0]), BAD, BAD)
    js("segment_lengths [NaN]", _set(P, "segment_lengths", value=[math.nan]), BAD, BAD)
    js("segment_lengths 'x'", _set(P, "segment_lengths", value="x"), BAD, BAD)
    js("methods ['bogus']", _set(P, "methods", value=["bogus"]), BAD, BAD)
    js("methods []", _set(P, "methods", value=[]), BAD, BAD)
    js("methods reordered", _set(P, "methods", value=["jacobian", "lm"]), ANY, ANY)
    js("options.max_iter 10**12", _set(P, "options", "max_iter", value=10**12), BAD, BAD)
    js("options.tol -1", _set(P, "options", "tol", value=-1.0), BAD, BAD)
    js("options unknown key", _set(P, "options", "bogus", value=1), BAD, BAD)
    js("options.criterion bogus", _set(P, "options", "criterion", value="bogus"), BAD, BAD)
    js("options.lm.seed -1", _set(P, "options", "lm", "seed", value=-1), BAD, BAD)
    js("options null", _set(P, "options", value=None), BAD, BAD)
    js("iteration_limits []", _set(P, "iteration_limits", value=[]), BAD, BAD)
    js("iteration_limits [0]", _set(P, "iteration_limits", value=[0]), BAD, BAD)
    js("iteration_limits [10**12]", _set(P, "iteration_limits", value=[10**12]), BAD, BAD)
    js("iteration_limits [600] > max_iter", _set(P, "iteration_limits", value=[600]), BAD,
       BAD)
    js("theta_range [NaN, 1]", _set(P, "theta_range", value=[math.nan, 1.0]), BAD, BAD)
    js("theta_range [1, 0]", _set(P, "theta_range", value=[1.0, 0.0]), BAD, BAD)
    js("seed -1", _set(P, "seed", value=-1), BAD, BAD)
    js("seed '0'", _set(P, "seed", value="0"), BAD, BAD)
    js("rng_block 0", _set(P, "rng_block", value=0), BAD, BAD)
    js("robot_description bad lengths", _set(P, "robot_description", value={"lengths": [-1]}),
       BAD, BAD)
    js("robot_description 5", _set(P, "robot_description", value=5), BAD, BAD)
    js("unknown protocol key", _set(P, "bogus", value=1), BAD, BAD)
    js("unknown top-level key", _set("bogus", value=1), ANY, ANY)
    js("schema_version '3'", _set("schema_version", value="3"), BAD, BAD)
    js("schema_version 999", _set("schema_version", value=999), BAD, BAD)
    js("ccik_version 5", _set("ccik_version", value=5), BAD, BAD)
    js("ccik_version 0.0.1", _set("ccik_version", value="0.0.1"), GOOD, GOOD)
    js("protocol null", _set(P, value=None), BAD, BAD)
    raw = {"deep nesting": b"[" * 100_000 + b"]" * 100_000,
           "not UTF-8": b'{"protocol": "\xff\xfe"}', "empty": b"",
           "trials 1e400": None, "trials with 5000 digits": None}
    for name, text in raw.items():
        if text is not None:
            edits[name] = (_raw(text), BAD, BAD)
    edits["trials 1e400"] = (partial(_retext, old=b'"trials": 6', new=b'"trials": 1e400'),
                             BAD, BAD)
    edits["trials with 5000 digits"] = (
        partial(_retext, old=b'"trials": 6', new=b'"trials": ' + HUGE_DIGITS.encode()),
        BAD, BAD)
    edits["a FIFO"] = (_replace_with_fifo, BAD, BAD)
    edits["a directory"] = (_replace_with_dir, BAD, BAD)

    for name, (edit, resume, report) in edits.items():
        def setup(d: Path, edit: Callable[[Path], None] = edit) -> None:
            copy_tree(base, d / "st")
            edit(d / "st" / "protocol.json")

        b.add(f"protocol.json {name}: study --resume",
              ["study", "--resume", "st", *STUDY_FLAGS], resume, setup=setup,
              group=f"protocol.json {name}", variant="study --resume")
        b.add(f"protocol.json {name}: report", ["report", "st", "--no-figures"], report,
              setup=setup, group=f"protocol.json {name}", variant="report")


def _link_to_zero(d: Path) -> None:
    chunk = sorted((d / "st" / "chunks").glob("*.parquet"))[0]
    chunk.unlink()
    chunk.symlink_to("/dev/zero")


def _replace_with_file(path: Path) -> None:
    remove(path)
    path.write_text("x")


def _retext(path: Path, old: bytes, new: bytes) -> None:
    data = path.read_bytes()
    assert old in data, (path, old)
    path.write_bytes(data.replace(old, new, 1))


def _sweep_edits(b: Builder, base: Path) -> None:
    G = "grid"
    edits: dict[str, tuple[Callable[[Path], None], frozenset[int]]] = {}

    def js(name: str, edit: Callable[[dict[str, object]], None],
           ok: frozenset[int] = BAD) -> None:
        edits[name] = (partial(_edit_json, edit=edit), ok)

    js("betas []", _set(G, "betas", value=[]))
    js("betas [NaN]", _set(G, "betas", value=[math.nan]))
    js("betas 'x'", _set(G, "betas", value="x"))
    js("betas [true]", _set(G, "betas", value=[True]))
    js("theta_ranges [[1, 0]]", _set(G, "theta_ranges", value=[[1.0, 0.0]]))
    js("theta_ranges [[0]]", _set(G, "theta_ranges", value=[[0.0]]))
    js("theta_ranges 5", _set(G, "theta_ranges", value=5))
    js("length_ratios [-1]", _set(G, "length_ratios", value=[-1.0]))
    js("chunk_trials 0", _set("chunk_trials", value=0))
    js("chunk_trials 1.5", _set("chunk_trials", value=1.5))
    js("chunk_trials true", _set("chunk_trials", value=True))
    js("chunk_trials 10**12", _set("chunk_trials", value=10**12), ANY)
    js("base.trials 300.0", _set(G, "base", "trials", value=300.0))
    js("base.trials 10**12", _set(G, "base", "trials", value=10**12), ANY)
    js("base null", _set(G, "base", value=None))
    js("unknown grid key", _set(G, "bogus", value=1))
    js("grid a list", _set(G, value=[1, 2]))
    for name, text in {"deep nesting": b"{\"grid\": " + b"[" * 100_000 + b"]" * 100_000
                       + b"}", "not UTF-8": b"\xff\xfe{}", "empty": b""}.items():
        edits[name] = (_raw(text), BAD)
    edits["a FIFO"] = (_replace_with_fifo, BAD)
    for name, (edit, ok) in edits.items():
        def setup(d: Path, edit: Callable[[Path], None] = edit) -> None:
            copy_tree(base, d / "sw")
            edit(d / "sw" / "sweep.json")

        b.add(f"sweep.json {name}: sweep (resume)", ["sweep", *_args(SWEEP, {}), *STUDY_FLAGS],
              ok, setup=setup, group=f"sweep.json {name}", variant="sweep")
        b.add(f"sweep.json {name}: report", ["report", "sw", "--no-figures"], ok, setup=setup,
              group=f"sweep.json {name}", variant="report")


def _store_files(b: Builder, base: Path) -> None:
    """File-system faults inside a stored study: a chunk, its checksum or the chunk folder
    replaced by a FIFO, a directory or a link."""
    import os

    def first(d: Path, suffix: str) -> Path:
        return sorted((d / "st" / "chunks").glob(f"*{suffix}"))[0]

    faults: dict[str, Callable[[Path], object]] = {
        "chunk a FIFO": lambda d: _replace_with_fifo(first(d, ".parquet")),
        "checksum a FIFO": lambda d: _replace_with_fifo(first(d, ".sha256")),
        "chunk a directory": lambda d: _replace_with_dir(first(d, ".parquet")),
        "checksum a directory": lambda d: _replace_with_dir(first(d, ".sha256")),
        "chunk a link to /dev/zero": _link_to_zero,
        "chunks folder a file": lambda d: _replace_with_file(d / "st" / "chunks"),
        "chunks folder missing": lambda d: remove(d / "st" / "chunks"),
        "summary.csv a FIFO": lambda d: _replace_with_fifo(d / "st" / "summary.csv"),
        "report.md a directory": lambda d: (d / "st" / "report.md").mkdir(),
        "report.md a FIFO": lambda d: os.mkfifo(d / "st" / "report.md"),
        "experiments a file": lambda d: (d / "st" / "experiments").write_text("x"),
    }
    for name, fault in faults.items():
        def setup(d: Path, fault: Callable[[Path], object] = fault) -> None:
            copy_tree(base, d / "st")
            fault(d)

        b.add(f"stored study: {name}: study --resume",
              ["study", "--resume", "st", *STUDY_FLAGS], frozenset({0, 2}), setup=setup,
              group=f"stored study: {name}", variant="study --resume")
        b.add(f"stored study: {name}: report", ["report", "st", "--no-figures"],
              frozenset({0, 2}), setup=setup, group=f"stored study: {name}", variant="report")


# -- running them --------------------------------------------------------------------------


def jobs(cases: list[CliCase], ws: Workspace, exec_mode: bool, timeout: float
         ) -> tuple[list[Job], Callable[[Job, Finished], list[Outcome]]]:
    """The jobs of ``cases`` and the function turning each finished job into outcomes."""
    by_key = {c.id: c for c in cases}
    out: list[Job] = []
    for c in cases:
        scratch = ws.scratch / c.id
        remove(scratch)
        scratch.mkdir(parents=True)
        if c.setup is not None:
            c.setup(scratch)
            copy_tree(scratch, ws.kept / c.id)
        argv = [sys.executable, "-m", "ccik.cli.main", *c.argv] if exec_mode else None
        out.append(Job(c.id, None if exec_mode else partial(cli_child, c.argv),
                       exec_argv=argv, timeout=c.timeout or timeout, cwd=scratch,
                       env={"COLUMNS": "100", **c.env},
                       watch=SERVING if c.argv[0] == "view" else None))

    def finish(job: Job, f: Finished) -> list[Outcome]:
        c = by_key[job.key]
        outcome, detail = classify(c, f)
        scratch = ws.scratch / c.id
        command = ccik_command(c.argv)
        if c.setup is not None:
            reproduce = (f"rm -rf {scratch} && cp -a {ws.kept / c.id} {scratch} && "
                         f"cd {scratch} && {command}")
        else:
            reproduce = f"mkdir -p {scratch} && cd {scratch} && {command}"
        if outcome not in FAULTS:
            remove(scratch)
            remove(ws.kept / c.id)
        return [Outcome(CATEGORY, c.id, c.family, outcome, detail, reproduce,
                        round(f.seconds, 2), c.group, c.variant)]

    return out, finish
