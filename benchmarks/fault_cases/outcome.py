"""The outcome of one fault case, the campaign's table and its distinct faults."""

from __future__ import annotations

import re
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass
from typing import Any

OK = "ok"
TRACEBACK = "traceback"
SILENT = "silent acceptance"
WRONG_SUCCESS = "wrong success"
ADOPTED = "changed data adopted"
HANG = "hang"
GARBAGE = "garbage"
WRONG_ERROR = "wrong error"
WRONG_ANSWER = "wrong answer"
WRONG_REFUSAL = "wrong refusal"
LOST = "data lost"

FAULTS = (TRACEBACK, SILENT, WRONG_SUCCESS, ADOPTED, HANG, GARBAGE, WRONG_ERROR,
          WRONG_ANSWER, WRONG_REFUSAL, LOST)
"""Outcomes that are faults; the first five are the columns the issue asks for, the
others: ``garbage`` (a result holding NaN or uninitialised-looking values, or an invalid
status), ``wrong error`` (a reported error that differs from its recomputation),
``wrong answer`` (a thread given another thread's answer), ``wrong refusal`` (a valid
input refused), ``data lost`` (a stored chunk missing after a resume)."""

NEAR_ROTATION = "accepted near-rotation"
LOUD_CONCURRENCY = "ConcurrentUseError"
MULTILINE = "multi-line error"
CAMPAIGN_ERROR = "campaign error"
NOTES = (NEAR_ROTATION, LOUD_CONCURRENCY, MULTILINE, CAMPAIGN_ERROR)
"""Outcomes that are not faults but are counted: a near-rotation accepted (and
projected), a shared solver refusing a second thread, a ccik error message that takes
more than one line, a case whose own setup failed (the campaign's error, not ccik's)."""


@dataclass
class Outcome:
    """One case: what was tried, what happened, how to do it again."""

    category: str
    case: str
    """Unique id within the campaign."""
    family: str
    """What kind of input it was (cases of a family and outcome form one distinct fault)."""
    outcome: str
    detail: str = ""
    reproduce: str = ""
    seconds: float = 0.0
    """Wall time of the child that ran it (shared by the cases of one child)."""
    group: str = ""
    """What the case is an instance of, if coarser than ``family`` (distinct faults are
    counted per group; the ``variant`` lists say which instances failed)."""
    variant: str = ""

    @property
    def is_fault(self) -> bool:
        return self.outcome in FAULTS

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


COLUMNS = (("tracebacks", TRACEBACK), ("silent acc.", SILENT), ("wrong succ.", WRONG_SUCCESS),
           ("data adopted", ADOPTED), ("hangs", HANG))
OTHER = (GARBAGE, WRONG_ERROR, WRONG_ANSWER, WRONG_REFUSAL, LOST)


def table(outcomes: list[Outcome], categories: list[str]) -> str:
    """The campaign's table: cases and fault counts per category (notes in the last
    column)."""
    head = ["category", "cases", *(c for c, _ in COLUMNS), "other faults", "notes"]
    rows = [head]
    for cat in [*categories, "total"]:
        mine = [o for o in outcomes if cat in ("total", o.category)]
        count = Counter(o.outcome for o in mine)
        other = ", ".join(f"{k} {count[k]}" for k in OTHER if count[k]) or "0"
        notes = ", ".join(f"{k} {count[k]}" for k in NOTES if count[k]) or "-"
        rows.append([cat, f"{len(mine):,}", *(f"{count[k]:,}" for _, k in COLUMNS), other,
                     notes])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = []
    for k, r in enumerate(rows):
        lines.append("  ".join(v.ljust(w) if i in (0, 6, 7) else v.rjust(w)
                               for i, (v, w) in enumerate(zip(r, widths, strict=True))))
        if k == 0 or k == len(rows) - 2:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


_NUMBER = re.compile(r"0x[0-9a-f]+|[-+]?\d[\d_.,e+-]*")


def blank(text: str) -> str:
    """``text`` with its numbers replaced by ``#``."""
    return _NUMBER.sub("#", text)


def signature(o: Outcome) -> tuple[str, str, str]:
    """What makes two faulty cases the same fault: category, outcome, group (or family)
    and, but for silent acceptances and hangs (whose detail is what the command printed),
    the detail's head (up to its first parenthesis: where and on what) with its numbers
    blanked."""
    if o.outcome in (SILENT, HANG):
        return o.category, o.outcome, o.group or o.family
    head = blank(o.detail.split(" (")[0])[:100]
    return o.category, o.outcome, f"{o.group or o.family} | {head}"


def distinct(outcomes: list[Outcome]) -> list[tuple[int, Outcome, list[str]]]:
    """Faults grouped by :func:`signature`: (count, first case, the variants that failed)
    per group, by category."""
    groups: dict[tuple[str, str, str], list[Outcome]] = defaultdict(list)
    for o in outcomes:
        if o.is_fault:
            groups[signature(o)].append(o)
    out = []
    for _, v in sorted(groups.items()):
        variants = sorted({o.variant for o in v if o.variant})
        out.append((len(v), v[0], variants))
    return out
