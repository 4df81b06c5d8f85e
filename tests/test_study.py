"""The study: protocol, determinism across executors and chunkings, storage, summaries."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import ccik
from ccik.study.chunks import chunk_joints, plan
from ccik.study.executors import DaskExecutor, LocalExecutor
from ccik.study.protocol import PRESETS, Protocol
from ccik.study.runner import run_study
from ccik.study.stats import wilson_interval
from ccik.study.storage import ResultsStore
from ccik.study.summary import SUMMARY_COLUMNS, summarize
from tests.study_helpers import assert_same_rows, stored_rows

SMALL = Protocol(segments=(2, 4), methods=("jacobian", "vvl"), groups=2, trials=30,
                 iteration_limits=(30, 100),
                 options=ccik.SolveOptions.paper(max_iter=100, tol=1e-8, tols=(1e-4,)))


def run_local(protocol: Protocol, out: Path, chunk: int) -> ResultsStore:
    return run_study(protocol, out, LocalExecutor(), chunk, show_progress=False).store


def test_presets() -> None:
    paper = PRESETS["paper"]
    assert paper.replace(methods=("jacobian", "dls", "vvl")).solves == 15 * 10_000 * 6 * 3
    assert paper.solves == 15 * 10_000 * 6 * 4 == 3_600_000  # with lm
    assert PRESETS["quick"].solves == 1000 * 6 * 4
    assert paper.replace(methods=("auto", "jacobian")).methods == ("lm", "jacobian")
    assert PRESETS["quick"].theta_range == (0.0, math.pi / 2)
    assert Protocol.from_json(json.loads(json.dumps(SMALL.to_json()))) == SMALL
    assert PRESETS["paper"].tolerances == (1e-4, 1e-6, 1e-8)
    assert PRESETS["paper"].options.criterion == "twist"  # the paper's conventions
    stored = SMALL.to_json()
    del stored["groups"]
    with pytest.raises(ccik.InvalidOptionError,
                       match=r"missing field\(s\) of protocol: \['groups'\]"):
        Protocol.from_json(stored)


@pytest.mark.parametrize(("changes", "pattern"), [
    ({"methods": ("newton",)}, "unknown IK method 'newton'"),
    ({"methods": ()}, "methods must not be empty"),
    ({"segments": (0, 2)}, "segments entry must be >= 1"),
    ({"segments": ()}, "segments must not be empty"),
    ({"trials": 0}, "trials must be >= 1"),
    ({"groups": 0}, "groups must be >= 1"),
    ({"theta_range": (1.0, 0.5)}, r"theta_range must have low < high; got \(1, 0\.5\)"),
    ({"theta_range": (0.5, 0.5)}, "low < high"),
    ({"iteration_limits": ()}, "iteration_limits must not be empty"),
    ({"iteration_limits": (30, 60)}, r"largest iteration limit \(60\) must equal "
                                     r"options.max_iter \(100\)"),
    ({"options": {"beta": 0.3}}, "options must be a ccik.SolveOptions"),
    ({"segment_lengths": ()}, "segment_lengths must not be empty"),
    ({"segment_lengths": (1.0, -2.0, 1.0, 1.0)}, "segment_lengths entry"),
    ({"segment_lengths": (0.3, 0.2)}, r"at least max\(segments\) = 4; got 2"),
])
def test_bad_protocols(changes: dict[str, object], pattern: str) -> None:
    with pytest.raises(ccik.CcikError, match=pattern):
        SMALL.replace(**changes)


def test_targets_do_not_depend_on_chunking() -> None:
    p = SMALL.replace(trials=2500)
    whole = [chunk_joints(p, k) for k in plan(p, 2500)]
    pieces = [chunk_joints(p, k) for k in plan(p, 300)]
    for n_index in range(len(p.segments)):
        for g in range(p.groups):
            w = whole[n_index * p.groups + g]
            per = len(pieces) // (len(p.segments) * p.groups)
            start = (n_index * p.groups + g) * per
            glued = [np.concatenate([pieces[start + i][j] for i in range(per)]) for j in (0, 1)]
            np.testing.assert_array_equal(w[0], glued[0])
            np.testing.assert_array_equal(w[1], glued[1])
    theta = whole[0][0]
    assert theta.min() >= 0.0
    assert theta.max() <= np.pi / 2


def test_local_run_is_independent_of_chunk_size(tmp_path: Path) -> None:
    run_local(SMALL, tmp_path / "a", chunk=30)
    run_local(SMALL, tmp_path / "b", chunk=7)
    assert len(list((tmp_path / "b" / "chunks").glob("*.parquet"))) == 2 * 2 * 5
    assert_same_rows(stored_rows(tmp_path / "a"), stored_rows(tmp_path / "b"))


def test_rows_match_solve_batch_on_the_same_targets(tmp_path: Path) -> None:
    store = run_local(SMALL, tmp_path / "r", chunk=30)
    rows = stored_rows(tmp_path / "r")
    key = plan(SMALL, 30)[3]  # n = 4, group 1
    theta, phi, _ = chunk_joints(SMALL, key)
    robot = ccik.Robot(np.ones(4))
    mine = rows[(rows.n_segments == 4) & (rows.group == 1) & (rows.method == "vvl")]
    np.testing.assert_array_equal(np.stack(list(mine.target_theta)), theta)
    for limit in SMALL.iteration_limits:
        for j, tol in enumerate(SMALL.tolerances):
            direct = ccik.solve_batch(robot, robot.fk(theta, phi), "vvl",
                                      ccik.SolveOptions.paper(max_iter=limit, tol=tol))
            hit = np.stack(list(mine.first_hit))[:, j]
            np.testing.assert_array_equal((hit >= 0) & (hit <= limit), direct.success)
    assert store.is_complete(key)


def test_summary_against_direct_counts(tmp_path: Path) -> None:
    store = run_local(SMALL, tmp_path / "s", chunk=30)
    table = store.read()
    summary = summarize(table, SMALL)
    assert list(summary.columns) == SUMMARY_COLUMNS
    assert len(summary) == 2 * 2 * 2 * 2 * 2  # n x method x limits x tols x criteria
    rows = stored_rows(tmp_path / "s")
    for _, r in summary.iterrows():
        sub = rows[(rows.n_segments == r.n_segments) & (rows.method == r.method)]
        col = "first_hit" if r.criterion == "success" else "pose_first_hit"
        j = list(SMALL.tolerances).index(r.tol)
        hits = np.stack(list(sub[col]))[:, j]
        ok = (hits >= 0) & (hits <= r.max_iter)
        assert r.trials == len(sub) == 60
        assert r.success_rate == ok.mean()
        assert (r.ci_low, r.ci_high) == wilson_interval(int(ok.sum()), len(sub))
        if ok.any():
            assert r.mean_iterations == pytest.approx(hits[ok].mean())
            assert r.median_iterations == np.median(hits[ok])


def test_wilson_interval_published_values() -> None:
    # Wilson (1927) / Newcombe (1998), Table I: 81/263 -> (0.2553, 0.3662); 0/10 -> (0, 0.2775)
    lo, hi = wilson_interval(81, 263)
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0
    assert round(hi, 4) == 0.2775


def test_refuses_a_directory_of_another_protocol(tmp_path: Path) -> None:
    run_local(SMALL, tmp_path / "d", chunk=30)

    def data_files() -> dict[Path, int]:  # the lock file is not data
        return {p: p.stat().st_mtime_ns for p in (tmp_path / "d").rglob("*")
                if p.name != ".lock"}

    before = data_files()
    with pytest.raises(ccik.ProtocolMismatchError,
                       match=r"\(options\.beta: stored 0\.5, requested 0\.3\)"):
        run_local(SMALL.replace(options=SMALL.options.replace(beta=0.3)), tmp_path / "d",
                  chunk=30)
    with pytest.raises(ccik.ProtocolMismatchError, match="chunk-trials 30"):
        run_local(SMALL, tmp_path / "d", chunk=10)
    assert data_files() == before
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ccik.ProtocolMismatchError, match="not empty"):
        run_local(SMALL, tmp_path / "other", chunk=30)


def test_rerun_recomputes_missing_and_corrupt_chunks_only(tmp_path: Path) -> None:
    root = tmp_path / "c"
    store = run_local(SMALL, root, chunk=15)
    reference = stored_rows(root)
    files = sorted((root / "chunks").glob("*.parquet"))
    files[0].unlink()
    files[1].write_bytes(files[1].read_bytes()[:100])  # truncated: unreadable
    (root / "chunks" / ".tmp-leftover.parquet").write_bytes(b"partial")
    untouched = files[2].stat().st_mtime_ns
    rerun = run_study(SMALL, root, LocalExecutor(), 15, show_progress=False)
    assert rerun.skipped == len(files) - 2
    assert files[2].stat().st_mtime_ns == untouched
    assert not list((root / "chunks").glob(".tmp-*"))
    assert_same_rows(stored_rows(root), reference)
    assert store.read().num_rows == len(reference)


def _study_command(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "ccik.cli.main", "study", "--out", str(out), "--segments", "7",
            "--methods", "jacobian", "vvl", "--trials", "2400", "--chunk-size", "150",
            "--no-report", "--no-progress", *extra]


@pytest.mark.slow
def test_sigkill_then_rerun_equals_an_uninterrupted_run(tmp_path: Path) -> None:
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    proc = subprocess.Popen(_study_command(killed), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 900  # the first chunk, however loaded the machine
    while time.monotonic() < deadline:
        if list((killed / "chunks").glob("n7-*.parquet")) or proc.poll() is not None:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = list((killed / "chunks").glob("n7-*.parquet"))
    assert 1 <= len(done) < 16, "the run must be killed part-way"
    for f in done:  # every file present is a whole, readable chunk
        assert pq.read_metadata(f).num_rows == 300
    subprocess.run(_study_command(killed), check=True, capture_output=True)
    subprocess.run(_study_command(clean), check=True, capture_output=True)
    assert_same_rows(stored_rows(killed), stored_rows(clean))


@pytest.mark.slow
def test_dask_cluster_of_two_workers_stores_the_local_results(tmp_path: Path) -> None:
    p = SMALL.replace(trials=40)
    run_local(p, tmp_path / "local", chunk=20)
    run_study(p, tmp_path / "dask", DaskExecutor(workers=2), 20, show_progress=False)
    assert_same_rows(stored_rows(tmp_path / "local"), stored_rows(tmp_path / "dask"))


def test_unreachable_dask_address_fails_fast_and_touches_nothing(tmp_path: Path) -> None:
    with pytest.raises(ccik.ClusterConnectionError, match=r"tcp://127\.0\.0\.1:9"):
        run_study(SMALL, tmp_path / "x", DaskExecutor(address="tcp://127.0.0.1:9",
                                                       connect_timeout=2.0), 30,
                  show_progress=False)
    assert not (tmp_path / "x").exists()


def test_study_in_other_units(tmp_path: Path) -> None:
    """--length 0.125 (a power of two, so exact): the same rows as L = 1 with every
    length scaled, curvatures inversely; per-segment lengths take the first n."""
    s = 0.125
    run_local(SMALL, tmp_path / "unit", chunk=30)
    run_local(SMALL.replace(segment_lengths=(s,)), tmp_path / "small", chunk=30)
    a, b = stored_rows(tmp_path / "unit"), stored_rows(tmp_path / "small")
    same = ["iterations", "first_hit", "pose_first_hit", "success", "error", "rotation_error",
            "max_bending", "final_phi", "target_theta", "target_phi"]
    for col in same:
        left = a[col].map(lambda v: np.asarray(v).tobytes())
        right = b[col].map(lambda v: np.asarray(v).tobytes())
        assert (left == right).all(), col
    for col, power in (("final_kappa", -1), ("final_lengths", 1), ("position_error", 1),
                       ("length_error", 1)):
        scaled = np.concatenate([np.atleast_1d(v) for v in a[col]]) * s ** power
        np.testing.assert_array_equal(
            scaled, np.concatenate([np.atleast_1d(v) for v in b[col]]), err_msg=col)
    mixed = SMALL.replace(segment_lengths=(0.3, 0.25, 0.2, 0.15))
    assert mixed.robot(2) == ccik.Robot([0.3, 0.25])
    assert mixed.robot(4) == ccik.Robot([0.3, 0.25, 0.2, 0.15])
