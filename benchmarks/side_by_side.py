"""A worker process of one side of a side-by-side benchmark (this tree or a baseline)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any


class Worker:
    """``script --worker`` run with ``src`` on PYTHONPATH; answers requests (JSON lines in
    and out) until closed."""

    def __init__(self, script: str, src: Path, env: dict[str, str] | None = None) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, script, "--worker"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, text=True,
            env={**(env or os.environ), "PYTHONPATH": str(src)})

    def ask(self, request: dict[str, Any]) -> Any:
        assert self.proc.stdin is not None
        assert self.proc.stdout is not None
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait()
