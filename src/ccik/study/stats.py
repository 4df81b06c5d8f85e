"""Binomial confidence intervals for success rates, and the power of paired comparisons."""

from __future__ import annotations

import math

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


def mcnemar_power(trials: int, discordant: float, delta: float, alpha: float = 0.01) -> float:
    """Power of the two-sided McNemar test at level ``alpha`` to detect a paired
    difference ``delta`` of two success rates on ``trials`` paired trials of which a
    fraction ``discordant`` (>= |delta|) are discordant (Connor 1987's normal
    approximation)."""
    if not 0 <= abs(delta) <= discordant <= 1:
        raise ValueError(f"need 0 <= |delta| <= discordant <= 1; got delta {delta}, "
                         f"discordant {discordant}")
    z = float(norm.ppf(1 - alpha / 2))
    spread = math.sqrt(discordant - delta * delta)
    if spread == 0:
        return 1.0 if delta else 0.0
    return float(norm.cdf((math.sqrt(trials) * abs(delta) - z * math.sqrt(discordant))
                          / spread))


def mcnemar_detectable(trials: int, discordant: float, power: float = 0.8,
                       alpha: float = 0.01) -> float:
    """Smallest paired difference that :func:`mcnemar_power` detects with ``power`` when a
    fraction ``discordant`` of the trials are discordant (or, for a larger difference,
    as many as it needs)."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = (lo + hi) / 2
        weak = mcnemar_power(trials, max(discordant, mid), mid, alpha) < power
        lo, hi = (mid, hi) if weak else (lo, mid)
    return hi
