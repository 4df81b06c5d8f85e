"""Success rates over (n, method, iteration limit, tolerance, criterion) from stored rows."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa

from ccik.study.protocol import Protocol
from ccik.study.schema import HIT_COLUMNS
from ccik.study.stats import wilson_interval
from ccik.study.storage import ResultsStore

SUMMARY_COLUMNS = ["n_segments", "method", "max_iter", "tol", "criterion", "trials",
                   "success_rate", "ci_low", "ci_high", "mean_iterations", "median_iterations"]
CRITERIA = HIT_COLUMNS


def hit_matrix(table: pa.Table, column: str, n_tols: int) -> np.ndarray:
    """The (rows, n_tols) matrix of first iterations (-1 = never) of a list column."""
    flat = table.column(column).combine_chunks().flatten().to_numpy(zero_copy_only=False)
    return np.asarray(flat, dtype=np.int64).reshape(-1, n_tols)


def summarize_store(store: ResultsStore) -> pd.DataFrame:
    """:func:`summarize` of every stored row of ``store``."""
    columns = ["n_segments", "method", *HIT_COLUMNS.values()]
    return summarize(store.read(columns=columns), store.protocol)


def summarize(table: pa.Table, protocol: Protocol) -> pd.DataFrame:
    """One row per (n, method, limit, tol, criterion) with Wilson 95% intervals.

    A trial succeeds at (limit N, tol) when its first hit of tol is <= N;
    mean and median iterations are over the successful trials.
    """
    n_tols = len(protocol.tolerances)
    ns = table.column("n_segments").to_numpy()
    methods = np.asarray(table.column("method").to_pylist(), dtype=object)
    hits = {crit: hit_matrix(table, col, n_tols) for crit, col in CRITERIA.items()}
    records = []
    for n in protocol.segments:
        for method in protocol.methods:
            mask = (ns == n) & (methods == method)
            trials = int(mask.sum())
            if trials == 0:
                continue
            for crit, H in hits.items():
                sub = H[mask]
                for j, tol in enumerate(protocol.tolerances):
                    first = sub[:, j]
                    for limit in sorted(protocol.iteration_limits):
                        ok = (first >= 0) & (first <= limit)
                        k = int(ok.sum())
                        lo, hi = wilson_interval(k, trials)
                        its = first[ok]
                        records.append({
                            "n_segments": n, "method": method, "max_iter": limit, "tol": tol,
                            "criterion": crit, "trials": trials, "success_rate": k / trials,
                            "ci_low": lo, "ci_high": hi,
                            "mean_iterations": float(its.mean()) if k else np.nan,
                            "median_iterations": float(np.median(its)) if k else np.nan,
                        })
    return pd.DataFrame.from_records(records, columns=SUMMARY_COLUMNS)


def versus(summary: pd.DataFrame, method: str, baseline: str,
           criterion: str = "success") -> pd.DataFrame:
    """``method``'s change against ``baseline`` per (n, limit, tol): success in
    percentage points and mean iterations in percent."""
    s = summary[summary.criterion == criterion]
    keys = ["n_segments", "max_iter", "tol"]
    a = s[s.method == method].set_index(keys)
    b = s[s.method == baseline].set_index(keys)
    joined = pd.merge(a, b, left_index=True, right_index=True, suffixes=("_m", "_b"))
    out = pd.DataFrame({
        "delta_pp": 100.0 * (joined.success_rate_m - joined.success_rate_b),
        "delta_iterations_pct": 100.0 * (joined.mean_iterations_m - joined.mean_iterations_b)
        / joined.mean_iterations_b,
    })
    return out.reset_index()
