"""The README's picture of a robot reaching around obstacles: ``docs/viewer-scene.png``.

Starts the viewer (``ccik[view]``) on the README's scene example (a 3-segment robot of
5 mm radius, a ball, a rod, a wall and a floor), moves the target to the README's pose,
which the free-space answer reaches through the ball, waits for the scene-aware solution,
draws plain lm's answer beside it as a pale vermillion ghost, and takes a screenshot with
headless Chromium (Debian's ``chromium-headless-shell``).

    python benchmarks/scene_picture.py [--out docs/viewer-scene.png]
"""

from __future__ import annotations

import argparse
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

import ccik
from ccik.view.app import Viewer
from ccik.view.geometry import COILED_COLOR, rgb, tube


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/viewer-scene.png"))
    args = parser.parse_args()
    browser = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    if browser is None:
        raise SystemExit("needs headless Chromium (apt install chromium-headless-shell)")
    robot = ccik.Robot([0.1, 0.1, 0.1], radius=0.005, unit="m", name="around obstacles")
    scene = ccik.Scene([ccik.Sphere([-0.069, 0.052, 0.109], 0.02),
                        ccik.Capsule([0.05, 0.05, 0.0], [0.05, 0.05, 0.3], 0.01),
                        ccik.Box([0.0, -0.1, 0.15], [0.1, 0.01, 0.15]),
                        ccik.HalfSpace([0.0, 0.0, -0.01], [0.0, 0.0, 1.0])])
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    viewer = Viewer(robot, port=port, scene=scene)
    try:
        first = viewer.wait_for_solution(0)
        viewer.trail.value = False  # the answer, not the iterates' path
        target = robot.fk([9.0, 11.0, 9.0], [2.6, 1.9, -3.0])
        viewer.move_target(target)
        res = viewer.wait_for_solution(first.count).result
        print(f"{res.status}, clearance {res.clearance:.4g} m")
        # plain lm's answer, which ignores the scene, as a pale vermillion ghost
        free = ccik.solve(robot, target)
        for i, points in enumerate(robot.backbone(free.kappa, free.phi, points_per_segment=25)):
            v, f = tube(points, float(robot.radius[i]))
            viewer.server.scene.add_mesh_simple(f"/free/segment{i}", v, f,
                                                color=rgb(COILED_COLOR), opacity=0.35)
        both = np.concatenate([robot.backbone(r.kappa, r.phi).reshape(-1, 3)
                               for r in (res, free)])
        centre = 0.5 * (both.min(axis=0) + both.max(axis=0))
        camera = viewer.server.initial_camera
        camera.look_at = tuple(centre)
        camera.position = tuple(centre + np.array([0.04, 0.3, 0.15]))
        # The page fades the scene in as its messages arrive, which headless Chromium's
        # virtual time does not wait for: load it afresh until the picture is in colour.
        for _ in range(8):
            with tempfile.TemporaryDirectory() as profile:
                args.out.parent.mkdir(parents=True, exist_ok=True)
                subprocess.run([browser, "--headless", "--no-sandbox",
                                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                                "--no-first-run", f"--user-data-dir={profile}",
                                "--window-size=1100,800", "--virtual-time-budget=30000",
                                f"--screenshot={args.out.resolve()}", viewer.url],
                               check=True, timeout=300, capture_output=True)
            # the scene only: without the page's panels (the GUI, a rendering notice)
            image = Image.open(args.out).convert("RGB").crop((0, 150, 760, 800))
            pixels = np.asarray(image).astype(int)
            if (pixels.max(axis=2) - pixels.min(axis=2) > 60).mean() > 0.002:
                break
        image.save(args.out)
        print(f"wrote {args.out}")
    finally:
        viewer.close()


if __name__ == "__main__":
    main()
