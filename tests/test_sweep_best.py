"""The sweep report's best setting per claim: one stated ranking, the same in the answer
and in the table; no "-0" in its cells (issue 26, item 21)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ccik.report import sweep as sweep_report
from ccik.report.claims import (
    FAILS,
    GAIN_CLAIM,
    ITERATIONS_CLAIM,
    PARTLY,
    THIRTY_CLAIM,
    Claim,
    Paired,
)
from ccik.study.protocol import Protocol
from ccik.study.sweep import SweepGrid, SweepStore

GRID = SweepGrid(Protocol(groups=1, trials=10, methods=("jacobian", "dls", "vvl")),
                 betas=(0.3, 0.5, 0.7), theta_ranges=((0.0, 1.5),), length_ratios=(0.5,))


def claims(gain: tuple[str, float, str], its: tuple[str, float, str],
           thirty: tuple[str, float, str]) -> tuple[Claim, ...]:
    """The three headline claims with (verdict, value, short) each."""
    return tuple(Claim("abstract", claim, f"measured: {short}", "a rule", verdict, value, short)
                 for claim, (verdict, value, short) in
                 ((GAIN_CLAIM, gain), (ITERATIONS_CLAIM, its), (THIRTY_CLAIM, thirty)))


@pytest.fixture
def report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """The report of a hand-built sweep: at beta 0.3 the iterations claim is "partly" with
    a median change of +119%, at beta 0.5 "does not hold" with -1%."""
    a, b, c = GRID.points
    outcomes = [
        sweep_report.PointOutcome(a, claims((PARTLY, 12.0, "+12.0 pp"), (PARTLY, -119.0, "+119%"),
                                            (FAILS, 0.0, "0 of 64 within 30")), {}, {}, {}, ()),
        sweep_report.PointOutcome(b, claims((FAILS, -0.04, "0.0 pp"), (FAILS, 1.0, "-1%"),
                                            (PARTLY, 3 / 64, "3 of 64 within 30")), {}, {}, {},
                                  ()),
        sweep_report.PointOutcome(c, claims((FAILS, 3.0, "+3.0 pp"), (FAILS, -0.3, "0%"),
                                            (PARTLY, 3 / 64, "3 of 64 within 30")), {}, {}, {},
                                  ()),
    ]
    store = SweepStore(tmp_path, GRID, 10)
    store.open()
    monkeypatch.setattr(sweep_report, "measure", lambda _: outcomes)
    text = sweep_report.write_sweep_report(tmp_path, figures=False).read_text()
    # The report names its directory, whose pytest name (pytest-0, ..._0) is no number.
    return text.replace(str(tmp_path), "<dir>")


def best_in_table(text: str, claim: str) -> str:
    row = next(line for line in text.splitlines() if line.startswith(f"| {claim} |"))
    return row.split(" | ")[3]


def test_answer_and_table_name_the_same_best_setting_by_the_printed_ranking(
        report: str) -> None:
    a, b, _ = GRID.points
    assert "the best verdict (holds, then partly, then does not hold)" in report
    answer = report.split("## The answer")[1].split("###")[0].split("\n\n")
    expected = {  # claim: (its paragraph's opening, its best setting)
        GAIN_CLAIM: ("**Up to +20% success.**", f"{a.label} (partly)"),  # beats a larger gain
        ITERATIONS_CLAIM: ("**40-80% fewer iterations.**", f"{a.label} (partly)"),  # beats -1%
        THIRTY_CLAIM: ("**VVL within 30 iterations**", f"any of 2 (partly), e.g. {b.label}"),
    }
    for claim, (opening, best) in expected.items():
        paragraph = next(p for p in answer if p.startswith(opening))
        assert f"best: {best}" in paragraph
        assert best_in_table(report, claim) == best
    assert f"The lowest median change anywhere is -1% ({b.label}; does not hold)" in report


def test_no_cell_prints_a_signed_zero(report: str) -> None:
    assert "largest vvl-over-jacobian gain anywhere in the grid is +12.0 points" in report
    assert re.search(r"[-+]0(\.0+)?(?![.\d])", report) is None
    assert Paired(-0.04, -0.1, 0.02, 1.0).text() == "0.0 pp [-0.1, 0.0]"
    assert Paired(3.04, 0.04, 6.0, 0.0).text() == "+3.0 pp [0.0, +6.0]"
