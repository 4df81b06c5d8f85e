"""How a protocol's trials are cut into chunks, and each chunk's targets.

A chunk is ``chunk_trials`` consecutive trials of one (n, group): the unit of
execution and of storage (one Parquet file). Targets are drawn per
``rng_block`` of trials from ``SeedSequence(seed, spawn_key=(n, group, block))``,
so they are the same whatever the chunk size, executor or worker count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ccik.study.protocol import Protocol
from ccik.study.sampling import configurations_within


@dataclass(frozen=True, order=True)
class ChunkKey:
    """Trials ``[start, stop)`` of group ``group`` of the n-segment robot."""

    n_segments: int
    group: int
    start: int
    stop: int

    @property
    def name(self) -> str:
        """File stem, e.g. ``n3-g007-t000000-001000``."""
        return f"n{self.n_segments}-g{self.group:03d}-t{self.start:06d}-{self.stop:06d}"

    @property
    def trials(self) -> int:
        return self.stop - self.start


def plan(protocol: Protocol, chunk_trials: int) -> list[ChunkKey]:
    """Every chunk of the protocol, in order (n, group, start)."""
    keys = []
    for n in protocol.segments:
        for g in range(protocol.groups):
            for start in range(0, protocol.trials, chunk_trials):
                keys.append(ChunkKey(n, g, start, min(start + chunk_trials, protocol.trials)))
    return keys


def chunk_joints(protocol: Protocol, key: ChunkKey
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Target bending angles, planes and lengths (trials, n) of the chunk's trials."""
    block = protocol.rng_block
    n = key.n_segments
    robot = protocol.robot(n)
    thetas, phis, ells = [], [], []
    for b in range(key.start // block, (key.stop - 1) // block + 1):
        first = b * block
        count = min(block, protocol.trials - first)
        rng = np.random.default_rng(np.random.SeedSequence(protocol.seed,
                                                           spawn_key=(n, key.group, b)))
        theta, phi, ell = configurations_within(rng, count, robot, protocol.theta_range,
                                                protocol.phi_range, protocol.scene,
                                                protocol.options.margin)
        lo = max(key.start, first) - first
        hi = min(key.stop, first + count) - first
        thetas.append(theta[lo:hi])
        phis.append(phi[lo:hi])
        ells.append(ell[lo:hi])
    return np.concatenate(thetas), np.concatenate(phis), np.concatenate(ells)
