"""The ccik command line: demo, study options and errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccik.cli.main import main


def test_help_lists_the_commands(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for command in ("demo", "study", "bench"):
        assert command in out


def test_unknown_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["frobnicate"]) == 2
    assert "valid commands are" in capsys.readouterr().err


def test_demo_prints_the_validation_case(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    assert "kappa = [pi/2, pi/3, pi/4, pi/5]" in out
    assert "rank 6" in out
    assert "singular values" in out
    for method in ("jacobian", "dls", "vvl"):
        assert method in out
    assert "CONVERGED" in out
    assert "MAX_ITERATIONS" in out


def test_study_writes_results_and_summary(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "res"
    args = ["study", "--trials", "12", "--segments", "2", "3", "--methods", "jacobian", "vvl",
            "--out", str(out), "--no-report", "--no-progress"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "Success rate %" in text
    assert "vvl against jacobian" in text
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary.n_segments) == {2, 3}
    assert set(summary.criterion) == {"success", "pose"}
    assert (out / "protocol.json").exists()
    assert main(args) == 0  # resumes: nothing left to do
    assert "0 chunk(s) solved, 2 already done" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "message"), [
    (["--methods", "newton"], "unknown IK method 'newton'"),
    (["--trials", "0"], "trials must be >= 1"),
    (["--segments", "0"], "segments entry must be >= 1"),
    (["--theta-range", "2", "1"], "low < high"),
    (["--chunk-size", "0"], "--chunk-trials must be >= 1"),
    (["--length", "-1"], "segment_lengths entry must be in (0, inf)"),
    (["--length", "0.3", "0.2", "--segments", "3"], "at least max(segments) = 3"),
    (["--workers", "2", "--dask", "tcp://x:1"], "either --dask ADDRESS or --workers K"),
])
def test_study_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                           args: list[str], message: str) -> None:
    out = tmp_path / "bad"
    assert main(["study", "--out", str(out), "--no-progress", *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(("args", "message"), [  # issue 26, item 2
    (["--targets", "-5"], "--targets must be >= 1; got -5"),
    (["--targets", "0"], "--targets must be >= 1; got 0"),
    (["--scaling-targets", "-1"], "--scaling-targets must be >= 2"),
    (["--scaling-targets", "0"], "--scaling-targets must be >= 2"),
    (["--scaling-targets", str(10**12)], "--scaling-targets must be <= 10000000"),
    (["--segments", "-3"], "--segments entry must be >= 1"),
    (["--baseline-targets", "-1"], "--baseline-targets must be >= 1"),
    (["--targets", "50", "--baseline-targets", "60"], "--baseline-targets must be <= 50"),
    (["--seed", "-1"], "--seed must be >= 0"),
    (["--out", "/nonexistent-dir/b.json"], "--out /nonexistent-dir/b.json: the directory"),
])
def test_bench_bad_options(capsys: pytest.CaptureFixture[str], args: list[str],
                           message: str) -> None:
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_study_unknown_preset(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["study", "--preset", "huge"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "huge" in err
    assert "quick" in err


def test_study_length_option(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "mm"
    args = ["study", "--trials", "10", "--segments", "3", "--methods", "lm", "--length", "30",
            "25", "20", "--out", str(out), "--no-report", "--no-progress"]
    assert main(args) == 0
    import json

    stored = json.loads((out / "protocol.json").read_text())
    assert stored["protocol"]["segment_lengths"] == [30.0, 25.0, 20.0]
    rows = pd.read_parquet(next((out / "chunks").glob("*.parquet")))
    assert rows.success.all()
    assert (rows.position_error < 1e-8 * 25 * 4).all()


def test_study_task_option(tmp_path: Path) -> None:
    """``--task position`` with one segment: the protocol records the task and the
    stored answers reach the targets' points (checked by FK), not their rotations."""
    import json

    import ccik

    out = tmp_path / "position"
    args = ["study", "--task", "position", "--trials", "20", "--segments", "1", "2",
            "--methods", "lm", "--out", str(out), "--no-report", "--no-progress"]
    assert main(args) == 0
    stored = json.loads((out / "protocol.json").read_text())
    assert stored["protocol"]["options"]["task"] == "position"
    rows = pd.concat([pd.read_parquet(f) for f in (out / "chunks").glob("*.parquet")])
    assert rows.success.all()
    assert len(rows) == 40
    for _, row in rows.iterrows():
        robot = ccik.Robot(np.ones(row.n_segments))
        target = robot.fk(np.stack(row.target_theta), np.stack(row.target_phi))
        reached = robot.fk(np.stack(row.final_kappa), np.stack(row.final_phi))
        assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-7


def test_demo_gif_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    # issue 26, items 12 and 13: /dev/full failed with a traceback; --gif-beta was ignored
    assert main(["demo", "--gif-beta", "0.3"]) == 2
    assert "give --gif too" in capsys.readouterr().err
    assert main(["demo", "--gif", "/dev/full"]) == 2
    assert "ending in .gif" in capsys.readouterr().err
    if Path("/proc/self").is_dir():
        assert main(["demo", "--gif", "/proc/self/x.gif"]) == 2
        err = capsys.readouterr().err
        assert "--gif /proc/self/x.gif: " in err  # refused before the run
        assert "Traceback" not in err


def test_study_workers_are_bounded(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "w"
    assert main(["study", "--out", str(out), "--workers", "9" * 29, "--no-progress"]) == 2
    assert "--workers must be in 1..1024" in capsys.readouterr().err
    assert not out.exists()
