"""A report draws a figure again only when what the figure shows can have changed."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from matplotlib.figure import Figure

import ccik.report.writer as writer
from ccik.experiments.report_runs import ReportRuns
from ccik.experiments.stored import experiment_path, store_experiments
from ccik.report.figure_cache import MANIFEST
from ccik.study.data import StudyData
from ccik.study.executors import LocalExecutor
from ccik.study.protocol import Protocol
from ccik.study.runner import run_study
from ccik.study.storage import checksum_path

SMALL = Protocol(segments=(2, 3), groups=1, trials=30, methods=("jacobian", "vvl"))


@pytest.fixture(scope="module")
def reported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("reported")
    run_study(SMALL, root, LocalExecutor(), 15, show_progress=False)  # 2 chunks per n
    store_experiments(StudyData(root))
    writer.write_report(root)
    return root


def drawn_during_report(root: Path, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The figures ``write_report`` draws on ``root`` (drawing is recorded, not skipped)."""
    drawn: list[str] = []
    real = writer.figure_specs

    def recording(data: StudyData, validation: bool = True) -> list[writer.FigureSpec]:
        specs = real(data, validation)

        def draw_of(spec: writer.FigureSpec) -> Callable[[StudyData, ReportRuns], Figure]:
            def draw(d: StudyData, r: ReportRuns) -> Figure:
                drawn.append(spec.file)
                return spec.draw(d, r)
            return draw
        return [writer.FigureSpec(s.file, s.title, draw_of(s), s.caption) for s in specs]

    monkeypatch.setattr(writer, "figure_specs", recording)
    writer.write_report(root)
    return drawn


def copy_of(root: Path, tmp_path: Path) -> Path:
    out = tmp_path / "copy"
    shutil.copytree(root, out)
    return out


def test_an_unchanged_study_keeps_its_figures_and_its_report(
        reported: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = copy_of(reported, tmp_path)
    before = {p.name: p.read_bytes() for p in root.glob("*.png")}
    report = (root / "report.md").read_text().replace(str(reported), str(root)).replace(
        reported.name, root.name)  # the report names its directory
    assert before
    assert (root / MANIFEST).exists()
    assert drawn_during_report(root, monkeypatch) == []
    assert {p.name: p.read_bytes() for p in root.glob("*.png")} == before
    assert (root / "report.md").read_text() == report


def test_a_png_changed_by_hand_is_drawn_again(reported: Path, tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    root = copy_of(reported, tmp_path)
    target = sorted(root.glob("*.png"))[0]
    original = target.read_bytes()
    target.write_bytes(original[:-1] + bytes([original[-1] ^ 1]))
    assert drawn_during_report(root, monkeypatch) == [target.name]
    assert target.read_bytes() == original


def test_changed_inputs_draw_every_figure_again(reported: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    root = copy_of(reported, tmp_path)
    every = sorted(p.name for p in root.glob("*.png"))
    # a chunk that fails its checksum: the report is drawn from the other chunks
    chunk = sorted((root / "chunks").glob("*.parquet"))[0]
    checksum_path(chunk).write_text("0" * 64)
    assert sorted(drawn_during_report(root, monkeypatch)) == every


def test_a_recomputed_experiment_draws_every_figure_again(
        reported: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = copy_of(reported, tmp_path)
    every = sorted(p.name for p in root.glob("*.png"))
    sidecar = checksum_path(experiment_path(root, "validation_case"))
    sidecar.write_text("0" * 64)  # the stored validation case no longer verifies
    drawn = drawn_during_report(root, monkeypatch)
    assert sorted(drawn) == sorted(set(every) - {"mechanism.png"})  # left out, not drawn
    assert not (root / "mechanism.png").exists()


def test_a_corrupt_manifest_draws_every_figure(reported: Path, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    root = copy_of(reported, tmp_path)
    every = sorted(p.name for p in root.glob("*.png"))
    (root / MANIFEST).write_text("{not json")
    assert sorted(drawn_during_report(root, monkeypatch)) == every
