"""Largest deviations of ccik's kinematics from independent oracles.

    python benchmarks/accuracy.py

Uses the test suite's oracles (tests/oracles.py: the Webster-Jones arc, scipy's
expm/logm, central and complex-step differences); prints one line per oracle.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.oracles import (
    axis_angle,
    fk_expm,
    fk_webster_jones,
    hat,
    jacobian_complex_step,
    jacobian_fd,
)

import ccik
from ccik import se3


def main() -> None:
    rng = np.random.default_rng(2024)
    fk_wj = fk_ex = 0.0
    for _ in range(3000):
        n = int(rng.integers(1, 8))
        L = rng.uniform(0.2, 2.0, n)
        kappa = rng.uniform(-2 * np.pi, 2 * np.pi, n) / L
        phi = rng.uniform(-np.pi, np.pi, n)
        T = ccik.Robot(L).fk(kappa, phi)
        fk_wj = max(fk_wj, float(np.abs(T - fk_webster_jones(kappa, phi, L)).max()))
        fk_ex = max(fk_ex, float(np.abs(T - fk_expm(kappa, phi, L)).max()))
    print(f"FK vs Webster-Jones arcs, 3000 configurations: max |difference| {fk_wj:.2e}")
    print(f"FK vs scipy expm of each twist, same:           max |difference| {fk_ex:.2e}")

    cases = {"random": lambda n: rng.uniform(-2, 2, n), "kappa = 0": lambda n: np.zeros(n),
             "|kappa| = 1e-9": lambda n: rng.choice([-1, 1], n) * 1e-9,
             "|kappa| = 1e-6": lambda n: rng.choice([-1, 1], n) * 1e-6,
             "theta near pi": lambda n: np.pi + rng.normal(0, 1e-3, n),
             "theta near 2 pi": lambda n: 2 * np.pi + rng.normal(0, 1e-3, n)}
    for name, draw in cases.items():
        fd = cs = 0.0
        for scale in (0.01, 1.0, 100.0):
            for n in (1, 3, 7):
                L = scale * rng.uniform(0.5, 1.5, n)
                theta = draw(n)
                kappa = theta if name.startswith("|kappa|") else theta / L
                phi = rng.uniform(-np.pi, np.pi, n)
                J = ccik.Robot(L).jacobian(kappa, phi, wrt_lengths=True)
                Jf = jacobian_fd(kappa, phi, L, wrt_lengths=True)
                fd = max(fd, float(np.abs(J - Jf).max() / np.abs(Jf).max()))
                Jc = jacobian_complex_step(kappa, phi, L)
                cols = slice(n, 3 * n)
                cs = max(cs, float(np.abs(J[:, cols] - Jc[:, cols]).max() / np.abs(Jc).max()))
        print(f"Jacobian vs central differences ({name}, L 0.01-100): max relative {fd:.1e}; "
              f"phi/l columns vs complex step: max |difference| / max |J| {cs:.1e}")

    worst = 0.0
    for angle in (np.pi, np.pi - 1e-12, np.pi - 1e-9, 1e-9, 0.0):
        for _ in range(200):
            T = np.eye(4)
            T[:3, :3] = axis_angle(rng.normal(size=3), angle)
            T[:3, 3] = rng.normal(size=3)
            from scipy.linalg import expm

            worst = max(worst, float(np.abs(expm(hat(se3.log(T))) - T).max()))
    print(f"expm(log(T)) vs T at rotation angles pi, pi - 1e-12, pi - 1e-9, 1e-9, 0: "
          f"max |difference| {worst:.2e}")


if __name__ == "__main__":
    main()
