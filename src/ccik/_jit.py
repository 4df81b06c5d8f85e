"""Tell the user, once, when numba is about to compile ccik's kernels.

Kernels are compiled on first use and cached on disk (``cache=True``), so
only the very first call on a machine (or after an upgrade) pays the
compilation; later processes load the cached machine code.
"""

from __future__ import annotations

import sys
from typing import Any

_announced: set[str] = set()


def is_cached(dispatcher: Any) -> bool:
    """Whether ``dispatcher`` is compiled in this process or has a valid disk cache."""
    if dispatcher.overloads:
        return True
    try:
        # numba's index of cached overloads; empty when missing or stale.
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # pragma: no cover - depends on numba internals
        return False


def announce_compilation(dispatcher: Any, what: str) -> None:
    """Print to stderr that ``what`` is being compiled, if it is not cached yet."""
    name = getattr(dispatcher, "__name__", repr(dispatcher))
    if name in _announced:
        return
    _announced.add(name)
    if is_cached(dispatcher):
        return
    try:
        where = f" in {dispatcher._cache._cache_path}"
    except Exception:  # pragma: no cover
        where = ""
    print(f"ccik: compiling {what} for first use (seconds to a minute, once); "
          f"the machine code is then cached on disk{where}", file=sys.stderr, flush=True)
