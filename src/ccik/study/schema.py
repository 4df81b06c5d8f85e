"""The study's stored rows: every column, its type and meaning, and the schema version.

One row per (trial, method) in each chunk file; this is the one list of columns
(``compute`` writes them, ``storage`` tags files with the version, ``data`` and
``summary`` read them). The README's table documents the same columns.
"""

from __future__ import annotations

import pyarrow as pa

SCHEMA_VERSION = 3
"""Version of the row layout, stored in ``protocol.json`` (2: tip position and rotation
errors added; 3: target lengths and ``within_limits``)."""

_FLOATS = pa.list_(pa.float64())
_HITS = pa.list_(pa.int32())

SCHEMA = pa.schema([
    pa.field("n_segments", pa.int8(), metadata={"doc": "number of segments n"}),
    pa.field("method", pa.string(), metadata={"doc": "IK method"}),
    pa.field("group", pa.int16(), metadata={"doc": "group index"}),
    pa.field("trial", pa.int32(), metadata={"doc": "trial index within the group"}),
    pa.field("target_theta", _FLOATS, metadata={"doc": "target bending angles (n) [rad]"}),
    pa.field("target_phi", _FLOATS, metadata={"doc": "target bending planes (n) [rad]"}),
    pa.field("target_lengths", _FLOATS, metadata={"doc": "target segment lengths (n) [length]"}),
    pa.field("success", pa.bool_(), metadata={"doc": "success criterion met at options.tol"}),
    pa.field("status", pa.string(), metadata={"doc": "CONVERGED, MAX_ITERATIONS, NON_FINITE"}),
    pa.field("iterations", pa.int32(), metadata={"doc": "steps taken"}),
    pa.field("error", pa.float64(), metadata={"doc": "final e_V (dimensionless)"}),
    pa.field("length_error", pa.float64(), metadata={"doc": "final max |l - L| [length]"}),
    pa.field("position_error", pa.float64(), metadata={"doc": "final tip distance [length]"}),
    pa.field("rotation_error", pa.float64(), metadata={"doc": "final tip rotation [rad]"}),
    pa.field("max_bending", pa.float64(), metadata={"doc": "final max |kappa_i l_i| [rad]"}),
    pa.field("coiled", pa.bool_(), metadata={"doc": "some segment bent past 2 pi"}),
    pa.field("first_hit", _HITS,
             metadata={"doc": "per tolerance, first iteration meeting it fully, -1 never"}),
    pa.field("pose_first_hit", _HITS,
             metadata={"doc": "per tolerance, first iteration meeting it by the pose"}),
    pa.field("final_kappa", _FLOATS, metadata={"doc": "final curvatures (n) [1/length]"}),
    pa.field("final_phi", _FLOATS, metadata={"doc": "final planes (n) [rad]"}),
    pa.field("final_lengths", _FLOATS, metadata={"doc": "final lengths (n) [length]"}),
    pa.field("within_limits", pa.bool_(),
             metadata={"doc": "the final configuration lies within the robot's limits"}),
])
"""The columns of a chunk file, in order."""

HIT_COLUMNS = {"success": "first_hit", "pose": "pose_first_hit"}
"""The two success criteria of the summaries and the columns of their first hits:
ccik's (pose and lengths back at L) and the paper's (pose only)."""
