"""The viewer: a viser server showing a robot, a target to drag and the IK that follows.

One worker thread solves: the gizmo's callbacks only wake it, it reads the newest target
pose and solves that (a fast drag never queues stale targets). Every scene change goes
through :meth:`Viewer.show`, so IK, the sliders and the replay draw the same way.
"""

from __future__ import annotations

import contextlib
import json
import math
import threading
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

import ccik
from ccik.errors import MissingExtraError
from ccik.robot import Robot
from ccik.scene import Scene
from ccik.solvers.methods import DEFAULT_METHOD, get_method
from ccik.solvers.options import DEFAULT_OPTIONS, TASK_NAMES
from ccik.view.checks import check_address, prepare_save_dir
from ccik.view.geometry import (
    TARGET_COLOR,
    FloatArray,
    camera,
    clearance_color,
    coiled_segments,
    draw_obstacle,
    initial_configuration,
    rgb,
    segment_color,
    tube,
    tube_radius,
)

METHODS = (DEFAULT_METHOD, "jacobian", "dls", "vvl")
"""The methods offered (those that cannot solve the robot are left out)."""
REPLAY_SECONDS = 3.0


def import_viser() -> Any:
    """The viser module, or a :class:`MissingExtraError` saying how to install it."""
    try:
        import viser
    except ImportError as exc:
        raise MissingExtraError("the viewer needs viser, ccik's optional extra: "
                                "pip install 'ccik[view]'") from exc
    return viser


@dataclass(frozen=True)
class Configuration:
    """What the viewer shows: a configuration in the robot's units."""

    kappa: FloatArray
    phi: FloatArray
    lengths: FloatArray


@dataclass(frozen=True)
class Solution:
    """The newest IK answer and the target it answers."""

    target: FloatArray
    result: ccik.IKResult
    seconds: float
    count: int
    """How many solutions the viewer has produced (1 for the first)."""


@dataclass
class _State:
    configuration: Configuration
    target: FloatArray
    solution: Solution | None = None
    solved_pose: tuple[float, ...] | None = None
    dirty: bool = True
    syncing: bool = False


class Viewer:
    """A live viewer of ``robot`` on ``host:port`` (viser); :meth:`close` stops it. A host
    or port it cannot listen on, or a ``save_dir`` it could not write, is an
    :class:`ccik.errors.InvalidOptionError` before the server starts. With a ``scene``
    (:class:`ccik.Scene`) its obstacles are drawn, the IK keeps the body clear of them
    (lm), and the segments closest to an obstacle are coloured by their clearance."""

    def __init__(self, robot: Robot, host: str = "127.0.0.1", port: int = 8080,
                 save_dir: Path = Path(), scene: Scene | None = None) -> None:
        viser = import_viser()
        check_address(host, port)  # viser would wait forever for a failed bind
        prepare_save_dir(save_dir)
        self.robot = robot
        self.obstacles = scene if scene is not None and len(scene) else None
        """The scene drawn and kept clear of (lm only), or None."""
        self.save_dir = Path(save_dir)
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.scene.set_up_direction("+z")
        position, look_at = camera(robot, self.server.initial_camera.fov)
        self.server.initial_camera.position = tuple(position)
        self.server.initial_camera.look_at = tuple(look_at)
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        kappa, phi, ell = initial_configuration(robot)
        start = Configuration(kappa, phi, ell)
        self._state = _State(start, robot.fk(kappa, phi, ell))
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._replaying = threading.Event()
        self._draw_lock = threading.RLock()
        """Held while drawing and syncing the GUI: one thread at a time shows a state."""
        self._pose_lock = threading.Lock()
        """Held while the gizmo's position and orientation are set or read together."""
        self._generation = 0
        self._solved_once = False  # the first solve also loads the compiled solver
        """Bumped by every new solution: a replay of an older run stops."""
        self._build_scene()
        self._build_gui()
        self.show(start)
        self._worker = threading.Thread(target=self._solve_loop, name="ccik-view-ik",
                                        daemon=True)
        self._worker.start()

    # -- public ---------------------------------------------------------------------

    @property
    def url(self) -> str:
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    @property
    def solution(self) -> Solution | None:
        """The newest IK answer (None before the first)."""
        return self._state.solution

    @property
    def configuration(self) -> Configuration:
        return self._state.configuration

    def move_target(self, target: FloatArray) -> None:
        """Put the gizmo at the pose ``target`` (4, 4), as a drag does; the worker
        solves it."""
        T = np.asarray(target, dtype=float)
        with self._pose_lock:
            self.target_control.position = tuple(T[:3, 3])
            self.target_control.wxyz = tuple(_wxyz(T[:3, :3]))
        self._wake.set()

    def wait_for_solution(self, after: int, timeout: float = 600.0) -> Solution:
        """Block until the viewer has produced more than ``after`` solutions (the first
        may compile the solver; the timeout only ends a wait for a viewer that died)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            s = self._state.solution
            if s is not None and s.count > after:
                return s
            time.sleep(0.01)
        raise TimeoutError(f"no new IK solution within {timeout:g} s")

    def save(self) -> Path:
        """Write the shown configuration, the target and the IK settings to a JSON file
        in ``save_dir``; returns its path."""
        c, s = self._state.configuration, self._state.solution
        record: dict[str, Any] = {
            "robot": self.robot.to_dict(),
            "configuration": {"kappa": c.kappa.tolist(), "phi": c.phi.tolist(),
                              "lengths": c.lengths.tolist()},
            "target": self._state.target.tolist(),
            "method": self.method.value, "task": self.task.value, "beta": self.beta.value,
        }
        if self.robot.actuators is not None:
            record["actuator_lengths"] = self.robot.actuator_lengths(
                c.kappa, c.phi, c.lengths).tolist()
        if s is not None:
            record["solution"] = {"status": s.result.status.name,
                                  "success": s.result.success,
                                  "iterations": s.result.iterations,
                                  "position_error": s.result.position_error,
                                  "rotation_error": s.result.rotation_error}
        self.save_dir.mkdir(parents=True, exist_ok=True)
        path = self.save_dir / f"ccik-view-{datetime.now():%Y%m%d-%H%M%S-%f}.json"
        path.write_text(json.dumps(record, indent=2))
        return path

    def close(self) -> None:
        self._stop.set()
        self._wake.set()
        self._worker.join(timeout=5)
        self.server.stop()

    # -- scene ------------------------------------------------------------------------

    def _build_scene(self) -> None:
        scene, total = self.server.scene, self.robot.total_length
        scene.add_grid("/ground", width=2.5 * total, height=2.5 * total,
                       cell_size=total / 10, section_size=total / 2)
        scene.add_frame("/base", axes_length=0.15 * total, axes_radius=0.006 * total)
        scene.add_cylinder("/base/plate", radius=0.08 * total, height=0.01 * total,
                           color=(60, 60, 60), position=(0.0, 0.0, -0.005 * total))
        self.target_control = scene.add_transform_controls(
            "/target", scale=0.25 * total, position=tuple(self._state.target[:3, 3]),
            wxyz=tuple(_wxyz(self._state.target[:3, :3])))
        scene.add_frame("/target/axes", axes_length=0.08 * total, axes_radius=0.004 * total)
        scene.add_icosphere("/target/ball", radius=0.02 * total, color=rgb(TARGET_COLOR))
        self.target_control.on_update(lambda _event: self._wake.set())
        if self.obstacles is not None:
            for j, ob in enumerate(self.obstacles):
                draw_obstacle(scene, f"/scene/obstacle{j}", ob, total)

    def show(self, c: Configuration) -> None:
        """Draw configuration ``c`` (tubes, segment frames, coil labels) and set the
        sliders and actuator table to it."""
        robot, scene = self.robot, self.server.scene
        n = robot.n_segments
        drawn = np.maximum(c.lengths, 1e-9 * robot.length_unit)  # vvl's virtual lengths
        points = robot.backbone(c.kappa, c.phi, drawn, points_per_segment=25)  # can be <= 0
        frames = robot.frames(c.kappa, c.phi, drawn)
        coiled = coiled_segments(c.kappa, c.lengths)
        radius, total = tube_radius(robot), robot.total_length
        near = self._near_segments(c)
        with self._draw_lock, self.server.atomic():
            for i in range(n):
                v, f = tube(points[i], float(robot.radius[i]) or radius)
                color = near.get(i) or segment_color(i, bool(coiled[i]))
                scene.add_mesh_simple(f"/robot/segment{i}", v, f, color=rgb(color))
                scene.add_frame(f"/robot/frame{i}", axes_length=0.07 * total,
                                axes_radius=0.003 * total, position=tuple(frames[i, :3, 3]),
                                wxyz=tuple(_wxyz(frames[i, :3, :3])))
                label = f"/robot/coil{i}"
                if coiled[i]:
                    scene.add_label(label, f"segment {i + 1} coiled",
                                    position=tuple(points[i, len(points[i]) // 2]))
                else:
                    with contextlib.suppress(Exception):
                        scene.remove_by_name(label)
            self._state.configuration = c
            self._sync_gui(c)

    def _near_segments(self, c: Configuration) -> dict[int, str]:
        """The colour of each segment that is an obstacle's closest and within
        :data:`NEAR` robot lengths of it (:func:`clearance_color`)."""
        if self.obstacles is None:
            return {}
        closest = self.robot.closest(c.kappa, c.phi, c.lengths, scene=self.obstacles)
        out: dict[int, str] = {}
        for j in range(len(self.obstacles)):
            color = clearance_color(float(closest.distance[j]) / self.robot.total_length)
            if color is not None:
                out[int(closest.segment[j])] = color
        return out

    def _draw_trail(self, tips: FloatArray | None) -> None:
        """The tip's path through a run's iterates (None, or a single point: none)."""
        if tips is not None and len(tips) > 1:
            pairs = np.stack([tips[:-1], tips[1:]], axis=1)
            self.server.scene.add_line_segments("/trail", pairs, (110, 110, 110),
                                                thickness=0.004 * self.robot.total_length)
        else:
            with contextlib.suppress(Exception):  # viser: nothing of that name yet
                self.server.scene.remove_by_name("/trail")

    # -- GUI --------------------------------------------------------------------------

    def _build_gui(self) -> None:
        gui, robot = self.server.gui, self.robot
        gui.add_markdown(f"**{robot.name or 'robot'}**: {robot.n_segments} segments, "
                         f"{robot.total_length:g} {robot.unit or 'length units'} long")
        with gui.add_folder("Inverse kinematics"):
            methods = [m for m in METHODS if get_method(m).supports(robot)
                       and (self.obstacles is None or get_method(m).name == "lm")]
            self.method = gui.add_dropdown("method", methods, initial_value=DEFAULT_METHOD)
            self.beta = gui.add_slider("beta (paper's methods)", min=0.05, max=2.0, step=0.05,
                                       initial_value=DEFAULT_OPTIONS.beta)
            self.task = gui.add_dropdown("task", TASK_NAMES, initial_value=DEFAULT_OPTIONS.task)
            self.warm = gui.add_checkbox("start from the shown configuration",
                                         initial_value=True)
            self.trail = gui.add_checkbox("show the iterates' tip path", initial_value=True)
            replay = gui.add_button("replay the last run")
            self.status = gui.add_markdown("drag the target (green) to solve")
        for handle in (self.method, self.beta):
            handle.on_update(lambda _e: self._resolve())
        self.task.on_update(lambda _e: self._task_changed())
        replay.on_click(lambda _e: self._replay())
        self.sliders: list[tuple[str, int, Any]] = []
        with gui.add_folder("Forward kinematics", expand_by_default=False):
            self._build_sliders()
            to_tip = gui.add_button("put the target at the tip")
        to_tip.on_click(lambda _e: self.move_target(self._tip()))
        self.actuator_table = None
        if robot.actuators is not None:
            kind = type(robot.actuators).__name__.lower()
            with gui.add_folder(f"Actuators ({kind})"):
                self.actuator_table = gui.add_markdown("")
        save = gui.add_button("save configuration and target")
        self.saved = gui.add_markdown("")
        save.on_click(lambda _e: self._save_clicked())

    def _build_sliders(self) -> None:
        gui, robot = self.server.gui, self.robot
        lim = robot.limits
        unit = robot.unit or "length"
        for i in range(robot.n_segments):
            ell = robot.lengths[i]
            top = self._kappa_top(i, float(ell))
            k = gui.add_slider(f"kappa_{i + 1} [1/{unit}]", min=0.0, max=top,
                               step=top / 200, initial_value=0.0)
            p = gui.add_slider(f"phi_{i + 1} [rad]", min=-math.pi, max=math.pi, step=0.01,
                               initial_value=0.0)
            self.sliders += [("kappa", i, k), ("phi", i, p)]
            if robot.extensible[i]:
                lo, hi = (float(v) for v in lim.length_limits[i])
                e = gui.add_slider(f"l_{i + 1} [{unit}]", min=lo, max=hi,
                                   step=(hi - lo) / 200, initial_value=float(ell))
                self.sliders.append(("length", i, e))
        for _, _, handle in self.sliders:
            handle.on_update(lambda _e: self._slider_moved())

    def _kappa_top(self, i: int, length: float) -> float:
        """Largest curvature of segment i at ``length`` within its bending and curvature
        limits (a full turn for a segment without them)."""
        lim = self.robot.limits
        bend = float(lim.max_bending[i]) if np.isfinite(lim.max_bending[i]) else 2 * math.pi
        return float(min(lim.max_curvature[i], bend / length))

    def _sync_gui(self, c: Configuration) -> None:
        self._state.syncing = True
        try:
            for kind, i, handle in self.sliders:
                if kind == "kappa":  # the bending limit's curvature at this length
                    top = self._kappa_top(i, float(max(c.lengths[i], 1e-12)))
                    handle.max, handle.step = top, top / 200
                value = {"kappa": abs(c.kappa[i]), "length": c.lengths[i],
                         "phi": _wrap(c.phi[i] + (math.pi if c.kappa[i] < 0 else 0.0))}[kind]
                handle.value = float(np.clip(value, handle.min, handle.max))
        finally:
            self._state.syncing = False
        if self.actuator_table is not None:
            self.actuator_table.content = self._actuator_text(c)

    def _actuator_text(self, c: Configuration) -> str:
        robot = self.robot
        values = robot.actuator_lengths(c.kappa, c.phi, c.lengths)
        unit = robot.unit or ""
        inside = robot.within_limits(c.kappa, c.phi, c.lengths)
        rows = ["| segment | " + " | ".join(f"#{j + 1}" for j in range(values.shape[1]))
                + " |", "|---" * (values.shape[1] + 1) + "|"]
        rows += [f"| {i + 1} | " + " | ".join(f"{v:.4g}" for v in values[i]) + " |"
                 for i in range(values.shape[0])]
        return (f"lengths [{unit}]\n\n" + "\n".join(rows)
                + ("\n\nwithin the limits" if inside else "\n\n**outside the limits**"))

    def _slider_moved(self) -> None:
        with self._draw_lock:  # waits while another thread syncs the sliders
            if self._state.syncing:  # our own sync's callback
                return
            c = self._state.configuration
            kappa, phi, ell = c.kappa.copy(), c.phi.copy(), c.lengths.copy()
            for kind, i, handle in self.sliders:
                {"kappa": kappa, "phi": phi, "length": ell}[kind][i] = handle.value
            for i in range(self.robot.n_segments):  # a longer segment bends less far
                kappa[i] = min(kappa[i], self._kappa_top(i, float(ell[i])))
            self._generation += 1  # a replay stops
            self._draw_trail(None)  # the shown configuration is no run's any more
            self.show(Configuration(kappa, phi, ell))
            self.status.content = "forward kinematics: tip at " + ", ".join(
                f"{v:.4g}" for v in self._tip()[:3, 3])

    def _tip(self) -> FloatArray:
        c = self._state.configuration
        return np.asarray(self.robot.fk(c.kappa, c.phi, c.lengths))

    def _save_clicked(self) -> None:
        try:
            self.saved.content = f"saved to `{self.save()}`"
        except OSError as exc:
            self.saved.content = f"could not save: {exc}"

    # -- solving ----------------------------------------------------------------------

    def _task_changed(self) -> None:
        """A position target has no orientation to drag: hide the rotation rings."""
        self.target_control.disable_rotations = self.task.value == "position"
        self._resolve()

    def _resolve(self) -> None:
        self._state.dirty = True
        self._wake.set()

    def _solve_loop(self) -> None:
        while not self._stop.is_set():
            self._wake.wait(timeout=0.1)
            self._wake.clear()
            if self._stop.is_set():
                return
            with self._pose_lock:
                position, wxyz = self.target_control.position, self.target_control.wxyz
            pose = (*position, *wxyz)
            if pose == self._state.solved_pose and not self._state.dirty:
                continue
            self._state.solved_pose, self._state.dirty = pose, False
            try:
                self._solve(_pose(position, wxyz))
            except Exception as exc:  # shown in the viewer; the loop goes on
                self.status.content = f"**error**: {exc}"

    def _solve(self, target: FloatArray) -> None:
        options = ccik.SolveOptions(beta=float(self.beta.value), task=self.task.value)
        c = self._state.configuration
        warm = bool(self.warm.value) and np.all(c.lengths > 0)
        start = time.perf_counter()
        result = ccik.solve(self.robot, target, self.method.value, options,
                            kappa0=c.kappa if warm else None, phi0=c.phi if warm else None,
                            history=True, scene=self.obstacles)
        seconds = time.perf_counter() - start
        self._state.target = target
        tips = None
        if self.trail.value and result.history is not None:
            h = result.history
            tips = self.robot.fk(h.kappa, h.phi, np.maximum(h.lengths, 1e-12))[:, :3, 3]
        previous = self._state.solution
        with self._draw_lock:
            self._generation += 1
            self._draw_trail(tips)
            self.show(Configuration(result.kappa, result.phi, result.lengths))
            self.status.content = _status_text(self.robot, result, seconds,
                                               first=not self._solved_once)
            self._solved_once = True
            self._state.solution = Solution(target, result, seconds,
                                            1 if previous is None else previous.count + 1)

    def _replay(self) -> None:
        solution = self._state.solution
        if solution is None or self._replaying.is_set():
            return
        result, h = solution.result, solution.result.history
        if h is None:
            return
        self._replaying.set()
        generation = self._generation

        def run() -> None:
            try:
                steps = len(h.kappa)
                pause = REPLAY_SECONDS / max(steps, 1)
                for k in range(steps + 1):
                    with self._draw_lock:
                        if self._generation != generation:  # a newer solution is shown
                            return
                        if k == steps:  # the run's answer again
                            self.show(Configuration(result.kappa, result.phi,
                                                    result.lengths))
                            self.status.content = _status_text(self.robot, result, None)
                            return
                        self.show(Configuration(h.kappa[k], h.phi[k], h.lengths[k]))
                        self.status.content = (f"replay: iteration {k} of {steps - 1}, e_V "
                                               f"{h.error[k]:.3g}")
                    time.sleep(pause)
            finally:
                self._replaying.clear()

        threading.Thread(target=run, name="ccik-view-replay", daemon=True).start()


def _status_text(robot: Robot, r: ccik.IKResult, seconds: float | None,
                 first: bool = False) -> str:
    unit = robot.unit or "length units"
    took = "" if seconds is None else f" in {1e3 * seconds:.2f} ms"
    if first and seconds is not None:
        took += " (the first solve also loads the compiled solver)"
    lines = [f"**{r.status}** ({r.method}): {r.iterations} iterations{took}",
             f"position error {r.position_error:.3g} {unit}, rotation error "
             f"{r.rotation_error:.3g} rad"]
    if r.coiled:
        lines.append(f"**coiled**: a segment bends {r.max_bending:.3g} rad (> 2 pi)")
    if r.clearance is not None:
        lines.append(f"body {r.clearance:.3g} {unit} from the nearest obstacle"
                     + (" (**collision**)" if r.clearance < 0 else ""))
    if not r.physical:
        lines.append(f"**virtual lengths not converged**: vvl stopped {r.length_error:.3g} "
                     f"{unit} from L; the pose shown is the robot's at L")
    return "\n\n".join(lines)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _wxyz(R: FloatArray) -> FloatArray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def _pose(position: Any, wxyz: Any) -> FloatArray:
    """4x4 pose from a position and a quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in wxyz)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    T[:3, 3] = np.asarray(position, dtype=float)
    return T
