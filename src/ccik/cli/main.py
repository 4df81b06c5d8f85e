"""Entry point of the ``ccik`` command: dispatch to a subcommand module.

Each subcommand builds its own arguments with tyro from typed signatures or
dataclasses; errors of ccik (bad input, refused results directories) are
printed as one line and exit with status 2. This module imports no optional package:
a command whose extra is not installed says which one to install (one line, status 2).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence
from typing import NamedTuple


class Command(NamedTuple):
    """A subcommand: its module, its one-line summary and the extra it needs."""

    module: str
    summary: str
    extra: str


COMMANDS = {
    "study": Command("ccik.cli.study", "the paper's statistical study: run, store, resume, "
                     "summarize", "study"),
    "sweep": Command("ccik.cli.sweep", "the study over a grid of beta, target range and vvl "
                     "ratio, and its report", "study"),
    "demo": Command("ccik.cli.demo", "the paper's 4-segment validation case: kinematics and "
                    "IK runs", "cli"),
    "report": Command("ccik.cli.report", "report.md and the figures of a stored study", "study"),
    "view": Command("ccik.cli.view", "an interactive 3-D viewer: drag a target, watch the IK",
                    "view"),
    "bench": Command("ccik.cli.bench", "speed of the compiled engine against a NumPy loop",
                     "cli"),
    "solve": Command("ccik.cli.solve", "the IK of one target pose for a robot file", "cli"),
}


def _usage() -> str:
    lines = ["usage: ccik COMMAND [options]   (ccik COMMAND --help for its options; "
             "ccik --version)", "",
             "commands (and the extra each needs: pip install 'ccik[EXTRA]'):"]
    width = max(len(c) for c in COMMANDS)
    lines += [f"  {name:<{width}}  {command.summary} [{command.extra}]"
              for name, command in COMMANDS.items()]
    lines += ["", "(the extra study includes cli; --dask/--workers also need the extra dask)"]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ccik``; returns the process exit status."""
    from ccik._extras import extra_for, missing_extra
    from ccik.errors import CcikError

    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(_usage())
        return 0
    if args[0] in ("-V", "--version"):
        from ccik import __version__

        print(f"ccik {__version__}")
        return 0
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"ccik: unknown command {name!r}; valid commands are: {', '.join(COMMANDS)}",
              file=sys.stderr)
        return 2
    try:
        module = importlib.import_module(COMMANDS[name].module)
        return int(module.main(rest, prog=f"ccik {name}") or 0)
    except ModuleNotFoundError as exc:
        extra = extra_for(exc.name or "", COMMANDS[name].extra)
        if extra is None:
            raise
        print(f"ccik {name}: error: {missing_extra('this command', exc.name or '', extra)}",
              file=sys.stderr)
        return 2
    except CcikError as exc:
        print(f"ccik {name}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ccik {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
