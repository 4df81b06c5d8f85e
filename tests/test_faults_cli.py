"""Faults a user can cause through the command line and the study's files (issue 26, items
12 and 13): every one is refused up front in one line with exit status 2 (no traceback, no
hang, no silent acceptance), or, where the input means the same thing, handled correctly.

Each edited ``protocol.json`` is checked through the three ways of reading it (``ccik
report``, ``ccik study --resume`` and ``ccik study`` with the study's own options), which
must agree; partial studies are checked against the rows of their chunk files.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from ccik.cli.main import main as ccik_main
from ccik.errors import CcikError, StudyError
from ccik.study.protocol import Protocol
from ccik.study.storage import ResultsStore, open_existing

OPTIONS = ["--trials", "10", "--segments", "2", "3", "--methods", "jacobian", "dls",
           "--chunk-trials", "5"]
"""The study of these tests (quick preset: 1 group): 2 n x 2 chunks of 5 trials."""
QUIET = ["--no-report", "--no-progress"]
TIMEOUT = 300
"""Seconds a ``ccik`` process gets to exit (a few are needed; a hang never exits)."""


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("study") / "s"
    assert ccik_main(["study", *OPTIONS, *QUIET, "--out", str(root)]) == 0
    assert len(list((root / "chunks").glob("*.parquet"))) == 4
    return root


def edited(study: Path, tmp_path: Path, **changes: Any) -> Path:
    """A copy of ``study`` whose protocol.json has ``changes`` in its protocol."""
    root = tmp_path / "edited"
    shutil.copytree(study, root)
    record = json.loads((root / "protocol.json").read_text())
    record["protocol"].update(changes)
    (root / "protocol.json").write_text(json.dumps(record, indent=2))
    return root


def files_of(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "chunks").iterdir())}


def errors(capsys: pytest.CaptureFixture[str], command: str) -> str:
    """The one error line of ``ccik COMMAND`` just run, without its prefix."""
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    prefix = f"ccik {command}: error: "
    assert err[0].startswith(prefix), err
    return err[0].removeprefix(prefix)


def all_three_refuse(root: Path, capsys: pytest.CaptureFixture[str]) -> str:
    """Run report, study --resume and study with the study's options on ``root``: each must
    refuse it with the same message and leave its files alone; returns the message."""
    before = files_of(root), (root / "protocol.json").read_bytes()
    messages = []
    for argv in (["report", str(root), "--no-figures"],
                 ["study", "--resume", str(root), *QUIET],
                 ["study", *OPTIONS, *QUIET, "--out", str(root)]):
        assert ccik_main(argv) == 2, argv
        messages.append(errors(capsys, argv[0]))
    assert messages[0] == messages[1] == messages[2], messages
    assert (files_of(root), (root / "protocol.json").read_bytes()) == before
    return messages[0]


@pytest.mark.parametrize(("changes", "expected"), [
    ({"trials": 10.0}, "trials must be an integer; got 10.0"),
    ({"groups": True}, "groups must be an integer; got True"),
    ({"seed": 0.0}, "seed must be an integer; got 0.0"),
    ({"segments": "23"}, "segments must be a list; got '23'"),
    ({"segments": [2.0, 3]}, "segments entry must be an integer; got 2.0"),
    ({"methods": "jacobian"}, "methods must be a list; got 'jacobian'"),
    ({"methods": [1, "dls"]}, "methods must be names of IK methods; got 1"),
    ({"segment_lengths": 1.0}, "segment_lengths must be a list; got 1.0"),
    ({"iteration_limits": 500}, "iteration_limits must be a list; got 500"),
    ({"theta_range": 1.5}, "theta_range must be a list; got 1.5"),
    ({"phi_range": None}, "phi_range must be a list; got None"),
])
def test_a_mistyped_protocol_is_refused_alike_by_study_and_report(
        study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        changes: dict[str, Any], expected: str) -> None:
    root = edited(study, tmp_path, **changes)
    message = all_three_refuse(root, capsys)
    assert message == (f"{root}/protocol.json holds an invalid protocol: {expected}; restore "
                       f"the file as ccik wrote it, or choose another directory")


def test_trials_and_chunks_beyond_their_bounds_are_refused_before_planning(
        study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    huge = edited(study, tmp_path / "huge", trials=10**12)
    with pytest.raises(StudyError, match=r"trials must be <= 1000000000 \(stored as int32\)"):
        open_existing(huge)  # before: accepted, then a plan of 2e11 chunks never ended
    assert "got 1000000000000" in all_three_refuse(huge, capsys)
    many = edited(study, tmp_path / "many", trials=10**9)  # valid, but 4e8 chunks of 5
    with pytest.raises(CcikError, match=r"would have 400,000,000 chunks"):
        open_existing(many)
    for argv in (["report", str(many)], ["study", "--resume", str(many), *QUIET]):
        assert ccik_main(argv) == 2
        assert errors(capsys, argv[0]).startswith(
            "the study would have 400,000,000 chunks (2 n x 1 groups x 200,000,000 chunks of "
            "5 trials); at most 1,000,000")
    with pytest.raises(CcikError, match=r"would have 2,000,000 chunks"):
        ResultsStore(tmp_path / "new", Protocol(segments=(2, 3), groups=1, trials=10**6), 1)
    out = tmp_path / "never"
    assert ccik_main(["study", "--trials", "1000000", "--segments", "2", "3", "--chunk-trials",
                      "1", *QUIET, "--out", str(out)]) == 2
    assert "would have 2,000,000 chunks" in errors(capsys, "study")
    assert not out.exists()


def test_equal_values_written_otherwise_still_match_the_chunks(
        study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``segment_lengths: [1]`` and ``theta_range: [0, ...]`` mean what ccik wrote (1.0,
    0.0): every chunk still counts, none is solved again."""
    theta = json.loads((study / "protocol.json").read_text())["protocol"]["theta_range"]
    root = edited(study, tmp_path, segment_lengths=[1], theta_range=[0, theta[1]])
    before = files_of(root)
    assert ccik_main(["report", str(root), "--no-figures"]) == 0
    assert "no complete chunk" not in capsys.readouterr().err
    assert "40 IK solves stored" in (root / "report.md").read_text()  # 10 x 2 n x 2 methods
    assert ccik_main(["study", "--resume", str(root), *QUIET]) == 0
    assert "0 chunk(s) solved, 4 already done" in capsys.readouterr().out
    assert {k: v for k, v in files_of(root).items() if k.endswith((".parquet", ".sha256"))} \
        == {k: v for k, v in before.items() if k.endswith((".parquet", ".sha256"))}


def test_a_protocol_changed_after_its_chunks_is_refused_not_recomputed(
        study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = edited(study, tmp_path, seed=1)
    before = files_of(root)
    for argv in (["report", str(root), "--no-figures"],
                 ["study", "--resume", str(root), *QUIET]):
        assert ccik_main(argv) == 2
        message = errors(capsys, argv[0])
        assert f"all 4 chunks in {root}/chunks" in message
        assert f"were written for another protocol than {root}/protocol.json (seed: the " \
               f"chunks 0, protocol.json 1)" in message
        assert "it was changed after the chunks were written" in message
    assert ccik_main(["study", *OPTIONS, "--seed", "1", *QUIET, "--out", str(root)]) == 2
    assert "were written for another protocol" in errors(capsys, "study")
    assert files_of(root) == before  # nothing recomputed over the old chunks


def _success_cell(root: Path, n: int, method: str, limit: int, tol_index: int) -> str:
    """The report's success cell, computed from the chunk files directly."""
    table = pq.read_table(sorted((root / "chunks").glob("*.parquet"))).to_pandas()
    rows = table[(table.n_segments == n) & (table.method == method)]
    hits = np.array([h[tol_index] for h in rows.first_hit])
    return f"{100 * np.mean((hits >= 0) & (hits <= limit)):.1f} ("


@pytest.mark.parametrize("absent", [2, 3])
def test_a_report_of_a_partial_study_covers_the_stored_n_and_names_the_others(
        study: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], absent: int) -> None:
    root = tmp_path / "partial"
    shutil.copytree(study, root)
    for path in (root / "chunks").glob(f"n{absent}-*"):
        path.unlink()
    present = 5 - absent
    assert ccik_main(["report", str(root)]) == 0  # before: KeyError in StudyData.runs
    err = " ".join(capsys.readouterr().err.split())  # the warning is wrapped
    assert "Traceback" not in err
    assert f"n = {absent} has no stored chunk and is left out" in err
    text = (root / "report.md").read_text()
    assert f"n = {absent} has no stored chunk and is left out of them; `ccik study --resume " \
           f"{root}`" in text
    assert f"| segments n | 2, 3 (no chunk of n = {absent} stored yet)" in text
    assert "20 IK solves stored" in text
    rows = [line for line in text.splitlines()
            if re.match(r"\| [23] \| (jacobian|dls) \| ", line)]  # the success rates
    assert len(rows) == 2
    assert {line[2] for line in rows} == {str(present)}
    jacobian = next(line for line in rows if f"| {present} | jacobian |" in line)
    assert jacobian.split(" | ")[2].startswith(_success_cell(root, present, "jacobian", 30, 0))
    for figure in ("workspace.png", "success_curves.png", "success_bars.png",
                   "iterations_ecdf.png", "failures.png"):
        assert (root / figure).stat().st_size > 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ccik(*args: str) -> subprocess.CompletedProcess[str]:
    """Run ``ccik`` in its own process (a hang there cannot hang the tests)."""
    return subprocess.run([sys.executable, "-m", "ccik.cli.main", *args], capture_output=True,
                          text=True, timeout=TIMEOUT)


@pytest.mark.parametrize(("host", "message"), [
    ("999.1.1.1", "--host must be an IP address (e.g. 127.0.0.1, 0.0.0.0, ::1) or a host "
                  "name; got '999.1.1.1'"),
    ("1.2.3", "--host must be an IP address"),
    ("bad..name", "--host must be an IP address"),
    ("192.0.2.1", "--host 192.0.2.1 --port"),  # TEST-NET-1: no address of this machine
])
def test_view_refuses_a_host_it_cannot_listen_on(host: str, message: str) -> None:
    result = _ccik("view", "--host", host, "--port", str(_free_port()))
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert message in result.stderr
    if host == "192.0.2.1":
        assert "cannot listen there (" in result.stderr


@pytest.mark.parametrize(("where", "message"), [
    ("file", "exists and is not a directory; give a directory"),
    ("file/sub", "cannot create it (Not a directory)"),
    ("/dev/full", "exists and is not a directory"),
    ("/proc/ccik-view", "cannot create it ("),
])
def test_view_refuses_a_save_dir_it_could_not_write(tmp_path: Path, where: str,
                                                    message: str) -> None:
    pytest.importorskip("viser")
    if where.startswith("/") and not Path(where).parent.exists():
        pytest.skip(f"no {Path(where).parent} here")
    (tmp_path / "file").write_text("not a directory")
    save_dir = where if where.startswith("/") else str(tmp_path / where)
    result = _ccik("view", "--save-dir", save_dir, "--port", str(_free_port()))
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert f"ccik view: error: --save-dir {save_dir}" in result.stderr
    assert message in result.stderr


TENDONS = "examples/robots/tendon-3section.toml"  # max_bending pi/2 per section


@pytest.mark.parametrize(("argv", "message"), [
    (["study", "--robot", TENDONS, "--theta-range", "3", "4"],  # before: a ValueError
     "theta_range starts at 3 rad, beyond the bending limit of segment 1 of the robot "
     "(1.571 rad)"),
    (["study", "--segments", "2", "--theta-range", "0", "1e30"],  # before: accepted
     "theta_range must lie within [-12.5664, 12.5664] rad (two turns"),
    (["sweep", "--segments", "2", "--theta-ranges", "0", "1e30", "--betas", "0.5",
      "--ratios", "0.5"], "theta_range must lie within [-12.5664, 12.5664] rad"),
])
def test_target_ranges_beyond_any_bending_are_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str],
        message: str) -> None:
    out = tmp_path / "out"
    assert ccik_main([*argv, "--trials", "2", *QUIET, "--out", str(out)]) == 2
    assert message in errors(capsys, argv[0])
    assert not out.exists()


SMALL_BENCH = ["bench", "--no-cold", "--segments", "2", "--methods", "jacobian", "--targets",
               "1", "--baseline-targets", "1", "--scaling-targets", "2", "--out"]


NOT_REGULAR = "is not a regular file (a device, FIFO or socket)"


@pytest.mark.parametrize(("command", "where", "message"), [
    (SMALL_BENCH, "/dev/full", NOT_REGULAR),  # before: a traceback after the timings
    (SMALL_BENCH, "fifo.json", NOT_REGULAR),  # before: a hang (waiting for a reader)
    (SMALL_BENCH, "/proc/ccik.json", "cannot write in /proc ("),  # before: a traceback
    (["demo", "--gif"], "fifo.gif", NOT_REGULAR),  # before: a hang
    (["demo", "--gif"], "/proc/ccik.gif", "cannot write in /proc ("),  # before: after the run
])
def test_an_output_file_that_cannot_be_written_is_refused_before_the_work(
        tmp_path: Path, command: list[str], where: str, message: str) -> None:
    if where.startswith("/") and not Path(where).parent.exists():
        pytest.skip(f"no {Path(where).parent} here")
    path = where if where.startswith("/") else str(tmp_path / where)
    if where.startswith("fifo"):
        os.mkfifo(path)
    result = _ccik(*command, path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(f"ccik {command[0]}: error: {command[-1]} {path}")
    assert result.stderr.count("\n") == 1, result.stderr
    assert message in result.stderr


@pytest.mark.parametrize("suffix", [".parquet", ".sha256"])
def test_a_fifo_among_the_chunks_is_a_missing_chunk_not_a_hang(
        study: Path, tmp_path: Path, suffix: str) -> None:
    root = tmp_path / "fifo"
    shutil.copytree(study, root)
    victim = sorted((root / "chunks").glob(f"*{suffix}"))[0]
    victim.unlink()
    os.mkfifo(victim)
    result = _ccik("report", str(root), "--no-figures")  # before: waited for a writer
    assert result.returncode == 0, result.stderr
    text = (root / "report.md").read_text()
    assert f"**Partial results: 1 of 4 chunks are missing or failed their checksum** " \
           f"({victim.stem})" in text
    assert "30 IK solves stored" in text


@pytest.mark.parametrize(("argv", "name"), [
    (["report", "{root}", "--no-figures"], "report.md"),  # before: a hang (no reader)
    (["study", "--resume", "{root}", *QUIET], "summary.csv"),  # before: a hang, after the run
    (["study", "--resume", "{root}", "--no-progress"], "report.md"),
])
def test_a_report_or_summary_that_is_not_a_regular_file_is_refused(
        study: Path, tmp_path: Path, argv: list[str], name: str) -> None:
    root = tmp_path / "s"
    shutil.copytree(study, root)
    (root / name).unlink(missing_ok=True)
    os.mkfifo(root / name)
    reader = os.open(root / name, os.O_RDONLY | os.O_NONBLOCK)  # the old code did not hang
    try:
        result = _ccik(*[a.format(root=root) for a in argv])
        assert result.returncode == 2, result.stderr
        assert f"{root / name} is not a regular file" in result.stderr, result.stderr
        assert result.stderr.count("\n") == 1, result.stderr
        assert os.read(reader, 100) == b""  # nothing was written into it
    finally:
        os.close(reader)


SWEEP = ["sweep", "--betas", "0.5", "--ratios", "0.5", "--segments", "2", "--trials", "2",
         "--chunk-trials", "2", *QUIET]


def test_a_sweep_of_no_iterations_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sw"
    assert ccik_main([*SWEEP, "--max-iter", "0", "--out", str(out)]) == 2  # before: ran
    assert "max_iter) must be at least 1" in errors(capsys, "sweep")
    assert not out.exists()


@pytest.mark.parametrize("value", [0, True, -3, 10**12])
def test_a_sweep_record_with_a_chunk_size_out_of_range_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], value: Any) -> None:
    out = tmp_path / "sw"
    assert ccik_main([*SWEEP, "--out", str(out)]) == 0
    record = json.loads((out / "sweep.json").read_text())
    record["chunk_trials"] = value
    (out / "sweep.json").write_text(json.dumps(record))
    assert ccik_main(["report", str(out), "--no-figures"]) == 2  # before: a report
    message = errors(capsys, "report")
    assert "sweep.json" in message, message
    assert "chunk_trials" in message, message
    assert not (out / "report.md").exists()


@pytest.mark.parametrize(("q", "rotation"), [
    (["1e-300", "0", "0", "0"], np.eye(3)),  # before: refused as zero
    (["0", "0", "0", "1e300"], np.diag([-1.0, -1.0, 1.0])),  # before: a NaN rotation
    (["0", "5e-324", "0", "0"], np.diag([1.0, -1.0, -1.0])),
])
def test_a_quaternion_of_any_scale_is_normalised(
        capsys: pytest.CaptureFixture[str], q: list[str], rotation: np.ndarray) -> None:
    from ccik.cli.solve import target_and_task

    T, task = target_and_task((0.01, 0.02, 0.07), tuple(map(float, q)),  # type: ignore[arg-type]
                              None, None)
    assert task == "pose"
    assert np.allclose(T[:3, :3], rotation, atol=1e-15)
