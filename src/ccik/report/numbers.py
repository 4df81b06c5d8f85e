"""Numbers as the report writes them: signed changes without a "-0", shares of runs with
their interval."""

from __future__ import annotations

from ccik.study.stats import wilson_interval


def signed(value: float, unit: str = "%", digits: int = 0) -> str:
    """``value`` rounded to ``digits`` decimals with its sign (``+12%``, ``-3%``,
    ``+2.5 pp``), and no sign for anything that rounds to zero (``0%``, ``0.0 pp``),
    where Python would print ``-0`` or ``+0``."""
    rounded = round(float(value), digits)
    if rounded == 0:
        return f"{0.0:.{digits}f}{unit}"
    return f"{rounded:+.{digits}f}{unit}"


def share(k: int, n: int) -> str:
    """``k of n (25% [16%, 37%])``: a share of runs with its 95% Wilson interval."""
    low, high = wilson_interval(k, n)
    return f"{k} of {n} ({100 * k / n:.0f}% [{100 * low:.0f}%, {100 * high:.0f}%])"
