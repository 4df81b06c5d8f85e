"""Numbers as the report writes them: signed changes without a "-0"."""

from __future__ import annotations


def signed(value: float, unit: str = "%") -> str:
    """``value`` rounded to a whole number with its sign (``+12%``, ``-3%``), and ``0%``
    (no sign) for anything that rounds to zero, where Python would print ``-0``."""
    rounded = round(float(value))
    return f"{rounded:+d}{unit}" if rounded else f"0{unit}"
