"""The viewer: its geometry (closed-form checks), its IK loop through viser's server API,
and what a real browser draws (headless Chromium, a screenshot)."""

from __future__ import annotations

import json
import math
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import ccik
from ccik.cli.main import main as ccik_main
from ccik.errors import MissingExtraError
from ccik.view.geometry import camera, coiled_segments, initial_configuration, tube

# A DeprecationWarning raised inside viser's server thread while a browser connects would,
# under the suite's "error" filter, end that connection silently (an empty page).
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")
TENDONS = Path("examples/robots/tendon-3section.toml")
BROWSER = shutil.which("chromium-headless-shell") or shutil.which("chromium")
WIDTH, HEIGHT = 900, 700


def test_tube_is_a_tube_around_the_backbone() -> None:
    robot = ccik.Robot([1.0, 0.5])
    points = robot.backbone([2.0, 3.0], [0.3, -1.0], points_per_segment=30)[1]
    v, f = tube(points, 0.05, sides=12)
    assert v.shape == (30 * 12, 3)
    assert f.shape == (2 * 29 * 12, 3)
    assert f.min() == 0
    assert f.max() == v.shape[0] - 1
    rings = v.reshape(30, 12, 3) - points[:, None, :]
    assert np.allclose(np.linalg.norm(rings, axis=2), 0.05)  # every vertex at the radius
    tangent = np.gradient(points, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    assert np.abs(np.einsum("jsk,jk->js", rings, tangent)).max() < 1e-3  # ring _|_ backbone


def test_camera_frames_the_robot_and_coils_are_flagged() -> None:
    robot = ccik.Robot.from_file(TENDONS)
    fov = math.radians(60)
    position, look_at = camera(robot, fov)
    tips = robot.backbone(*initial_configuration(robot)).reshape(-1, 3)
    axis = (look_at - position) / np.linalg.norm(look_at - position)
    d = tips - position
    angle = np.arccos(d @ axis / np.linalg.norm(d, axis=1))
    assert angle.max() < fov / 2  # every backbone point inside the view cone
    assert list(coiled_segments(np.array([1.0, 7.0]), np.array([1.0, 1.0]))) == [False, True]
    kappa, phi, ell = initial_configuration(robot)
    assert robot.within_limits(kappa, phi, ell)


def test_missing_extra_is_a_clear_error(monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    from ccik.view.app import import_viser

    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'ccik\[view\]'"):
        import_viser()
    assert ccik_main(["view", str(TENDONS)]) == 2
    assert "pip install 'ccik[view]'" in capsys.readouterr().err


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def viewer(tmp_path_factory: pytest.TempPathFactory) -> Iterator[object]:
    pytest.importorskip("viser")
    from ccik.view.app import Viewer

    v = Viewer(ccik.Robot.from_file(TENDONS), port=_free_port(),
               save_dir=tmp_path_factory.mktemp("saved"))
    v.wait_for_solution(0)
    yield v
    v.close()


def test_dragging_the_target_through_viser_gives_a_new_solution(viewer: object) -> None:
    from ccik.view.app import Viewer

    assert isinstance(viewer, Viewer)
    robot = viewer.robot
    before = viewer.solution
    assert before is not None
    target = robot.fk([4.0, 2.0, 5.0], [0.5, -2.0, 1.0])
    viewer.move_target(target)  # sets the gizmo's pose through viser's handle
    after = viewer.wait_for_solution(before.count)
    assert after.result.success
    assert np.allclose(after.target, target, atol=1e-9)
    reached = robot.fk(after.result.kappa, after.result.phi, after.result.lengths)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-6
    shown = viewer.configuration  # the scene shows the answer
    assert np.allclose(shown.kappa, after.result.kappa)
    viewer.task.value = "position"  # a setting change solves again
    again = viewer.wait_for_solution(after.count)
    assert again.result.success
    assert viewer.target_control.disable_rotations  # a point has no orientation to drag
    viewer.task.value = "pose"
    viewer.wait_for_solution(again.count)
    assert not viewer.target_control.disable_rotations
    path = viewer.save()
    saved = json.loads(path.read_text())
    c = saved["configuration"]
    tip = robot.fk(c["kappa"], c["phi"], c["lengths"])
    assert np.linalg.norm(tip[:3, 3] - np.array(saved["target"])[:3, 3]) < 1e-6
    assert np.array(saved["actuator_lengths"]).shape == (3, 3)


def test_a_replay_never_hides_a_newer_solution(viewer: object,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    from ccik.view import app

    assert isinstance(viewer, app.Viewer)
    monkeypatch.setattr(app, "REPLAY_SECONDS", 1.0)
    robot = viewer.robot
    viewer.warm.value = False  # a run of many iterations to replay
    first = viewer.solution
    assert first is not None
    viewer.move_target(robot.fk([8.0, 3.0, 9.0], [0.2, -2.5, 1.9]))
    slow = viewer.wait_for_solution(first.count)
    viewer._replay()
    viewer.move_target(robot.fk([5.0, 6.0, 2.0], [1.0, 2.0, -1.0]))  # during the replay
    newest = viewer.wait_for_solution(slow.count)
    deadline = time.monotonic() + 600  # an observable event, awaited generously
    while viewer._replaying.is_set() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not viewer._replaying.is_set(), "the replay did not stop"
    viewer.warm.value = True
    assert np.array_equal(viewer.configuration.kappa, newest.result.kappa)


def test_fk_sliders_stay_within_the_bending_limit_as_lengths_change() -> None:
    pytest.importorskip("viser")
    from ccik.view.app import Viewer

    robot = ccik.Robot.from_file("examples/robots/bellows-3segment.toml")
    viewer = Viewer(robot, port=_free_port())
    try:
        sliders = {(kind, i): h for kind, i, h in viewer.sliders}
        assert "vvl" not in viewer.method.options  # extensible: vvl cannot solve it
        assert sliders[("length", 0)].min == pytest.approx(0.1)
        assert sliders[("length", 0)].max == pytest.approx(0.3)
        kappa = sliders[("kappa", 0)]
        assert kappa.max == pytest.approx((math.pi / 2) / 0.2)  # at the nominal length
        kappa.value = kappa.max  # as a user drags it: the scene follows
        shown = viewer.configuration
        assert shown.kappa[0] * shown.lengths[0] == pytest.approx(math.pi / 2)
        sliders[("length", 0)].value = 0.3  # longer: the same curvature would bend too far
        shown = viewer.configuration
        assert shown.lengths[0] == pytest.approx(0.3)
        assert shown.kappa[0] * shown.lengths[0] <= math.pi / 2 * (1 + 1e-12)
        assert kappa.max == pytest.approx((math.pi / 2) / 0.3)
        assert viewer.status.content.startswith("forward kinematics")
    finally:
        viewer.close()


def _project(points: np.ndarray, position: np.ndarray, look_at: np.ndarray,
             fov: float) -> np.ndarray:
    """Pixel coordinates (m, 2) of points seen by a pinhole camera (vertical fov, z up)."""
    f = (look_at - position) / np.linalg.norm(look_at - position)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = points - position
    scale = math.tan(fov / 2)
    x = (d @ r) / (d @ f) / (scale * WIDTH / HEIGHT)
    y = (d @ u) / (d @ f) / scale
    return np.stack([(x + 1) / 2 * WIDTH, (1 - y) / 2 * HEIGHT], axis=1)


def _screenshot(url: str, shot: Path, profile: Path) -> np.ndarray:
    """An RGB image (HEIGHT, WIDTH, 3) of ``url`` as headless Chromium draws it."""
    subprocess.run([str(BROWSER), "--headless", "--no-sandbox", "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader", "--disable-background-networking",
                    "--disable-component-update", "--no-first-run",
                    f"--user-data-dir={profile}",
                    f"--window-size={WIDTH},{HEIGHT}", "--virtual-time-budget=30000",
                    f"--screenshot={shot}", url], check=True, timeout=120,
                   capture_output=True)
    return np.asarray(Image.open(shot).convert("RGB")).astype(int)


def _drawn_fractions(image: np.ndarray, pixels: np.ndarray, segment: np.ndarray,
                     inside: np.ndarray) -> np.ndarray:
    """Per segment, the fraction of its visible (``inside``) backbone pixels in a tube's
    colour."""
    seen = pixels[inside].astype(int)
    colours = image[seen[:, 1], seen[:, 0]]
    saturated = colours.max(axis=1) - colours.min(axis=1) > 40  # the tubes' colours
    return np.array([saturated[segment[inside] == i].mean()
                     for i in np.unique(segment[inside])])


@pytest.mark.skipif(BROWSER is None, reason="no headless Chromium (.ci/run installs "
                    "Debian's chromium-headless-shell)")
def test_a_real_browser_draws_the_robot(viewer: object, tmp_path: Path) -> None:
    from ccik.view.app import Viewer

    assert isinstance(viewer, Viewer)
    robot = viewer.robot
    kappa, phi, ell = initial_configuration(robot)
    count = viewer.solution.count if viewer.solution else 0
    viewer.move_target(robot.fk(0.9 * kappa, phi, ell))
    assert viewer.wait_for_solution(count).result.success
    c = viewer.configuration
    per_segment = 40
    backbone = robot.backbone(c.kappa, c.phi, c.lengths,
                              points_per_segment=per_segment).reshape(-1, 3)
    segment = np.repeat(np.arange(robot.n_segments), per_segment)
    cam = viewer.server.initial_camera
    pixels = _project(backbone, np.asarray(cam.position), np.asarray(cam.look_at), cam.fov)
    panel = WIDTH - 360  # the GUI panel covers the right side
    inside = ((pixels[:, 0] > 5) & (pixels[:, 0] < panel) & (pixels[:, 1] > 160)
              & (pixels[:, 1] < HEIGHT - 5))
    assert inside.sum() > 40
    assert len(np.unique(segment[inside])) == robot.n_segments
    # The page fades the scene in once its websocket messages arrive, which Chromium's
    # virtual time does not wait for: on a busy machine a screenshot can catch the
    # scene still pale (the light last segment then reads as grey; CI saw 0.74 of all
    # points in colour). Wait for the observable event, every segment drawn in its
    # colour, over a generous number of fresh page loads, then check the picture.
    for attempt in range(8):
        image = _screenshot(viewer.url, tmp_path / f"view{attempt}.png",
                            tmp_path / f"profile{attempt}")
        assert image.shape[:2] == (HEIGHT, WIDTH)
        drawn = _drawn_fractions(image, pixels, segment, inside)
        if drawn.min() > 0.8:
            break
    assert drawn.min() > 0.8, f"fraction of each segment drawn in its colour: {drawn}"
    # Away from the robot (points far from its projection), the background is plain.
    rng = np.random.default_rng(0)
    probes = np.stack([rng.integers(5, panel, 400), rng.integers(160, HEIGHT - 5, 400)], 1)
    far = np.min(np.linalg.norm(probes[:, None, :] - pixels[None, :, :], axis=2), axis=1) > 40
    background = image[probes[far, 1], probes[far, 0]]
    assert (background.max(axis=1) - background.min(axis=1) > 40).mean() < 0.05


def test_the_first_status_line_says_it_loaded_the_solver() -> None:
    # issue 26, item 24: "0 iterations in 168.62 ms" read as a slow solve
    from ccik.view.app import _status_text

    robot = ccik.Robot([1.0, 1.0])
    result = ccik.solve(robot, robot.fk([0.3, 0.2], [0.1, 0.5]))
    assert "loads the compiled solver" in _status_text(robot, result, 0.17, first=True)
    assert "loads" not in _status_text(robot, result, 0.0001)


def test_towards_z_and_clearance_colours() -> None:
    from scipy.spatial.transform import Rotation

    from ccik.view.geometry import NEAR, clearance_color, towards_z

    rng = np.random.default_rng(2)
    for d in [*rng.normal(size=(5, 3)), np.array([0.0, 0.0, -1.0]), np.array([0, 0, 1.0])]:
        d = d / np.linalg.norm(d)
        w, x, y, z = towards_z(d)
        np.testing.assert_allclose(Rotation.from_quat([x, y, z, w]).apply([0, 0, 1]), d,
                                   atol=1e-12)
    assert clearance_color(-0.1) == clearance_color(0.9 * NEAR) is not None
    assert clearance_color(1.1 * NEAR) is None


def test_the_viewer_draws_a_scene_and_keeps_the_body_clear(tmp_path: Path) -> None:
    pytest.importorskip("viser")
    from ccik.view.app import Viewer

    robot = ccik.Robot([0.1, 0.1, 0.1], radius=0.005, unit="m")
    scene = ccik.Scene([ccik.Sphere([-0.069, 0.052, 0.109], 0.02),
                        ccik.Capsule([0.05, 0.05, 0.0], [0.05, 0.05, 0.3], 0.01),
                        ccik.Box([0.0, -0.1, 0.15], [0.1, 0.01, 0.15]),
                        ccik.HalfSpace([0.0, 0.0, -0.01], [0.0, 0.0, 1.0]),
                        ccik.Mesh([[0.3, 0.3, 0.0], [0.4, 0.3, 0.0], [0.3, 0.4, 0.05]],
                                  [[0, 1, 2]])])  # a sheet out of reach
    viewer = Viewer(robot, port=_free_port(), save_dir=tmp_path, scene=scene)
    try:
        first = viewer.wait_for_solution(0)
        assert viewer.method.options == ("auto",)  # only lm keeps clearance
        target = robot.fk([9.0, 11.0, 9.0], [2.6, 1.9, -3.0])  # through the ball when free
        viewer.move_target(target)
        after = viewer.wait_for_solution(first.count)
        assert after.result.success
        assert after.result.clearance is not None
        assert after.result.clearance >= 0.0
        assert "nearest obstacle" in viewer.status.content
    finally:
        viewer.close()
