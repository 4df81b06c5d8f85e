"""Robot kinematics against the classical arc transform, expm and finite differences."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

import ccik
from ccik import se3
from tests.oracles import (
    fk_expm,
    fk_webster_jones,
    jacobian_complex_step,
    jacobian_fd,
    strain_twist,
)


def random_configurations(rng: np.random.Generator, count: int, n: int,
                          theta_max: float = 2 * np.pi) -> tuple[np.ndarray, ...]:
    lengths = rng.uniform(0.2, 2.0, size=(count, n))
    theta = rng.uniform(-theta_max, theta_max, size=(count, n))
    phi = rng.uniform(-np.pi, np.pi, size=(count, n))
    return theta / lengths, phi, lengths


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_fk_matches_webster_jones_and_expm(n: int) -> None:
    rng = np.random.default_rng(n)
    count = 600
    kappa, phi, lengths = random_configurations(rng, count, n)
    kappa[::7, 0] = 0.0  # exactly straight segments
    kappa[1::7, -1] = 1e-10
    robot = ccik.Robot(np.ones(n))
    T = robot.fk(kappa, phi, lengths)
    assert T.shape == (count, 4, 4)
    for i in range(count):
        np.testing.assert_allclose(T[i], fk_webster_jones(kappa[i], phi[i], lengths[i]),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(T[i], fk_expm(kappa[i], phi[i], lengths[i]),
                                   rtol=0, atol=1e-12)


def test_nominal_lengths_are_the_default() -> None:
    robot = ccik.Robot([0.5, 1.5])
    kappa, phi = np.array([1.0, -2.0]), np.array([0.3, 2.0])
    np.testing.assert_array_equal(robot.fk(kappa, phi), robot.fk(kappa, phi, [0.5, 1.5]))
    np.testing.assert_allclose(robot.fk([0, 0], [1, 2]) @ [0, 0, 0, 1], [0, 0, 2.0, 1])


def test_batch_axes_broadcast() -> None:
    robot = ccik.Robot([1.0, 1.0, 1.0])
    kappa = np.random.default_rng(0).normal(size=(4, 5, 3))
    T = robot.fk(kappa, np.zeros(3))
    assert T.shape == (4, 5, 4, 4)
    np.testing.assert_array_equal(T[2, 3], robot.fk(kappa[2, 3], np.zeros(3)))
    assert robot.jacobian(kappa, np.zeros(3), wrt_lengths=True).shape == (4, 5, 6, 9)


def test_frames_are_the_partial_products() -> None:
    rng = np.random.default_rng(3)
    kappa, phi, lengths = (a[0] for a in random_configurations(rng, 1, 4))
    frames = ccik.Robot(lengths).frames(kappa, phi)
    for i in range(4):
        np.testing.assert_allclose(frames[i], fk_expm(kappa[:i + 1], phi[:i + 1], lengths[:i + 1]),
                                   atol=1e-12)


def test_backbone_points_lie_on_each_arc() -> None:
    rng = np.random.default_rng(4)
    kappa, phi, lengths = (a[0] for a in random_configurations(rng, 1, 3))
    robot = ccik.Robot(lengths)
    pts = robot.backbone(kappa, phi, points_per_segment=17)
    frames = robot.frames(kappa, phi)
    assert pts.shape == (3, 17, 3)
    np.testing.assert_allclose(pts[0, 0], 0.0, atol=1e-15)
    for i in range(3):
        np.testing.assert_allclose(pts[i, -1], frames[i, :3, 3], atol=1e-12)
        base = np.eye(4) if i == 0 else frames[i - 1]
        for j, s in enumerate(np.linspace(0.0, lengths[i], 17)):
            expected = base @ fk_webster_jones([kappa[i]], [phi[i]], [s])
            np.testing.assert_allclose(pts[i, j], expected[:3, 3], atol=1e-12)


SPECIAL = {
    "random": lambda rng, n: rng.uniform(-2.0, 2.0, n),
    "straight": lambda rng, n: np.zeros(n),
    "kappa 1e-9": lambda rng, n: rng.choice([-1.0, 1.0], n) * 1e-9,
    "kappa 1e-6": lambda rng, n: rng.choice([-1.0, 1.0], n) * 1e-6,
    "theta near pi": lambda rng, n: np.pi + rng.normal(0, 1e-3, n),
    "theta near 2pi": lambda rng, n: 2 * np.pi + rng.normal(0, 1e-3, n),
    "negative": lambda rng, n: -rng.uniform(0.5, 3.0, n),
}


@pytest.mark.parametrize("case", sorted(SPECIAL))
@pytest.mark.parametrize("length_scale", [0.01, 1.0, 100.0])
def test_jacobian_matches_finite_differences(case: str, length_scale: float) -> None:
    rng = np.random.default_rng(zlib.crc32(case.encode()))
    worst = 0.0
    for n in (1, 2, 3, 4, 7):
        for _ in range(3):
            lengths = length_scale * rng.uniform(0.5, 1.5, n)
            theta = SPECIAL[case](rng, n)
            kappa = theta / lengths
            if case.startswith("kappa"):
                kappa = theta  # the curvature itself is tiny
            phi = rng.uniform(-np.pi, np.pi, n)
            robot = ccik.Robot(lengths)
            J = robot.jacobian(kappa, phi, lengths, wrt_lengths=True)
            J_fd = jacobian_fd(kappa, phi, lengths, wrt_lengths=True)
            worst = max(worst, float(np.abs(J - J_fd).max() / np.abs(J_fd).max()))
            np.testing.assert_allclose(robot.jacobian(kappa, phi, lengths), J[:, :2 * n])
    assert worst < 1e-6


@pytest.mark.parametrize("case", sorted(SPECIAL))
def test_jacobian_columns_match_complex_step(case: str) -> None:
    """phi and l columns one by one, including the tiny phi columns of a nearly
    straight segment, which finite differences cannot resolve.

    Each is held to 1e-10 of its own scale plus 1e-14 of the Jacobian's (the
    arc formula rounds 1 - cos(theta) near 0). kappa columns are left to the
    finite-difference test: the arc formula's own d/dkappa of sin(theta)/kappa
    cancels catastrophically near kappa = 0, so complex steps cannot check them.
    """
    rng = np.random.default_rng(zlib.crc32(case.encode()) + 1)
    for n in (1, 3, 5):
        lengths = rng.uniform(0.5, 1.5, n)
        theta = SPECIAL[case](rng, n)
        kappa = theta if case.startswith("kappa") else theta / lengths
        phi = rng.uniform(-np.pi, np.pi, n)
        J = ccik.Robot(lengths).jacobian(kappa, phi, wrt_lengths=True)
        J_cs = jacobian_complex_step(kappa, phi, lengths)
        for c in range(n, 3 * n):
            atol = 1e-10 * np.abs(J_cs[:, c]).max() + 1e-14 * np.abs(J_cs).max()
            np.testing.assert_allclose(J[:, c], J_cs[:, c], rtol=0, atol=atol)


def test_jacobian_columns_follow_the_paper_formula() -> None:
    """Column a of segment i is Ad(T_{i-1}) dexp(V_i) dV_i/da (the paper's eq. (jacobian))."""
    rng = np.random.default_rng(9)
    n = 4
    lengths = rng.uniform(0.5, 1.5, n)
    kappa = rng.uniform(-2, 2, n)
    kappa[1] = 0.0
    phi = rng.uniform(-np.pi, np.pi, n)
    robot = ccik.Robot(lengths)
    J = robot.jacobian(kappa, phi, wrt_lengths=True)
    frames = robot.frames(kappa, phi)
    for i in range(n):
        base = np.eye(4) if i == 0 else frames[i - 1]
        V = strain_twist(kappa[i], phi[i], lengths[i])
        D = se3.adjoint(base) @ se3.left_jacobian(V)
        c, s, ell = np.cos(phi[i]), np.sin(phi[i]), lengths[i]
        dV = {"kappa": ell * np.array([-s, c, 0, 0, 0, 0]),
              "phi": ell * kappa[i] * np.array([-c, -s, 0, 0, 0, 0]),
              "l": V / ell}
        for block, name in enumerate(("kappa", "phi", "l")):
            np.testing.assert_allclose(J[:, block * n + i], D @ dV[name], atol=1e-13)


def test_kappa_column_limit_at_zero_is_not_the_papers_zero() -> None:
    """At kappa = 0 the linear part of V^kappa is -(l^2/2) R(phi) e_x (paper-notes.md)."""
    ell, phi = 1.7, 0.4
    J = ccik.Robot([ell]).jacobian([0.0], [phi])
    np.testing.assert_allclose(J[:, 0], [-ell * np.sin(phi), ell * np.cos(phi), 0.0,
                                         -ell**2 / 2 * np.cos(phi), -ell**2 / 2 * np.sin(phi), 0.0],
                               atol=1e-15)
    np.testing.assert_array_equal(J[:, 1], np.zeros(6))  # phi column vanishes when straight
