"""The benchmark as a script: ``python benchmarks/bench.py [options]`` is ``ccik bench``."""

from __future__ import annotations

import sys

from ccik.cli.bench import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], prog="benchmarks/bench.py"))
