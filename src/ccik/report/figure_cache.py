"""Figures drawn again only when what they show can have changed.

Drawing the report's figures is most of a report's time (matplotlib's layout and PNG
encoding), yet a report of a stored study draws the same pixels every time. Each figure
is therefore written with a key: the SHA-256 of everything it is drawn from, namely the
study's ``protocol.json``, the checksum of every planned chunk (or that it is absent), the
checksums of the stored experiments, the source of every ccik module, the versions of
ccik, NumPy and matplotlib, and the figure's own name. ``DIR/figures.json`` records, per
figure, that key and the SHA-256 of the PNG written. A figure is drawn again unless its
PNG is there with the recorded bytes and the key is unchanged; so a changed chunk, a
recomputed experiment, another ccik or a PNG edited by hand all draw it afresh. A chunk
stored without a checksum (adopted from an older ccik) makes every key unique: the
figures are then always drawn.
"""

from __future__ import annotations

import hashlib
import json
import uuid
from pathlib import Path

import matplotlib
import numpy as np

import ccik
from ccik.experiments.report_runs import EXPERIMENTS
from ccik.experiments.stored import experiment_path
from ccik.study.chunks import plan
from ccik.study.data import StudyData
from ccik.study.storage import atomic_write, checksum_path

MANIFEST = "figures.json"
"""The record of the figures written: ``{"format": 1, "figures": {file: {"key", "png"}}}``."""
_FORMAT = 1
_SOURCES = Path(ccik.__file__).parent


def _read(path: Path) -> bytes | None:
    try:
        return path.read_bytes()
    except OSError:
        return None


def _sources_digest() -> str:
    h = hashlib.sha256()
    for path in sorted(_SOURCES.rglob("*.py")):
        h.update(path.relative_to(_SOURCES).as_posix().encode())
        h.update(_read(path) or b"")
    return h.hexdigest()


def inputs_digest(data: StudyData) -> str:
    """The SHA-256 of everything a figure of ``data``'s report is drawn from."""
    h = hashlib.sha256()
    for part in (ccik.__version__, np.__version__, matplotlib.__version__,
                 _sources_digest()):
        h.update(part.encode() + b"\0")
    h.update(_read(data.root / "protocol.json") or b"no protocol")
    store = data.store
    missing = set(data.missing)
    for key in plan(store.protocol, store.chunk_trials):
        h.update(key.name.encode())
        if key.name in missing:
            h.update(b"absent")
            continue
        checksum = _read(store.checksum_path(key))
        h.update(checksum if checksum is not None else uuid.uuid4().bytes)
    for experiment in EXPERIMENTS:
        h.update(experiment.name.encode())
        h.update(_read(checksum_path(experiment_path(data.root, experiment.name)))
                 or b"absent")
    return h.hexdigest()


class FigureCache:
    """The figures of one report: :meth:`current` says whether a figure's PNG can be
    kept, :meth:`record` notes one just written, :meth:`save` writes the manifest."""

    def __init__(self, root: Path, data: StudyData) -> None:
        self._root = root
        self._digest = inputs_digest(data)
        self._entries: dict[str, dict[str, str]] = {}
        raw = _read(root / MANIFEST)
        try:
            loaded = json.loads(raw) if raw is not None else None
        except ValueError:
            loaded = None
        if (isinstance(loaded, dict) and loaded.get("format") == _FORMAT
                and isinstance(loaded.get("figures"), dict)):
            self._entries = {k: v for k, v in loaded["figures"].items()
                             if isinstance(v, dict) and isinstance(v.get("key"), str)
                             and isinstance(v.get("png"), str)}

    def _key(self, file: str) -> str:
        return hashlib.sha256(f"{self._digest}/{file}".encode()).hexdigest()

    def current(self, file: str) -> bool:
        """Whether ``file``'s PNG is there, as written, from the same inputs."""
        entry = self._entries.get(file)
        if entry is None or entry["key"] != self._key(file):
            return False
        png = _read(self._root / file)
        return png is not None and hashlib.sha256(png).hexdigest() == entry["png"]

    def record(self, file: str) -> None:
        """Note the PNG just written to ``file``."""
        png = _read(self._root / file) or b""
        self._entries[file] = {"key": self._key(file), "png": hashlib.sha256(png).hexdigest()}

    def forget(self, file: str) -> None:
        """Drop ``file`` (a figure this report no longer has)."""
        self._entries.pop(file, None)

    def save(self) -> None:
        """Write the manifest atomically."""
        atomic_write(self._root / MANIFEST, json.dumps(
            {"format": _FORMAT, "figures": self._entries}, indent=1, sort_keys=True).encode())
