"""Signed changes in the report never print "-0" (issue 26, item 21)."""

from __future__ import annotations

import pytest

from ccik.report.numbers import signed


@pytest.mark.parametrize(("value", "text"), [(-0.0, "0%"), (-0.4, "0%"), (0.4, "0%"),
                                             (12.6, "+13%"), (-3.2, "-3%"), (-0.6, "-1%")])
def test_signed_changes(value: float, text: str) -> None:
    assert signed(value) == text


def test_signed_without_a_unit() -> None:
    assert signed(-0.2, "") == "0"
    assert signed(7.0, "") == "+7"
