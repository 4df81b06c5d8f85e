"""What ``pip install`` of ccik brings: packages, installed size, and a solve in it.

    python benchmarks/install_size.py [--extras study] [--source DIR] [--keep DIR]

Makes a fresh venv in a temporary directory, runs ``pip install SOURCE[EXTRAS]`` in it
(SOURCE: this checkout by default, so the figures are the code's own), then prints the
number of installed distributions (ccik included; pip itself not counted), the size of
site-packages (``du -sk``, pip included, before anything is compiled), and runs
``import ccik; ccik.solve(...)`` there, listing which of the study's, the command line's
and Dask's packages that imported (none, for a lean core).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
import venv
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy", "pandas", "pyarrow", "matplotlib", "dask", "distributed", "tyro", "rich")
PROBE = f"""
import json, sys
import numpy as np
import ccik
robot = ccik.Robot([1.0, 1.0, 1.0])
res = ccik.solve(robot, robot.fk(np.array([0.5, 0.7, 0.9]), np.array([0.1, 1.2, -2.0])))
print(json.dumps({{"success": bool(res.success), "position_error": res.position_error,
                  "imported": [m for m in {HEAVY!r} if m in sys.modules]}}))
"""


@dataclass(frozen=True)
class Install:
    """What one install brought."""

    spec: str
    names: list[str]
    mb: float
    success: bool
    position_error: float
    imported: list[str]


def measure(source: Path, extras: str, where: Path) -> Install:
    """Install ``source[extras]`` into a new venv at ``where`` and measure it."""
    venv.create(where, with_pip=True)
    python = where / "bin" / "python"
    spec = f"{source}[{extras}]" if extras else str(source)
    subprocess.run([python, "-m", "pip", "install", "-q", spec], check=True)
    listed = json.loads(subprocess.run([python, "-m", "pip", "list", "--format", "json"],
                                       check=True, capture_output=True, text=True).stdout)
    names = sorted(d["name"] for d in listed if d["name"].lower() != "pip")
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          check=True, capture_output=True, text=True).stdout.strip()
    kib = int(subprocess.run(["du", "-sk", site], check=True, capture_output=True,
                             text=True).stdout.split()[0])
    probe = json.loads(subprocess.run([python, "-c", PROBE], check=True, capture_output=True,
                                      text=True, cwd=where).stdout.splitlines()[-1])
    return Install(spec, names, kib / 1024, **probe)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extras", default="", help="e.g. study, or study,dask")
    parser.add_argument("--source", type=Path, default=ROOT, help="a ccik source tree")
    parser.add_argument("--keep", type=Path, default=None,
                        help="make the venv here (must not exist) and keep it")
    args = parser.parse_args()
    if args.keep is not None:
        found = measure(args.source.resolve(), args.extras, args.keep)
    else:
        with tempfile.TemporaryDirectory(prefix="ccik-install-") as tmp:
            found = measure(args.source.resolve(), args.extras, Path(tmp) / "venv")
    print(f"pip install {found.spec}")
    print(f"  {len(found.names)} packages, {found.mb:.0f} MB of site-packages")
    print(f"  {', '.join(found.names)}")
    print(f"  import ccik; ccik.solve(...): success {found.success}, "
          f"tip error {found.position_error:.1e}; imported of {', '.join(HEAVY)}: "
          f"{', '.join(found.imported) or 'none'}")


if __name__ == "__main__":
    main()
