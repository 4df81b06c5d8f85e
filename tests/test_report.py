"""Figures, claims and report.md from a small stored study."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

import ccik
from ccik.experiments.report_runs import ReportRuns
from ccik.experiments.stored import load_runs, store_experiments
from ccik.experiments.validation_case import traced_run
from ccik.report.claims import FAILS, HOLDS, NA, PARTLY, all_claims, paired
from ccik.report.figures.failures import criteria_comparison, failure_split
from ccik.report.figures.iterations import iterations_ecdf
from ccik.report.figures.mechanism import mechanism
from ccik.report.figures.success_bars import success_bars
from ccik.report.figures.success_curves import success_curve, success_curves
from ccik.report.figures.workspace import workspace_failures
from ccik.report.writer import figure_specs, write_report
from ccik.study.data import StudyData
from ccik.study.executors import LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.runner import run_study
from ccik.study.stats import wilson_bounds, wilson_interval

SMALL = Protocol(segments=(2, 3, 4), groups=1, trials=60)


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> StudyData:
    root = tmp_path_factory.mktemp("study")
    run_study(SMALL, root, LocalExecutor(), 60, show_progress=False)
    store_experiments(StudyData(root))
    return StudyData(root)


def axis_labels(fig: Figure) -> list[tuple[str, str]]:
    return [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes if ax.get_visible()]


def test_report_writes_every_figure(study: StudyData) -> None:
    path = write_report(study.root)
    text = path.read_text()
    for spec in figure_specs(study):
        png = study.root / spec.file
        assert png.exists(), spec.file
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(png) as im:
            pixels = np.asarray(im.convert("L"), dtype=float)
        assert pixels.std() > 5.0, f"{spec.file} looks blank"
        assert f"]({spec.file})" in text
    assert "## Which of the paper's claims hold" in text
    assert "| step factor beta | 0.5" in text
    assert "## The validation case against the step factor" in text


def test_success_curves_axes(study: StudyData) -> None:
    fig = success_curves(study)
    labels = axis_labels(fig)
    assert labels.count(("iteration limit", "success rate [%]")) == 3
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert titles == ["2 segments", "3 segments", "4 segments"]
    assert all(ax.get_xscale() == "log" for ax in fig.axes if ax.get_visible())


@pytest.fixture(scope="module")
def runs(study: StudyData) -> ReportRuns:
    stored = load_runs(study)
    assert not stored.absent
    return stored


def test_other_figures_axes(study: StudyData, runs: ReportRuns) -> None:
    assert ("number of segments n", "success rate [%]") in axis_labels(success_bars(study))
    assert ("iterations to converge", "trials converged [%]") in axis_labels(
        iterations_ecdf(study))
    assert ("number of segments n", "failed trials [% of all]") in axis_labels(
        failure_split(study))
    assert ("number of segments n", "success rate [%]") in axis_labels(criteria_comparison(study))
    ws = workspace_failures(study)
    assert len(ws.axes) == len(SMALL.methods) * len(SMALL.segments)
    assert all(ax.get_zlabel() == "z [L]" for ax in ws.axes)  # type: ignore[attr-defined]
    assert runs.validation is not None
    mech = mechanism(runs.validation)
    assert any(ax.get_ylabel() == "pose error e_V" for ax in mech.axes)
    assert sum(getattr(ax, "name", "") == "3d" for ax in mech.axes) == 5
    # issue 26, item 22: the 3D panels share one cube that the drawn robots fill
    cubes = [ax for ax in mech.axes if getattr(ax, "name", "") == "3d"]
    limits = {(ax.get_xlim(), ax.get_ylim(), ax.get_zlim()) for ax in cubes}  # type: ignore[attr-defined]
    assert len(limits) == 1
    (x0, x1), (y0, y1), (z0, z1) = limits.pop()
    assert x1 - x0 == pytest.approx(y1 - y0) == pytest.approx(z1 - z0)
    drawn = np.concatenate([np.column_stack(line.get_data_3d())  # type: ignore[attr-defined]
                            for ax in cubes for line in ax.lines])
    widest = (drawn.max(axis=0) - drawn.min(axis=0)).max()
    assert widest >= 0.9 * (x1 - x0)  # the robots fill the cube along their widest extent
    assert np.all(drawn >= [x0, y0, z0])
    assert np.all(drawn <= [x1, y1, z1])


def test_success_curve_counts() -> None:
    hits = np.array([-1, 0, 3, 3, 10, 600])
    x, k = success_curve(hits, 10)
    assert x[-1] == 10
    np.testing.assert_array_equal(k[[0, 2, 3, 9, 10]], [1, 1, 3, 3, 4])


def test_wilson_matches_scipy() -> None:
    from scipy.stats import binomtest

    k = np.array([0, 1, 17, 50, 99, 100])
    lo, hi = wilson_bounds(k, 100)
    for i, kk in enumerate(k):
        ci = binomtest(int(kk), 100).proportion_ci(confidence_level=0.95, method="wilson")
        assert lo[i] == pytest.approx(ci.low, abs=1e-12)
        assert hi[i] == pytest.approx(ci.high, abs=1e-12)
        assert wilson_interval(int(kk), 100) == (lo[i], hi[i])


def test_paired_difference_and_mcnemar() -> None:
    a = np.array([True] * 30 + [False] * 10 + [True] * 5 + [False] * 55)
    b = np.array([True] * 30 + [True] * 10 + [False] * 5 + [False] * 55)
    d = paired(a, b)
    assert d.delta_pp == pytest.approx(-5.0)
    # exact McNemar: 5 vs 10 discordant -> two-sided binomial p = 0.3018
    assert d.p_value == pytest.approx(0.30175781, abs=1e-6)
    assert not d.worse
    assert d.low_pp < -5.0 < d.high_pp


def test_claims_are_all_judged(study: StudyData, runs: ReportRuns) -> None:
    claims = all_claims(study, runs.validation)
    assert len(claims) >= 10
    assert {c.verdict for c in claims} <= {HOLDS, PARTLY, FAILS, NA}
    assert all(c.measurement and c.rule for c in claims)


def test_demo_gif(tmp_path: Path) -> None:
    from ccik.report.animation import ik_animation

    path = tmp_path / "run.gif"
    res = traced_run("jacobian", ccik.SolveOptions.paper(beta=0.5))
    ik_animation(path, res, beta=0.5, frames=5)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert getattr(im, "n_frames", 1) == 5
    assert res.iterations >= 4


def test_the_boundary_claim_judges_removal_among_the_n_with_outer_failures() -> None:
    # issue 26, item 20: an n without outer failures counted against "vvl removes"
    from types import SimpleNamespace

    from ccik.report.claims import claim_boundary

    r = np.linspace(0.0, 1.0, 100)
    tips = np.stack([r, np.zeros_like(r), np.zeros_like(r)], axis=1)
    outer = r >= np.quantile(r, 0.8)
    fails = {2: (np.zeros(100, bool), np.zeros(100, bool)),  # no failures at all
             3: (outer, np.zeros(100, bool)), 4: (outer, np.zeros(100, bool)),  # removed
             5: (outer, outer)}  # vvl removes none
    m = SimpleNamespace(
        loose=0, big=500, p=SimpleNamespace(segments=(2, 3, 4, 5)),
        data=SimpleNamespace(target_tips=lambda n: tips),
        ok=lambda n, method, lim, j: ~fails[n][0 if method == "jacobian" else 1])
    claim = claim_boundary(m)  # type: ignore[arg-type]
    assert claim.verdict == HOLDS, claim.measurement  # 3 of 4 cluster; 2 of the 3 removed
    assert "n = 2: no outer failures" in claim.measurement
    assert "n = 5: 100% vs 0%, vvl removes 0%" in claim.measurement
    half = outer & (np.arange(100) % 2 == 0)  # jacobian fails half the outer targets
    fails[3] = (half, outer)  # and vvl all of them: twice as many
    assert "n = 3: 50% vs 0%, vvl adds 100% more" in claim_boundary(m).measurement  # type: ignore[arg-type]
