"""The campaign's directory: inputs it builds (kept, so every failing case can be run
again), a scratch directory per case (removed when the case passes), and the paths a
user can get wrong."""

from __future__ import annotations

import os
import shlex
import shutil
import stat
import sys
from dataclasses import dataclass
from pathlib import Path

SUFFIXES = (".gif", ".json", ".toml")
"""File types the cases write (a directory and a FIFO of each name are in the way)."""


def copy_tree(src: Path, dst: Path) -> None:
    """``shutil.copytree`` that recreates FIFOs instead of reading them (which blocks)."""

    def copy(a: str, b: str) -> None:
        if stat.S_ISFIFO(os.lstat(a).st_mode):
            os.mkfifo(b)
        else:
            shutil.copy2(a, b)

    shutil.copytree(src, dst, symlinks=True, copy_function=copy)


def remove(path: Path) -> None:
    """Remove a file, link, FIFO or directory tree if it exists."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        path.unlink()
    elif path.is_dir():
        shutil.rmtree(path)


def ccik_command(argv: list[str]) -> str:
    """``argv`` as a shell command line of ``ccik``."""
    return shlex.join(["ccik", *argv])


@dataclass
class Workspace:
    """``root/inputs`` (built inputs), ``root/kept`` (a failing case's input as it was
    before the case ran), ``root/scratch`` (one directory per running case)."""

    root: Path
    repo: Path

    @property
    def inputs(self) -> Path:
        return self.root / "inputs"

    @property
    def kept(self) -> Path:
        return self.root / "kept"

    @property
    def scratch(self) -> Path:
        return self.root / "scratch"

    def create(self) -> None:
        for d in (self.inputs, self.kept, self.scratch):
            remove(d)
            d.mkdir(parents=True)
        self._bad_paths()

    def python(self) -> str:
        return shlex.quote(sys.executable)

    @property
    def paths(self) -> Path:
        return self.inputs / "paths"

    def _bad_paths(self) -> None:
        p = self.paths
        p.mkdir()
        (p / "a-directory").mkdir()
        (p / "a-file").write_text("x\n")
        os.mkfifo(p / "a-fifo")
        for suffix in SUFFIXES:
            (p / f"dir{suffix}").mkdir()
            os.mkfifo(p / f"fifo{suffix}")
        (p / "dangling").symlink_to(p / "nowhere")
        (p / "loop").symlink_to(p / "loop")
        (p / "full.gif").symlink_to("/dev/full")

    def bad_files(self) -> dict[str, Path]:
        """Where a file is to be read, things that are not a readable regular file."""
        p = self.paths
        return {"missing file": p / "missing.toml", "a directory": p / "a-directory",
                "a FIFO": p / "a-fifo", "/proc/x": Path("/proc/ccik-fault-campaign/x"),
                "/dev/full": Path("/dev/full"), "/dev/null": Path("/dev/null"),
                "dangling link": p / "dangling", "link loop": p / "loop",
                "under a file": p / "a-file" / "x"}

    def bad_dirs(self) -> dict[str, Path]:
        """Where a directory is to be written, things that cannot be one."""
        p = self.paths
        return {"a regular file": p / "a-file", "a FIFO": p / "a-fifo",
                "/proc/x": Path("/proc/ccik-fault-campaign/x"), "/dev/full": Path("/dev/full"),
                "/dev/null": Path("/dev/null"), "dangling link": p / "dangling",
                "link loop": p / "loop", "under a file": p / "a-file" / "sub"}

    def bad_outputs(self, suffix: str) -> dict[str, Path]:
        """Where a file of ``suffix`` is to be written, places that cannot take it."""
        p = self.paths
        out = {"a directory": p / f"dir{suffix}", "a FIFO": p / f"fifo{suffix}",
               "/proc/x": Path(f"/proc/ccik-fault-campaign/x{suffix}"),
               "missing parent": p / "missing" / f"x{suffix}",
               "under a file": p / "a-file" / f"x{suffix}"}
        if suffix == ".gif":
            out["/dev/full"] = p / "full.gif"
        else:
            out["/dev/full"] = Path("/dev/full")
        return out
