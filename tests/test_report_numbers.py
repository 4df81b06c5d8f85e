"""Signed changes in the report never print "-0" (issue 26, item 21); shares of runs state
their interval (item 23)."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from ccik.report.numbers import share, signed


@pytest.mark.parametrize(("value", "text"), [(-0.0, "0%"), (-0.4, "0%"), (0.4, "0%"),
                                             (12.6, "+13%"), (-3.2, "-3%"), (-0.6, "-1%")])
def test_signed_changes(value: float, text: str) -> None:
    assert signed(value) == text


def test_signed_without_a_unit() -> None:
    assert signed(-0.2, "") == "0"
    assert signed(7.0, "") == "+7"


@pytest.mark.parametrize(("value", "text"), [(-0.04, "0.0 pp"), (0.04, "0.0 pp"),
                                             (-0.06, "-0.1 pp"), (2.46, "+2.5 pp")])
def test_signed_with_decimals(value: float, text: str) -> None:
    assert signed(value, " pp", 1) == text


def test_share_states_its_wilson_interval() -> None:
    ci = binomtest(16, 64).proportion_ci(0.95, method="wilson")  # 0.160, 0.369
    assert share(16, 64) == f"16 of 64 (25% [{100 * ci.low:.0f}%, {100 * ci.high:.0f}%])"
    assert share(16, 64) == "16 of 64 (25% [16%, 37%])"
    assert share(0, 64) == "0 of 64 (0% [0%, 6%])"
