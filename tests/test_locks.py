"""The two lock files are one consistent set: a package in both has one version (issue 26,
item 7: installing the viewer's extra must not change what the core runs with); each pins
exactly what its install needs (item 25): the main job's lock the core and the extra
``study`` (no Dask), the test lock everything (the extra ``dev``)."""

from __future__ import annotations

import re
from pathlib import Path

from tests.dependency_closure import closure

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


def test_the_main_jobs_lock_pins_the_core_and_the_study_extra_and_no_more() -> None:
    core = set(pins("requirements.lock"))
    assert core == closure(["study"]), (sorted(core - closure(["study"])),
                                        sorted(closure(["study"]) - core))
    assert {"dask", "distributed", "viser", "pytest"} & core == set()


def test_the_test_lock_pins_everything_of_the_dev_extra() -> None:
    dev = set(pins("requirements-dev.lock"))
    assert dev == closure(["dev"]), (sorted(dev - closure(["dev"])),
                                     sorted(closure(["dev"]) - dev))
    assert closure(["study", "dask", "view"]) <= dev
