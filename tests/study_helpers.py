"""Helpers of the study tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

KEYS = ["n_segments", "method", "group", "trial"]


def stored_rows(root: Path) -> pd.DataFrame:
    """Every stored row of a results directory, sorted by (n, method, group, trial)."""
    files = sorted((root / "chunks").glob("*.parquet"))
    frame: pd.DataFrame = pq.read_table(files).to_pandas()
    return frame.sort_values(KEYS).reset_index(drop=True)


def assert_same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Bitwise equality of two stored tables, list columns included."""
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for col in a.columns:
        left = a[col].map(lambda v: np.asarray(v).tobytes())
        right = b[col].map(lambda v: np.asarray(v).tobytes())
        assert (left == right).all(), col
