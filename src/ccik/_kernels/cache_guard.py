"""Drop ccik's numba disk cache when any kernel source changes.

numba invalidates a cached function only when *its own* file changes, not
when a function it calls (in another file) does: after an edit of
``steps.py`` a cached ``solve_flat`` would run the old step silently.
At import, ccik hashes every kernel source; if the hash differs from the one
recorded beside the cache, ccik's cached files there are deleted and
recompiled on next use. A pip install rewrites every file, so released
versions never meet this; editable installs and development do.
"""

from __future__ import annotations

import contextlib
import hashlib
from pathlib import Path
from types import ModuleType
from typing import Any

MARKER = "ccik-kernels.sha256"


def source_digest(package_dir: Path) -> str:
    """SHA-256 of every kernel source file (its folders included), in path order."""
    h = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py")):
        h.update(path.relative_to(package_dir).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cache_directories(modules: list[ModuleType]) -> set[Path]:
    """Where numba caches the dispatchers of ``modules`` (default or NUMBA_CACHE_DIR)."""
    dirs: set[Path] = set()
    for module in modules:
        for value in vars(module).values():
            cache: Any = getattr(value, "_cache", None)
            path = getattr(cache, "_cache_path", None)
            if path:
                dirs.add(Path(path))
    return dirs


def drop_stale(package_dir: Path, modules: list[ModuleType]) -> list[Path]:
    """Delete cached files of ccik's kernels made from other sources; returns them."""
    digest = source_digest(package_dir)
    # Every kernel file's caches, not only the given modules': a caller anywhere
    # embeds the callees it was compiled with.
    stems = {path.stem for path in package_dir.rglob("*.py")}
    removed: list[Path] = []
    for directory in cache_directories(modules):
        marker = directory / MARKER
        with contextlib.suppress(OSError):
            if marker.exists() and marker.read_text().strip() == digest:
                continue
            for path in directory.glob("*.nb[ic]"):
                if path.name.split(".", 1)[0] in stems:
                    path.unlink()
                    removed.append(path)
            directory.mkdir(parents=True, exist_ok=True)
            marker.write_text(digest)
    return removed
