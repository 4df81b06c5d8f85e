"""Fault injection on a results directory: stored data cannot rot silently, and every fault a
user can cause is a one-line ``ccik`` error (exit status 2, no traceback).

Each corrupted directory is compared with a clean run of the same protocol: a rerun must
recompute exactly the damaged chunks and end with bitwise the clean rows; a report of a
damaged directory must say which chunks it lacks.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ccik
from ccik.cli.main import main as ccik_main
from ccik.report.writer import write_report
from ccik.study.executors import LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.runner import run_study
from ccik.study.storage import ResultsStore
from tests.study_helpers import assert_same_rows, stored_rows

SMALL = Protocol(segments=(2, 3), methods=("jacobian", "lm"), groups=2, trials=20,
                 iteration_limits=(30, 100),
                 options=ccik.SolveOptions.paper(max_iter=100, tol=1e-8, tols=(1e-4,)))
CHUNK = 10  # 8 chunks


def run(out: Path) -> int:
    """Run SMALL into ``out``; returns the number of chunks it solved."""
    result = run_study(SMALL, out, LocalExecutor(), CHUNK, show_progress=False)
    return result.chunks - result.skipped


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("clean") / "study"
    assert run(root) == 8
    return root


def copy_of(clean: Path, tmp_path: Path) -> Path:
    root = tmp_path / "study"
    shutil.copytree(clean, root)
    return root


def chunk_files(root: Path) -> list[Path]:
    return sorted((root / "chunks").glob("*.parquet"))


def test_every_single_byte_flip_is_detected_and_recomputed(clean: Path, tmp_path: Path) -> None:
    reference = stored_rows(clean)
    rng = np.random.default_rng(0)
    for trial in range(12):
        root = copy_of(clean, tmp_path / str(trial))
        files = chunk_files(root)
        target = files[rng.integers(len(files))]
        data = bytearray(target.read_bytes())
        at = int(rng.integers(len(data)))
        data[at] ^= 1 << int(rng.integers(8))
        target.write_bytes(bytes(data))
        assert run(root) == 1, (target.name, at)
        assert_same_rows(stored_rows(root), reference)


def test_zeroed_truncated_or_swapped_chunks_are_recomputed(clean: Path, tmp_path: Path) -> None:
    root = copy_of(clean, tmp_path)
    files = chunk_files(root)
    data = bytearray(files[0].read_bytes())
    data[len(data) // 3: len(data) // 3 + 64] = bytes(64)  # zstd cannot decompress this
    files[0].write_bytes(bytes(data))
    files[1].write_bytes(files[1].read_bytes()[:-40])  # truncated footer
    a, b = files[2].read_bytes(), files[3].read_bytes()  # swapped contents
    files[2].write_bytes(b)
    files[3].write_bytes(a)
    (root / "chunks" / f"{files[4].stem}.sha256").write_text("0" * 64)  # a wrong checksum
    (root / "chunks" / f"{files[5].stem}.sha256").unlink()  # killed before its checksum:
    assert run(root) == 5  # the chunk itself is whole (atomic), so it is adopted
    assert_same_rows(stored_rows(root), stored_rows(clean))


def test_chunks_from_before_checksums_are_adopted_once(clean: Path, tmp_path: Path) -> None:
    root = copy_of(clean, tmp_path)
    for sidecar in (root / "chunks").glob("*.sha256"):
        sidecar.unlink()
    files = chunk_files(root)
    files[0].write_bytes(files[0].read_bytes()[:-40])  # a damaged one is not adopted
    assert run(root) == 1
    assert len(list((root / "chunks").glob("*.sha256"))) == 8
    assert_same_rows(stored_rows(root), stored_rows(clean))


def test_report_of_a_partial_directory_names_what_is_missing(clean: Path, tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]
                                                              ) -> None:
    root = copy_of(clean, tmp_path)
    files = chunk_files(root)
    files[0].unlink()
    data = bytearray(files[1].read_bytes())
    data[200] ^= 0xFF
    files[1].write_bytes(bytes(data))
    text = write_report(root, figures=False).read_text()
    assert f"**Partial results: 2 of 8 chunks are missing or failed their checksum** " \
           f"({files[0].stem}, {files[1].stem})" in text
    assert f"{6 * CHUNK * 2:,} IK solves stored" in text  # 6 chunks of 10 trials, 2 methods
    assert ccik_main(["report", str(root), "--no-figures"]) == 0
    assert "warning: Partial results: 2 of 8 chunks" in capsys.readouterr().err
    complete = write_report(copy_of(clean, tmp_path / "complete"), figures=False).read_text()
    assert "Partial" not in complete


MALFORMED = [b"[]", b"null", b'"a string"', b'{"protocol": null}', b"\x00\xff\xfe binary",
             b"{}", b'{"protocol": {}, "chunk_trials": "10", "schema_version": 3, '
                    b'"ccik_version": "0"}',
             b'{"chunk_trials": ' + b"9" * 5000 + b"}"]  # past Python's 4300-digit int limit


@pytest.mark.parametrize("content", MALFORMED)
def test_malformed_protocol_json_is_a_one_line_error(content: bytes, clean: Path,
                                                     tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    root = copy_of(clean, tmp_path)
    (root / "protocol.json").write_bytes(content)
    for argv in (["study", "--out", str(root), "--segments", "2", "--no-report",
                  "--no-progress"], ["report", str(root)]):
        assert ccik_main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, err
        assert "is not a ccik protocol record" in err[0] or "is unreadable" in err[0], err


def test_another_schema_is_refused_another_version_is_said(clean: Path, tmp_path: Path) -> None:
    import json

    root = copy_of(clean, tmp_path)
    record = json.loads((root / "protocol.json").read_text())
    (root / "protocol.json").write_text(json.dumps({**record, "schema_version": 999}))
    with pytest.raises(ccik.ProtocolMismatchError, match="schema 999"):
        run(root)
    with pytest.raises(ccik.ProtocolMismatchError, match="schema 999"):
        write_report(root, figures=False)
    (root / "protocol.json").write_text(json.dumps({**record, "ccik_version": "0.0.1"}))
    note = ResultsStore(root, SMALL, CHUNK).open()
    assert note is not None
    assert "started by ccik 0.0.1" in note
    assert run(root) == 0  # reused, and said (the CLI prints the note)


def test_leftovers_of_a_killed_run_are_cleaned_or_accepted(clean: Path, tmp_path: Path) -> None:
    root = copy_of(clean, tmp_path)
    (root / ".tmp-protocol.json-0123").write_text("{")
    (root / "chunks" / ".tmp-n2-g0-t0-10.parquet-4567").write_bytes(b"partial")
    assert run(root) == 0
    assert not list(root.rglob(".tmp-*"))
    # killed after creating chunks/ but before protocol.json (older versions' order)
    fresh = tmp_path / "fresh"
    (fresh / "chunks").mkdir(parents=True)
    (fresh / ".tmp-protocol.json-89ab").write_text("{")
    assert run(fresh) == 8
    assert_same_rows(stored_rows(fresh), stored_rows(clean))


def test_file_system_faults_are_one_line_errors(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    cases = {a_file: "is not a directory", Path("/dev/null"): "is not a directory",
             a_file / "sub": "cannot create the results directory",
             dangling: "dangling symbolic link",
             Path("/proc/ccik-cannot-be-here"): "cannot create the results directory"}
    if os.geteuid() != 0:  # permissions do not bind root
        locked = tmp_path / "read-only"
        locked.mkdir()
        locked.chmod(0o500)
        cases[locked / "study"] = "cannot create the results directory"
    for out, message in cases.items():
        code = ccik_main(["study", "--out", str(out), "--segments", "2", "--trials", "10",
                          "--no-report", "--no-progress"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2, (out, err)
        assert len(err) == 1, (out, err)
        assert message in err[0], (out, err)


def _study(out: Path) -> list[str]:
    return [sys.executable, "-m", "ccik.cli.main", "study", "--out", str(out), "--segments",
            "4", "--methods", "lm", "--trials", "400", "--chunk-size", "50", "--no-report",
            "--no-progress"]


def _solved(output: str) -> int:
    return int(output.split(" chunk(s) solved")[0].split()[-1])


@pytest.mark.slow
def _read_until(proc: subprocess.Popen[str], text: str, timeout: float) -> str:
    """The lines ``proc`` prints up to the first holding ``text`` (or its end), read on a
    thread so that a child that never prints fails after ``timeout`` seconds, not hangs."""
    import queue
    import threading

    lines: queue.Queue[str] = queue.Queue()
    assert proc.stdout is not None
    stream = proc.stdout

    def read() -> None:
        for line in iter(stream.readline, ""):
            lines.put(line)
            if text in line:
                return
        lines.put("")

    threading.Thread(target=read, daemon=True).start()
    seen = ""
    while True:
        line = lines.get(timeout=timeout)
        seen += line
        if not line or text in line:
            return seen


def test_a_second_run_waits_for_the_lock_then_reuses(tmp_path: Path) -> None:
    from filelock import FileLock

    root = tmp_path / "shared"
    root.mkdir()
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    with FileLock(str(root / ".lock")):  # a run in progress
        waiting = subprocess.Popen(_study(root), stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True, env=env)
        # wait for the child to say it waits (however long its import takes), not a time
        seen = _read_until(waiting, "another run is writing", timeout=600)
        assert "another run is writing" in seen, seen
        assert waiting.poll() is None  # still waiting
        assert not list(root.rglob("*.parquet"))
        assert not (root / "protocol.json").exists()
    output = seen + waiting.communicate(timeout=600)[0]
    assert waiting.returncode == 0, output
    assert _solved(output) == 8, output
    # two at once: one solves everything, the other nothing, and the rows are one run's
    both = [subprocess.Popen(_study(tmp_path / "both"), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, env=env) for _ in range(2)]
    outputs = [p.communicate(timeout=300)[0] for p in both]
    assert [p.returncode for p in both] == [0, 0], outputs
    assert sorted(_solved(out) for out in outputs) == [0, 8], outputs
    assert_same_rows(stored_rows(tmp_path / "both"), stored_rows(root))


# -- errors a user can cause ---------------------------------------------------------------


@pytest.mark.parametrize("lengths", [["1", "2"], [True, True], np.array(["0.1", "0.2"]),
                                     np.array([1.0, True], dtype=object)])
def test_robot_lengths_must_be_numbers(lengths: object) -> None:
    with pytest.raises(ccik.InputTypeError, match="must be an array of real numbers"):
        ccik.Robot(lengths)  # type: ignore[arg-type]


def test_flags_must_be_booleans() -> None:
    robot = ccik.Robot([1.0, 1.0])
    with pytest.raises(ccik.InputTypeError, match="wrt_lengths must be True or False"):
        robot.jacobian([0.1, 0.1], [0.0, 0.0], wrt_lengths="yes")  # type: ignore[arg-type]


def test_iterations_and_history_are_bounded() -> None:
    with pytest.raises(ccik.InvalidOptionError, match="max_iter must be <= 1000000"):
        ccik.SolveOptions(max_iter=10**9)
    robot = ccik.Robot(np.ones(7))
    targets = np.broadcast_to(np.eye(4), (100_000, 4, 4))
    with pytest.raises(ccik.InvalidOptionError, match=r"needs [\d,.]+ GiB"):
        ccik.solve_batch(robot, targets, options=ccik.SolveOptions(max_iter=10**6),
                         history=True)


def test_status_prints_its_name() -> None:
    res = ccik.solve(ccik.Robot([1.0, 1.0]), np.eye(4))
    assert str(res.status) == "CONVERGED"
    assert f"{res.status}" == "CONVERGED"
    assert res.physical


@pytest.mark.parametrize(("argv", "message"), [
    (["--segments", "128"], "segments entry must be <= 127"),
    (["--threads", "0"], "threads must be >= 1"),
    (["--groups", "40000"], "groups must be <= 32767"),
])
def test_study_options_are_refused_before_anything_is_written(
        argv: list[str], message: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "never"
    assert ccik_main(["study", "--out", str(out), "--trials", "1", "--no-report",
                      "--no-progress", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert message in err[0], err
    assert not out.exists()


def test_gif_into_a_missing_directory_is_refused_at_once(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    assert ccik_main(["demo", "--gif", str(tmp_path / "missing" / "run.gif")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("segments", [(1,), (2,), (3,)])
def test_claims_that_the_data_cannot_test_say_so(segments: tuple[int, ...],
                                                  tmp_path: Path) -> None:
    protocol = Protocol(segments=segments, groups=1, trials=12, iteration_limits=(30, 100),
                        options=ccik.SolveOptions.paper(max_iter=100, tol=1e-8, tols=(1e-4,)))
    run_study(protocol, tmp_path / "s", LocalExecutor(), 12, show_progress=False)
    text = write_report(tmp_path / "s", figures=False).read_text()
    assert "not testable" in text
    if segments != (3,):
        assert "a trend needs two" in text


# -- rough edges ---------------------------------------------------------------------------


def test_version_and_help_texts(capsys: pytest.CaptureFixture[str]) -> None:
    assert ccik_main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"ccik {ccik.__version__}"
    with pytest.raises(SystemExit):
        ccik_main(["study", "--help"])
    text = " ".join(capsys.readouterr().out.replace("│", " ").split())  # unwrapped
    assert "{None}" not in text
    assert "(default: None)" not in text
    assert "3.6 million" in text  # the paper preset, four methods
    assert Protocol().replace(groups=15, trials=10_000).solves == 3_600_000
    with pytest.raises(SystemExit):
        ccik_main(["report", "--help"])
    assert "``" not in capsys.readouterr().out


def test_batch_repr_is_a_summary_and_statuses_have_names() -> None:
    robot = ccik.Robot([1.0, 1.0])
    T = robot.fk(np.full((1000, 2), 0.5), np.zeros((1000, 2)))
    batch = ccik.solve_batch(robot, T)
    assert len(repr(batch)) < 300
    assert "targets=1000" in repr(batch)
    assert batch.status_names()[:2] == ["CONVERGED", "CONVERGED"]


def test_figures_of_an_agreeing_criterion_are_left_out(clean: Path, tmp_path: Path) -> None:
    """jacobian and lm have no virtual lengths: the paper's criterion gives the same hits as
    ccik's, so its two figures would repeat the main ones."""
    root = copy_of(clean, tmp_path)
    (root / "criteria.png").write_bytes(b"stale")
    text = write_report(root).read_text()
    assert "agree on every stored trial" in text
    assert not (root / "criteria.png").exists()
    assert not (root / "success_curves_pose.png").exists()
    assert (root / "success_curves.png").exists()


def test_a_report_that_cannot_be_written_is_a_one_line_error(
        clean: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = copy_of(clean, tmp_path)
    (root / "report.md").unlink(missing_ok=True)
    (root / "report.md").mkdir()  # in the way (as a read-only directory would be)
    assert ccik_main(["report", str(root), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert f"{root / 'report.md'} is not a regular file" in err[0], err


# -- issue 26, items 12 and 13: files a user can hand ccik ------------------------------


def test_a_robot_file_that_is_not_utf8_is_a_one_line_error(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]
                                                           ) -> None:
    bad = tmp_path / "robot.toml"
    bad.write_bytes(b'name = "\xff\xfe"\nlengths = [1.0]\n')
    with pytest.raises(ccik.RobotFileError, match="is not UTF-8 text"):
        ccik.Robot.from_file(bad)
    for command in (["solve", str(bad), "--position", "0", "0", "1"],
                    ["study", "--robot", str(bad), "--out", str(tmp_path / "s")]):
        assert ccik_main(command) == 2
        err = capsys.readouterr().err
        assert "is not UTF-8 text" in err
        assert "Traceback" not in err


def test_a_deeply_nested_robot_file_is_a_robot_file_error(tmp_path: Path) -> None:
    deep = tmp_path / "deep.toml"
    deep.write_text("lengths = [1.0]\nx = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ccik.RobotFileError, match=r"deep\.toml"):
        ccik.Robot.from_file(deep)


def test_a_fifo_as_a_robot_file_or_protocol_is_refused_not_read(tmp_path: Path) -> None:
    fifo = tmp_path / "robot.toml"
    os.mkfifo(fifo)  # reading it would block forever
    with pytest.raises(ccik.RobotFileError, match="not a regular file"):
        ccik.Robot.from_file(fifo)
    root = tmp_path / "study"
    root.mkdir()
    os.mkfifo(root / "protocol.json")
    with pytest.raises(ccik.StudyError, match="not a regular file"):
        run_study(Protocol(segments=(2,), groups=1, trials=4, methods=("lm",)), root,
                  LocalExecutor(), 4, show_progress=False)


def test_a_deeply_nested_or_zero_chunk_protocol_is_a_study_error(tmp_path: Path) -> None:
    root = tmp_path / "study"
    protocol = Protocol(segments=(2,), groups=1, trials=4, methods=("lm",))
    run_study(protocol, root, LocalExecutor(), 4, show_progress=False)
    record = json.loads((root / "protocol.json").read_text())
    record["chunk_trials"] = 0
    (root / "protocol.json").write_text(json.dumps(record))
    with pytest.raises(ccik.StudyError, match="'chunk_trials' is 0"):
        write_report(root)
    (root / "protocol.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ccik.StudyError, match="is unreadable"):
        write_report(root)


def test_bounds_on_robots_and_actuators() -> None:
    with pytest.raises(ccik.InvalidOptionError, match="count must be <= 64"):
        ccik.Robot([1.0, 1.0], actuators=ccik.Tendons(radius=0.1, count=10**7))
    with pytest.raises(ccik.InvalidOptionError, match="at most 1000 segments"):
        ccik.Robot(np.ones(10**6))


def test_a_chunk_without_its_checksum_file_is_adopted_only_if_its_pages_verify(
        clean: Path, tmp_path: Path) -> None:
    # issue 26, item 8: with the sidecar gone and one bit flipped, a chunk was adopted
    # whenever it decoded (a method read back as 'jacocian'); now the pages' CRC-32 and the
    # rows' content hash in the footer vouch (a flip in a page header, which no CRC covers,
    # changed a verified page's values: within_limits, trial 31 of this seed)
    reference = stored_rows(clean)
    rng = np.random.default_rng(8)
    for trial in range(40):
        root = copy_of(clean, tmp_path / str(trial))
        target = chunk_files(root)[int(rng.integers(8))]
        (root / "chunks" / f"{target.stem}.sha256").unlink()
        data = bytearray(target.read_bytes())
        at = int(rng.integers(4, len(data) - 8))  # anywhere but the magic bytes
        data[at] ^= 1 << int(rng.integers(8))
        target.write_bytes(bytes(data))
        assert run(root) in (0, 1)  # adopted (a flip no page holds) or recomputed
        assert_same_rows(stored_rows(root), reference)  # either way: the original rows
        assert target.read_bytes() != bytes(data)  # written afresh: no changed byte kept


def test_a_chunk_without_page_checksums_or_checksum_file_is_recomputed(
        clean: Path, tmp_path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    root = copy_of(clean, tmp_path)
    target = chunk_files(root)[0]
    table = pq.read_table(target)
    meta = dict(table.schema.metadata)
    del meta[b"ccik.page_checksums"]  # as an older ccik wrote it
    sink = pa.BufferOutputStream()
    pq.write_table(table.replace_schema_metadata(meta), sink, compression="zstd")
    target.write_bytes(sink.getvalue().to_pybytes())
    (root / "chunks" / f"{target.stem}.sha256").unlink()
    assert run(root) == 1
    assert_same_rows(stored_rows(root), stored_rows(clean))
