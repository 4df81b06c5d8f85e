"""Solve one chunk: the pure function every executor runs (locally or on a Dask worker)."""

from __future__ import annotations

import numpy as np
import pyarrow as pa

import ccik
from ccik.study.chunks import ChunkKey, chunk_joints
from ccik.study.protocol import Protocol
from ccik.study.sampling import targets_from_joints
from ccik.study.schema import SCHEMA


def _lists(values: np.ndarray, dtype: pa.DataType) -> pa.ListArray:
    """(rows, k) array -> list column of length-k lists."""
    rows, k = values.shape
    offsets = pa.array(np.arange(0, rows * k + 1, k, dtype=np.int32))
    return pa.ListArray.from_arrays(offsets, pa.array(values.ravel(), type=dtype))


def solve_chunk(protocol: Protocol, key: ChunkKey, threads: int | None = None) -> pa.Table:
    """Rows ``(trial, method)`` of one chunk: every method on the chunk's targets.

    Each method runs once per target up to the largest iteration limit,
    recording the first iteration at which every tolerance is met under
    ccik's criterion (pose and lengths) and the paper's (pose only). With a scene,
    lm solves with it and the other methods without, and an answer that does not keep
    ``options.margin`` from it is a failure (status ``COLLISION``, never hitting a
    tolerance).
    """
    n = key.n_segments
    robot = protocol.robot(n)
    scene = protocol.scene
    theta, phi, ell = chunk_joints(protocol, key)
    targets = targets_from_joints(robot, theta, phi, ell if robot.extensible.any() else None)
    trials = np.arange(key.start, key.stop, dtype=np.int32)
    parts = []
    for name in protocol.methods:
        keeps = scene is not None and ccik.get_method(name).name == "lm"
        res = ccik.solve_batch(robot, targets, name, protocol.options, threads=threads,
                               scene=scene if keeps else None)
        status = np.array([ccik.Status(int(s)).name for s in res.status])
        success = res.success
        first_hit, pose_first_hit = res.first_hit, res.pose_first_hit
        if scene is not None:
            clearance = robot.clearance(res.kappa, res.phi, res.lengths, scene=scene)
            collides = clearance.min(axis=-1) < protocol.options.margin
            success = success & ~collides
            status[collides] = ccik.Status.COLLISION.name
            first_hit = np.where(collides[:, None], -1, first_hit)
            pose_first_hit = np.where(collides[:, None], -1, pose_first_hit)
        parts.append(pa.Table.from_pydict({
            "n_segments": pa.array(np.full(key.trials, n, dtype=np.int8)),
            "method": pa.array([name] * key.trials, type=pa.string()),
            "group": pa.array(np.full(key.trials, key.group, dtype=np.int16)),
            "trial": pa.array(trials),
            "target_theta": _lists(theta, pa.float64()),
            "target_phi": _lists(phi, pa.float64()),
            "target_lengths": _lists(ell, pa.float64()),
            "success": pa.array(success),
            "status": pa.array(status, type=pa.string()),
            "iterations": pa.array(res.iterations.astype(np.int32)),
            "error": pa.array(res.error),
            "length_error": pa.array(res.length_error),
            "position_error": pa.array(res.position_error),
            "rotation_error": pa.array(res.rotation_error),
            "max_bending": pa.array(res.max_bending),
            "coiled": pa.array(res.coiled),
            "first_hit": _lists(first_hit.astype(np.int32), pa.int32()),
            "pose_first_hit": _lists(pose_first_hit.astype(np.int32), pa.int32()),
            "final_kappa": _lists(np.ascontiguousarray(res.kappa), pa.float64()),
            "final_phi": _lists(np.ascontiguousarray(res.phi), pa.float64()),
            "final_lengths": _lists(np.ascontiguousarray(res.lengths), pa.float64()),
            "within_limits": pa.array(robot.within_limits(res.kappa, res.phi, res.lengths)),
        }, schema=SCHEMA))
    return pa.concat_tables(parts)
