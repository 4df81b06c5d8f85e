"""``ccik view``: the interactive 3-D viewer (needs the extra ``ccik[view]``)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import tyro

from ccik.robot import Robot
from ccik.scene import Scene


def view(robot: Annotated[Path | None, tyro.conf.Positional] = None, port: int = 8080,
         host: str = "127.0.0.1", save_dir: Path = Path(), scene: Path | None = None) -> None:
    """Start the viewer of ROBOT (a robot file; default the paper's 4 unit segments) and
    print its address; open it in a browser, drag the green target and watch the IK
    follow. Ctrl-C stops it.

    Args:
        robot: a robot file (TOML; examples in examples/robots/).
        port: port of the local web server.
        host: address to listen on (127.0.0.1: this machine only; 0.0.0.0: every network).
        save_dir: where the "save" button writes its JSON files (created at start; one
            that cannot be written is refused then).
        scene: a scene file (TOML [[obstacles]]; may be the robot file): drawn, and the
            IK (lm) keeps the body clear of it; segments near an obstacle are coloured.
    """
    from ccik.view.app import Viewer, import_viser
    from ccik.view.checks import check_address

    check_address(host, port)
    import_viser()
    model = (Robot.from_file(robot) if robot is not None
             else Robot([1.0, 1.0, 1.0, 1.0], name="the paper's 4 unit segments"))
    obstacles = None if scene is None else Scene.from_file(scene)
    viewer = Viewer(model, host=host, port=port, save_dir=save_dir, scene=obstacles)
    print(f"ccik view: {model.name or 'robot'} at {viewer.url} (Ctrl-C stops it)", flush=True)
    try:
        while True:
            time.sleep(3600)
    finally:
        viewer.close()


def main(argv: Sequence[str], prog: str) -> int:
    """Parse ``argv`` and serve the viewer until interrupted."""
    tyro.cli(view, args=list(argv), prog=prog)
    return 0
