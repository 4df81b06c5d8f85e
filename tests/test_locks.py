"""The two lock files are one consistent set: a package in both has one version (issue 26,
item 7: installing the viewer's extra must not change what the core runs with)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def pins(name: str) -> dict[str, str]:
    text = (ROOT / name).read_text()
    return {k.lower().replace("_", "-"): v
            for k, v in re.findall(r"^([A-Za-z0-9_.\-]+)==(\S+)", text, re.M)}


def test_the_core_lock_is_the_dev_lock_restricted_to_the_core() -> None:
    core, dev = pins("requirements.lock"), pins("requirements-dev.lock")
    assert core
    assert set(core) <= set(dev), sorted(set(core) - set(dev))
    assert {k: (core[k], dev[k]) for k in core if core[k] != dev[k]} == {}
