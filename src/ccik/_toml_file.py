"""Reading a TOML description file with errors that name the file: robot and scene files."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from ccik.errors import CcikError


def read_toml(path: str | Path, what: str, error: type[CcikError],
              max_bytes: int) -> dict[str, Any]:
    """The parsed TOML file ``path`` (a ``what``, e.g. "robot file", in messages); every
    failure (missing, not a regular file, larger than ``max_bytes``, not UTF-8, nested too
    deeply, not TOML) raises ``error`` naming the file."""
    p = Path(path)
    try:
        if p.exists() and not p.is_file():  # a directory, FIFO or device would hang or fail
            raise error(f"{what} {p} is not a regular file")
        if p.exists() and p.stat().st_size > max_bytes:
            raise error(f"{what} {p} has {p.stat().st_size:,} bytes; a {what} has at most "
                        f"{max_bytes:,}")
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise error(f"cannot read {what} {p}: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise error(f"{what} {p} is not UTF-8 text (byte {exc.start}); TOML files are "
                    f"UTF-8") from exc
    except RecursionError as exc:
        raise error(f"{what} {p} nests tables or arrays too deeply") from exc
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} {p} is not valid TOML: {exc}") from exc
