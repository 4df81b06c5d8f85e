"""Entry point of the ``ccik`` command: dispatch to a subcommand module.

Each subcommand builds its own arguments with tyro from typed signatures or
dataclasses; errors of ccik (bad input, refused results directories) are
printed as one line and exit with status 2.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

COMMANDS = {
    "study": ("ccik.cli.study", "the paper's statistical study: run, store, resume, summarize"),
    "sweep": ("ccik.cli.sweep", "the study over a grid of beta, target range and vvl ratio, "
              "and its report"),
    "demo": ("ccik.cli.demo", "the paper's 4-segment validation case: kinematics and IK runs"),
    "report": ("ccik.cli.report", "report.md and the figures of a stored study"),
    "view": ("ccik.cli.view", "an interactive 3-D viewer: drag a target, watch the IK "
             "(extra ccik[view])"),
    "bench": ("ccik.cli.bench", "speed of the compiled engine against a NumPy loop"),
    "solve": ("ccik.cli.solve", "the IK of one target pose for a robot file"),
}


def _usage() -> str:
    lines = ["usage: ccik COMMAND [options]   (ccik COMMAND --help for its options; "
             "ccik --version)", "",
             "commands:"]
    width = max(len(c) for c in COMMANDS)
    lines += [f"  {name:<{width}}  {summary}" for name, (_, summary) in COMMANDS.items()]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ccik``; returns the process exit status."""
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
    module = importlib.import_module(COMMANDS[name][0])
    try:
        return int(module.main(rest, prog=f"ccik {name}") or 0)
    except CcikError as exc:
        print(f"ccik {name}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ccik {name}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
