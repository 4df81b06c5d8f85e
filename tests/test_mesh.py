"""Triangle meshes as obstacles: exact distances against trimesh's own closest points and
against the box primitive, inside and outside, files, and IK that keeps clear of them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

import ccik
from ccik.errors import CcikError, SceneFileError

trimesh = pytest.importorskip("trimesh")

FloatArray = NDArray[np.float64]


def arc(robot: ccik.Robot, x: FloatArray, k: int, s: FloatArray) -> FloatArray:
    """Points of segment k at arc lengths s, from the robot's frames (NumPy, not the
    clearance kernel)."""
    n = robot.n_segments
    kappa, phi = x[k], x[n + k]
    T = np.eye(4) if k == 0 else robot.frames(x[:n], x[n:2 * n], x[2 * n:])[k - 1]
    if kappa == 0.0:
        local = np.stack([0 * s, 0 * s, s], axis=-1)
    else:
        bend = 2.0 * np.sin(0.5 * kappa * s) ** 2 / kappa
        local = np.stack([bend * np.cos(phi), bend * np.sin(phi), np.sin(kappa * s) / kappa],
                         axis=-1)
    out: FloatArray = T[:3, 3] + local @ T[:3, :3].T
    return out


def surface_distance(mesh: Any, q: FloatArray) -> FloatArray:
    """Distance from points q (S, 3) to the mesh's surface by trimesh's closest point on
    every triangle (no acceleration structure needed)."""
    tri = mesh.triangles
    S, F = len(q), len(tri)
    pts = np.repeat(q, F, axis=0)
    near = trimesh.triangles.closest_point(np.tile(tri, (S, 1, 1)), pts)
    out: FloatArray = np.linalg.norm(pts - near, axis=1).reshape(S, F).min(axis=1)
    return out


def oracle(robot: ccik.Robot, x: FloatArray, mesh: Any, samples: int = 1201
           ) -> float:
    """The body's distance to the mesh surface: dense samples, each local minimum refined
    by golden-section search."""
    n = robot.n_segments
    best = np.inf
    for k in range(n):
        length = x[2 * n + k]
        s = np.linspace(0.0, length, samples)
        f = surface_distance(mesh, arc(robot, x, k, s))
        best = min(best, float(f.min()) - robot.radius[k])
        for i in (np.flatnonzero((f[1:-1] <= f[:-2]) & (f[1:-1] <= f[2:])) + 1).tolist():

            def along(t: float, k: int = k) -> float:
                return float(surface_distance(mesh, arc(robot, x, k, np.array([t])))[0])

            res = minimize_scalar(along, bounds=(s[i - 1], s[i + 1]), method="bounded",
                                  options={"xatol": 1e-13})
            best = min(best, float(res.fun) - robot.radius[k])
    return best


def configurations(rng: np.random.Generator, robot: ccik.Robot, count: int) -> FloatArray:
    n = robot.n_segments
    kappa = rng.choice([0.0, 1e-7, 0.5, 1.5, 3.0, 7.0], (count, n)) * rng.choice(
        [-1.0, 1.0], (count, n))
    return np.concatenate([kappa, rng.uniform(-np.pi, np.pi, (count, n)),
                           np.tile(robot.lengths, (count, 1))], axis=1)


def test_closed_meshes_are_told_from_open_ones_and_wound_outwards() -> None:
    ico = trimesh.creation.icosphere(1)
    closed = ccik.Mesh(ico.vertices, ico.faces)
    assert closed.closed
    flipped = ccik.Mesh(ico.vertices, ico.faces[:, ::-1])
    assert flipped.closed
    v = flipped.vertices[flipped.faces]
    assert np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() > 0  # outwards
    assert not ccik.Mesh(ico.vertices, ico.faces[1:]).closed  # a hole
    assert closed == ccik.Mesh(ico.vertices.tolist(), ico.faces.tolist())
    assert hash(closed) == hash(ccik.Mesh(ico.vertices, ico.faces))


@pytest.mark.parametrize("seed", range(3))
def test_mesh_clearance_agrees_with_trimesh_closest_points(seed: int) -> None:
    rng = np.random.default_rng(seed)
    robot = ccik.Robot([1.0, 0.8, 1.2], radius=rng.uniform(0.0, 0.05))
    ico = trimesh.creation.icosphere(1, radius=0.4)
    ico.vertices *= rng.uniform(0.5, 1.5, 3)  # an ellipsoid's polyhedron: not a sphere
    ico.apply_translation(rng.normal(0.0, 0.6, 3) + np.array([0.0, 0.0, 1.5]))
    scene = ccik.Scene([ccik.Mesh(ico.vertices, ico.faces)])
    xs = configurations(rng, robot, 12)
    n = robot.n_segments
    got = robot.clearance(xs[:, :n], xs[:, n:2 * n], xs[:, 2 * n:], scene=scene)[:, 0]
    # the polyhedron is convex: inside is behind every face's plane
    pts = robot.backbone(xs[:, :n], xs[:, n:2 * n], xs[:, 2 * n:],
                         points_per_segment=65).reshape(len(xs), -1, 3)
    heights = np.einsum("spk,fk->spf", pts, ico.face_normals) - np.einsum(
        "fk,fk->f", ico.triangles[:, 0], ico.face_normals)
    inside = (heights < 0.0).all(axis=2).any(axis=1)
    checked = 0
    for x, value, enters in zip(xs, got, inside, strict=True):
        if enters:
            assert value < 0.0
            continue
        expected = oracle(robot, x, ico)
        if expected < -robot.radius.max():  # the backbone touches between samples
            continue
        assert value == pytest.approx(expected, abs=1e-9 * robot.total_length)
        assert value <= expected + ccik.scene.CLEARANCE_TOLERANCE * robot.total_length
        checked += 1
    assert checked >= 6


def test_a_box_mesh_measures_like_the_box() -> None:
    rng = np.random.default_rng(7)
    robot = ccik.Robot([1.0, 1.0, 1.0], radius=0.05)
    R = trimesh.transformations.random_rotation_matrix(rng.uniform(size=3))
    half = np.array([0.3, 0.2, 0.25])
    centre = np.array([0.4, -0.2, 1.6])
    part = trimesh.creation.box(extents=2 * half)
    part.apply_transform(R)
    part.apply_translation(centre)
    mesh = ccik.Scene([ccik.Mesh(part.vertices, part.faces)])
    box = ccik.Scene([ccik.Box(centre, half, R[:3, :3])])
    xs = configurations(rng, robot, 300)
    n = robot.n_segments
    m = robot.clearance(xs[:, :n], xs[:, n:2 * n], scene=mesh)[:, 0]
    b = robot.clearance(xs[:, :n], xs[:, n:2 * n], scene=box)[:, 0]
    clear = b > 0.0
    assert clear.sum() > 50
    assert (~clear).sum() > 20
    assert np.abs(m[clear] - b[clear]).max() <= 1e-9 * robot.total_length
    # entering: minus the backbone's depth (a lower bound, to MESH_DEPTH_TOLERANCE)
    tol = ccik.scene.MESH_DEPTH_TOLERANCE * robot.total_length
    assert (m[~clear] >= b[~clear] - 1e-9).all()
    assert (m[~clear] <= b[~clear] + tol + 1e-9).all()
    assert (m[b < -robot.radius.max() - tol] < 0.0).all()


def test_an_open_mesh_has_no_inside() -> None:
    robot = ccik.Robot([1.0], radius=0.0)
    sheet = ccik.Mesh([[-1, -1, 0.5], [1, -1, 0.5], [1, 1, 0.5], [-1, 1, 0.5]],
                      [[0, 1, 2], [0, 2, 3]])
    assert not sheet.closed
    scene = ccik.Scene([sheet])
    through = robot.clearance([0.0], [0.0], scene=scene)[0]
    assert through == pytest.approx(0.0, abs=1e-12)  # the backbone crosses the sheet
    below = ccik.Robot([0.3]).clearance([0.0], [0.0], scene=scene)[0]
    assert below == pytest.approx(0.2, abs=1e-12)
    close = robot.closest([0.0], [0.0], scene=scene)
    assert close.arc_length[0] == pytest.approx(0.5, abs=1e-9)


def test_mesh_files_and_scene_files(tmp_path: Path) -> None:
    part = trimesh.creation.box(extents=[20.0, 20.0, 20.0])  # drawn in mm
    part.export(tmp_path / "part.stl")
    mesh = ccik.Mesh.from_file(tmp_path / "part.stl", scale=0.001, offset=[0.0, 0.0, 0.2])
    assert mesh.closed
    assert len(mesh.faces) == 12
    assert np.allclose(mesh.vertices.min(axis=0), [-0.01, -0.01, 0.19])
    (tmp_path / "scene.toml").write_text(
        '[[obstacles]]\nkind = "mesh"\nfile = "part.stl"\nscale = 0.001\n'
        'offset = [0.0, 0.0, 0.2]\n', encoding="utf-8")
    scene = ccik.Scene.from_file(tmp_path / "scene.toml")
    assert scene[0] == mesh
    scene.to_file(tmp_path / "inline.toml")  # vertices and faces inline
    assert ccik.Scene.from_file(tmp_path / "inline.toml") == scene
    robot = ccik.Robot([0.1], radius=0.002, unit="m")
    # straight up: the tip at 0.1, the part's bottom at 0.19, the body 2 mm thick
    assert robot.clearance([0.0], [0.0], scene=scene)[0] == pytest.approx(0.088, abs=1e-12)
    bad = {
        'kind = "mesh"\nfile = "missing.stl"\n': "missing.stl",
        'kind = "mesh"\nfile = "part.stl"\nvertices = [[0, 0, 0]]\n': "either 'file'",
        'kind = "mesh"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nfaces = [[0, 1, 3]]\n':
            "index the 3 vertices",
        'kind = "mesh"\nfile = "part.stl"\ncolour = 1\n': "unknown key",
    }
    for body, message in bad.items():
        (tmp_path / "bad.toml").write_text("[[obstacles]]\n" + body, encoding="utf-8")
        with pytest.raises(SceneFileError, match="obstacles\\[0\\] \\(mesh\\)") as info:
            ccik.Scene.from_file(tmp_path / "bad.toml")
        assert message in str(info.value)
    (tmp_path / "junk.stl").write_text("not a mesh", encoding="utf-8")
    with pytest.raises(CcikError, match=r"junk\.stl"):
        ccik.Mesh.from_file(tmp_path / "junk.stl")


def test_ik_keeps_clear_of_meshes() -> None:
    rng = np.random.default_rng(3)
    robot = ccik.Robot([1.0, 1.0, 1.0], radius=0.05)
    ball = trimesh.creation.icosphere(1, radius=0.2)
    solved = 0
    for _ in range(12):
        theta, phi = rng.uniform(0.0, np.pi / 2, 3), rng.uniform(-np.pi, np.pi, 3)
        pts = robot.backbone(theta, phi, points_per_segment=9).reshape(-1, 3)
        d = rng.normal(size=3)
        part = ball.copy()
        part.apply_translation(pts[rng.integers(4, len(pts))] + 0.32 * d / np.linalg.norm(d))
        scene = ccik.Scene([ccik.Mesh(part.vertices, part.faces)])
        if robot.clearance(theta, phi, scene=scene).min() < 0.01:
            continue  # the hidden configuration must be clear
        res = ccik.solve(robot, robot.fk(theta, phi), scene=scene,
                         options=ccik.SolveOptions(margin=0.01))
        exact = robot.clearance(res.kappa, res.phi, scene=scene).min()
        assert res.clearance == pytest.approx(exact, abs=1e-12)
        assert exact >= 0.01 - 1e-12  # every answer, converged or not
        solved += res.success
    assert solved >= 6
