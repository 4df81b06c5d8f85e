"""The sweep: its grid, its storage (every point a normal study), resume, report, power."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import binomtest

import ccik
from ccik.cli.main import main as ccik_main
from ccik.errors import InvalidOptionError, ProtocolMismatchError
from ccik.experiments.stored import store_experiments
from ccik.report.sweep import HEATMAP_FILE, measure, write_sweep_report
from ccik.study.data import StudyData
from ccik.study.executors import DaskExecutor, LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.stats import mcnemar_detectable, mcnemar_power
from ccik.study.storage import open_existing
from ccik.study.sweep import SWEEP_PRESETS, SweepGrid, SweepStore, open_sweep, run_sweep
from tests.study_helpers import assert_same_rows, stored_rows

BASE = Protocol(segments=(2, 3), methods=("jacobian", "dls", "vvl"), groups=1, trials=40,
                iteration_limits=(30, 60),
                options=ccik.SolveOptions.paper(max_iter=60, tols=(1e-4,)))
GRID = SweepGrid(BASE, betas=(0.3, 0.5), theta_ranges=((0.0, 1.5), (0.0, 3.0)),
                 length_ratios=(1 / 3, 0.5))


def _run(root: Path, grid: SweepGrid = GRID, chunk: int = 20,
         executor: LocalExecutor | DaskExecutor | None = None) -> list[int]:
    runs = run_sweep(SweepStore(root, grid, chunk), executor or LocalExecutor(),
                     show_progress=False)
    return [r.chunks - r.skipped for r in runs]


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("sweep")
    _run(root)
    for point in GRID.points:  # as ccik sweep does: each point's validation case, stored
        store_experiments(StudyData(root / "points" / point.name))
    return root


def test_grid_is_the_full_factorial_of_its_axes() -> None:
    points = GRID.points
    assert len(points) == 2 * 2 * 2
    assert len({p.name for p in points}) == 8
    assert {(p.beta, p.theta_range, p.length_ratio) for p in points} == {
        (b, t, r) for b in GRID.betas for t in GRID.theta_ranges for r in GRID.length_ratios}
    for p in points:  # only the three axes differ from the base protocol
        assert p.protocol.options.beta == p.beta
        assert p.protocol.options.vvl.length_ratio == p.length_ratio
        assert p.protocol.theta_range == p.theta_range
        back = p.protocol.replace(theta_range=BASE.theta_range, options=BASE.options)
        assert back == BASE
    assert GRID.solves == 8 * BASE.solves
    assert SweepGrid.from_json(json.loads(json.dumps(GRID.to_json()))) == GRID
    full = SWEEP_PRESETS["full"]
    assert len(full.points) == 36
    assert full.base.groups * full.base.trials == 4000
    assert full.solves == 36 * 4000 * 6 * 3


@pytest.mark.parametrize(("changes", "pattern"), [
    ({"betas": ()}, "betas must not be empty"),
    ({"betas": (0.5, 0.5)}, "must not repeat"),
    ({"betas": (3.0,)}, "betas entry"),
    ({"length_ratios": (-1.0,)}, "length_ratios entry"),
    ({"theta_ranges": ((1.0, 0.5),)}, "theta_range must have low < high"),
    ({"base": BASE.replace(options=BASE.options.replace(task="position"))}, "full poses"),
    ({"length_ratios": (0.33333, 0.33334)}, "would share the directory"),
    ({"betas": (0.5, 0.5000001)}, "would share the directory"),
])
def test_bad_grids(changes: dict[str, Any], pattern: str) -> None:
    with pytest.raises(InvalidOptionError, match=pattern):
        dataclasses.replace(GRID, **changes)


def test_every_point_is_a_normal_study_on_shared_targets(swept: Path) -> None:
    store = open_sweep(swept)
    assert store.grid == GRID
    thetas: dict[tuple[float, float], list[np.ndarray]] = {}
    for point in GRID.points:
        study = open_existing(store.point_root(point))
        assert study.protocol == point.protocol
        assert study.missing() == []
        rows = stored_rows(store.point_root(point))
        assert len(rows) == 2 * 40 * 3
        theta = np.stack([np.pad(v, (0, 3 - len(v)))
                          for v in rows[rows.method == "jacobian"].target_theta])
        thetas.setdefault(point.theta_range, []).append(theta)
    for same in thetas.values():  # beta and the ratio do not change the targets
        assert all(np.array_equal(same[0], t) for t in same)
    narrow, wide = thetas[(0.0, 1.5)][0], thetas[(0.0, 3.0)][0]
    assert np.allclose(wide, 2 * narrow)  # the same uniform draws, scaled


def test_rerun_recomputes_only_missing_and_corrupt_chunks(swept: Path,
                                                          tmp_path: Path) -> None:
    root = tmp_path / "copy"
    assert sum(_run(root)) == 8 * 2 * 2  # 8 points x 2 n x 2 chunks
    before = {p.name: stored_rows(root / "points" / p.name) for p in GRID.points}
    first, second = GRID.points[0], GRID.points[5]
    next((root / "points" / first.name / "chunks").glob("*.parquet")).unlink()
    victim = sorted((root / "points" / second.name / "chunks").glob("*.parquet"))[-1]
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0xFF
    victim.write_bytes(bytes(data))
    solved = _run(root)
    assert solved[0] == 1
    assert solved[5] == 1
    assert sum(solved) == 2
    for p in GRID.points:
        assert_same_rows(stored_rows(root / "points" / p.name), before[p.name])
        assert_same_rows(before[p.name], stored_rows(swept / "points" / p.name))
    assert sum(_run(root)) == 0


def test_refuses_a_directory_of_another_grid(swept: Path, tmp_path: Path) -> None:
    root = tmp_path / "other"
    _run(root, dataclasses.replace(GRID, betas=(0.3,)), chunk=40)
    record = (root / "sweep.json").read_bytes()
    with pytest.raises(ProtocolMismatchError, match="another grid"):
        _run(root)
    with pytest.raises(ProtocolMismatchError, match="another grid"):
        _run(root, dataclasses.replace(GRID, betas=(0.3,)), chunk=20)
    assert (root / "sweep.json").read_bytes() == record
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(ProtocolMismatchError, match="not empty"):
        _run(tmp_path / "busy")


def test_dask_sweep_stores_the_local_results(swept: Path, tmp_path: Path) -> None:
    grid = dataclasses.replace(GRID, betas=(0.5,), length_ratios=(0.5,))
    _run(tmp_path / "dask", grid, executor=DaskExecutor(workers=2))
    for p in grid.points:
        assert_same_rows(stored_rows(tmp_path / "dask" / "points" / p.name),
                         stored_rows(swept / "points" / p.name))


def _gain_from_parquet(root: Path, n: int, limit: int) -> float:
    """vvl minus jacobian success [pp], straight from the Parquet files."""
    table = pq.read_table(sorted((root / "chunks").glob("*.parquet"))).to_pandas()
    rows = table[table.n_segments == n].sort_values(["group", "trial"])
    def ok(method: str) -> np.ndarray:
        hits = rows[rows.method == method].pose_first_hit.map(lambda v: v[0]).to_numpy()
        return np.asarray((hits >= 0) & (hits <= limit))
    return 100 * float(ok("vvl").mean() - ok("jacobian").mean())


def test_report_gains_match_the_stored_rows(swept: Path) -> None:
    store = open_sweep(swept)
    for outcome in measure(store):
        assert set(outcome.gains) == {2, 3}
        for n, d in outcome.gains.items():
            expected = _gain_from_parquet(store.point_root(outcome.point), n, 60)
            assert d.delta_pp == pytest.approx(expected, abs=1e-9)
        assert outcome.trials == {2: 40, 3: 40}
        assert len(outcome.claims) >= 10
    path = write_sweep_report(swept)
    text = path.read_text()
    assert (swept / HEATMAP_FILE).stat().st_size > 10_000
    assert "## The answer" in text
    assert "**Together.**" in text
    assert text.count("<details>") == 8
    assert "Partial sweep" not in text


def test_report_of_a_partial_sweep_says_so(swept: Path, tmp_path: Path) -> None:
    grid = dataclasses.replace(GRID, betas=(0.5,), theta_ranges=((0.0, 1.5),))
    root = tmp_path / "partial"
    _run(root, grid)
    for f in (root / "points" / grid.points[1].name / "chunks").glob("n3-*.parquet"):
        f.unlink()
    text = write_sweep_report(root, figures=False).read_text()
    assert "**Partial sweep**: 1 of 2 grid points" in text
    assert "(incomplete)" in text
    outcomes = measure(open_sweep(root))
    assert outcomes[1].gains == {}  # not judged: its heat-map cells stay blank
    assert outcomes[1].claims == ()
    assert text.count("<details>") == 1


def test_mcnemar_power_against_simulated_exact_tests() -> None:
    rng = np.random.default_rng(5)
    trials, discordant, delta, reps = 400, 0.3, 0.1, 1500
    d = rng.binomial(trials, discordant, reps)
    only_a = rng.binomial(d, (1 + delta / discordant) / 2)
    rejected = np.mean([binomtest(int(k), int(m)).pvalue < 0.01
                        for k, m in zip(only_a, d, strict=True)])
    assert mcnemar_power(trials, discordant, delta) == pytest.approx(rejected, abs=0.04)
    found = mcnemar_detectable(trials, discordant)
    assert mcnemar_power(trials, discordant, found) == pytest.approx(0.8, abs=1e-6)
    assert mcnemar_power(4000, 0.5, 0.05) > 0.97  # the full preset's stated power
    with pytest.raises(ValueError, match="discordant"):
        mcnemar_power(100, 0.01, 0.05)


def test_cli_sweep_and_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    assert ccik_main(["sweep", "--betas", "0.5", "--ratios", "0.5", "--theta-ranges", "0",
                      "1.5", "--segments", "2", "--trials", "20", "--max-iter", "60",
                      "--out", str(out), "--no-progress"]) == 0
    assert "1 grid points" in capsys.readouterr().out
    assert (out / "report.md").exists()
    (out / "report.md").unlink()
    assert ccik_main(["report", str(out), "--no-figures"]) == 0
    assert "sweep report written" in capsys.readouterr().out
    assert ccik_main(["sweep", "--theta-ranges", "0", "1", "2", "--out",
                      str(tmp_path / "odd")]) == 2
    assert "pairs LOW HIGH" in capsys.readouterr().err
    assert not math.isnan(mcnemar_detectable(20, 0.0))
