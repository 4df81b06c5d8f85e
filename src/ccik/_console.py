"""The terminal console of ccik's commands: rich, and wide enough when output is piped."""

from __future__ import annotations

from rich.console import Console


def wide_console(min_width: int, *, stderr: bool = False) -> Console:
    """A rich console; when not writing to a terminal (a pipe, a log file, CI), at
    least ``min_width`` columns wide so that tables are not folded."""
    console = Console(stderr=stderr)
    if not console.is_terminal and console.width < min_width:
        console = Console(stderr=stderr, width=min_width)
    return console
