"""Binomial confidence intervals for success rates."""

from __future__ import annotations

import numpy as np
from scipy.stats import norm


def wilson_bounds(successes: np.ndarray | int, trials: np.ndarray | int,
                  confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of binomial proportions (element-wise; NaN for 0 trials)."""
    k = np.asarray(successes, dtype=float)
    n = np.asarray(trials, dtype=float)
    z = float(norm.ppf(0.5 + confidence / 2.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1.0 + z * z / n
        centre = (p + z * z / (2.0 * n)) / denom
        half = z * np.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """:func:`wilson_bounds` of one proportion, as floats."""
    lo, hi = wilson_bounds(successes, trials, confidence)
    return float(lo), float(hi)
