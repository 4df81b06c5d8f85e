"""The report's experiments are stored beside the chunks (checksummed, resumable) and the
report only reads them: it never solves, and says what is missing and how to get it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import ccik
from ccik.cli.main import main
from ccik.experiments import codec
from ccik.experiments.report_runs import EXPERIMENTS, compute, planned
from ccik.experiments.stored import experiment_path, load_runs, store_experiments
from ccik.experiments.validation_case import traced_run
from ccik.report.writer import REPORT_FILE, write_report
from ccik.study.data import StudyData
from ccik.study.executors import LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.runner import run_study
from ccik.study.storage import checksum_path

SMALL = Protocol(segments=(2, 3), groups=1, trials=16)
"""Every method, lm included: every experiment runs (8 targets per n)."""
NAMES = [e.name for e in EXPERIMENTS]


@pytest.fixture
def study(tmp_path: Path) -> Path:
    """A complete stored study with its experiments, as ``ccik study`` leaves it."""
    root = tmp_path / "study"
    run_study(SMALL, root, LocalExecutor(), 8, show_progress=False)
    assert store_experiments(StudyData(root)) == NAMES
    return root


@pytest.fixture
def no_solving(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every IK entry point raises."""
    import ccik.solvers.solve as solve_module

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the report solved")

    for module in (ccik, solve_module):
        for name in ("solve", "solve_batch", "solve_all"):
            monkeypatch.setattr(module, name, refuse)


def _report(root: Path, capsys: pytest.CaptureFixture[str]) -> tuple[str, str]:
    assert main(["report", str(root), "--no-figures"]) == 0
    return (root / REPORT_FILE).read_text(), capsys.readouterr().err


def test_the_report_of_a_stored_study_never_solves(study: Path, no_solving: None,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(study)]) == 0
    text = (study / REPORT_FILE).read_text()
    assert "## The validation case against the step factor" in text
    assert "### Harder targets: theta ~ U(0, pi)" in text
    assert "Missing sections" not in text
    assert (study / "mechanism.png").exists()
    assert "warning" not in capsys.readouterr().err


def test_stored_experiments_give_the_report_of_live_ones(study: Path) -> None:
    data = StudyData(study)
    live = (write_report(study, data=data, runs=compute(data), figures=False).read_text())
    stored = write_report(study, data=data, figures=False).read_text()
    assert stored == live


def test_each_experiment_file_is_checksummed_and_names_its_protocol(study: Path) -> None:
    import hashlib

    for name in NAMES:
        path = experiment_path(study, name)
        assert checksum_path(path).read_text() == hashlib.sha256(path.read_bytes()).hexdigest()
        record = json.loads(path.read_text())
        assert record["experiment"] == name
        assert record["protocol"] == json.loads(json.dumps(SMALL.to_json()))


def test_a_flipped_byte_is_reported_then_recomputed_by_the_next_study_run(
        study: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = experiment_path(study, "ablations")
    original = target.read_bytes()
    others = {n: experiment_path(study, n).stat().st_mtime_ns for n in NAMES if n != "ablations"}
    flipped = bytearray(original)
    flipped[len(flipped) // 2] ^= 0x01
    target.write_bytes(bytes(flipped))
    assert load_runs(StudyData(study)).absent == {"ablations": "failed its checksum"}
    text, err = _report(study, capsys)
    assert "(failed its checksum)" in text
    assert f"`ccik study --resume {study}`" in text
    assert "Its ablations: not in the stored results" in text
    assert "### Any length unit" in text  # the other experiments are still shown
    assert err.count("ccik report: warning:") == 1
    assert "ccik report: warning: Missing sections" in err
    assert main(["study", "--resume", str(study), "--no-progress"]) == 0
    assert target.read_bytes() == original  # recomputed, bitwise the same
    assert {n: experiment_path(study, n).stat().st_mtime_ns for n in others} == others
    assert "Missing sections" not in (study / REPORT_FILE).read_text()


@pytest.mark.parametrize("damage", ["delete", "truncate", "no checksum", "other protocol"])
def test_a_damaged_experiment_file_is_recomputed(study: Path, damage: str) -> None:
    target = experiment_path(study, "validation_case")
    original = target.read_bytes()
    if damage == "delete":
        target.unlink()
    elif damage == "truncate":
        target.write_bytes(original[:1000])
    elif damage == "no checksum":
        checksum_path(target).unlink()
    else:
        from ccik.study.storage import write_checksummed

        record = json.loads(original)
        record["protocol"]["seed"] += 1
        write_checksummed(target, json.dumps(record).encode())
    runs = load_runs(StudyData(study))
    assert set(runs.absent) == {"validation_case"}
    assert runs.validation is None
    assert store_experiments(StudyData(study)) == ["validation_case"]
    assert target.read_bytes() == original


def test_a_missing_experiment_leaves_its_sections_out_and_names_the_command(
        study: Path, no_solving: None, capsys: pytest.CaptureFixture[str]) -> None:
    write_report(study)  # the figures of a full report
    experiment_path(study, "validation_case").unlink()
    assert main(["report", str(study)]) == 0
    text = (study / REPORT_FILE).read_text()
    assert "**Missing sections: 1 of the report's experiments are not stored** " \
           "(`experiments/validation_case.json` (not computed))" in text
    assert "Left out: the mechanism figure, the validation case" in text
    assert f"`ccik study --resume {study}` computes them (the stored chunks are kept)" in text
    assert "## The validation case against the step factor" not in text
    assert "mechanism.png" not in text
    assert not (study / "mechanism.png").exists()  # an earlier report's copy is removed
    assert "| validation |" not in text  # its claims are not judged
    assert "## Which of the paper's claims hold" in text
    assert "ccik report: warning: Missing sections" in capsys.readouterr().err


def test_an_older_results_directory_reports_without_its_experiments(
        study: Path, no_solving: None, capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    shutil.rmtree(study / "experiments")
    text, err = _report(study, capsys)
    assert f"{len(planned(SMALL))} of the report's experiments are not stored" in text
    assert "## Beyond the paper" in text
    assert "Missing sections" in err


def test_a_partial_study_says_its_experiments_wait_for_the_chunks(
        study: Path, no_solving: None, capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    shutil.rmtree(study / "experiments")
    next(iter(sorted((study / "chunks").glob("n3-*.parquet")))).unlink()
    with pytest.raises(ccik.StudyError, match="lacks 1 chunk"):
        store_experiments(StudyData(study))
    text, _ = _report(study, capsys)
    assert "**Partial results: 1 of 4 chunks are missing" in text
    assert (f"they are computed once every chunk is stored: `ccik study --resume {study}` "
            "completes the chunks, then computes them") in text


def test_experiments_stay_valid_when_a_chunk_is_lost(study: Path, no_solving: None,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    next(iter(sorted((study / "chunks").glob("n3-*.parquet")))).unlink()
    text, _ = _report(study, capsys)
    assert "Partial results" in text
    assert "Missing sections" not in text
    assert "## The validation case against the step factor" in text


def test_resume_refuses_protocol_options(study: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "--resume", str(study), "--trials", "5", "--no-progress"]) == 2
    assert "--resume reads the protocol" in capsys.readouterr().err
    assert main(["study", "--resume", str(study), "--chunk-size", "5", "--no-progress"]) == 2
    assert "written with --chunk-trials 8" in capsys.readouterr().err


def test_a_traced_result_decodes_bitwise() -> None:
    res = traced_run("vvl", ccik.SolveOptions.paper(beta=0.5, tols=(1e-4, 1e-6)))
    back = codec.decode_result(json.loads(json.dumps(codec.encode_result(res))))
    assert back.history is not None
    assert res.history is not None
    for name in ("kappa", "phi", "lengths", "error"):
        a, b = getattr(res.history, name), getattr(back.history, name)
        assert a.dtype == b.dtype
        assert a.tobytes() == b.tobytes()
        assert not b.flags.writeable
    for name in ("kappa", "phi", "lengths"):
        assert getattr(res, name).tobytes() == getattr(back, name).tobytes()
    for name in ("success", "status", "iterations", "error", "length_error", "position_error",
                 "rotation_error", "criterion", "tol", "position_tol", "rotation_tol",
                 "max_bending", "coiled", "actuators"):
        assert getattr(back, name) == getattr(res, name), name
    assert dict(back.first_hit) == dict(res.first_hit)
    assert dict(back.pose_first_hit) == dict(res.pose_first_hit)
    assert type(back.status) is type(res.status)


def test_non_finite_outcomes_survive_the_file() -> None:
    from ccik.experiments.outcome import Outcome

    table = {("lm", 2): Outcome(100.0, 100.0, float("nan"), float("nan"))}
    back = codec.decode_outcomes(json.loads(json.dumps(codec.encode_outcomes(table))), str)
    assert np.isnan(back[("lm", 2)].median_iterations)
    assert back[("lm", 2)].within_long == 100.0
