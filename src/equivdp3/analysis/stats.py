"""Interval and test statistics for success rates (scipy, no torch).

Wilson score interval for k successes in n trials at confidence 1 - a, z = Phi^-1(1 - a/2):

    centre = (p + z^2 / 2n) / (1 + z^2 / n)
    half   = z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n),   p = k / n

The paper's cells are ``p +- half`` (e.g. 79/100 -> 79.00 +- 7.91). Written out rather than
taken from ``scipy.stats.binomtest`` so the half-width is available directly; the tests check
both bounds against scipy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from scipy.special import ndtri
from scipy.stats import fisher_exact

from equivdp3.analysis.exceptions import StatsInputError


def _check_counts(successes: int, trials: int) -> None:
    if int(successes) != successes or int(trials) != trials:
        raise StatsInputError(
            f"counts must be integers, got successes={successes}, trials={trials}"
        )
    if trials <= 0:
        raise StatsInputError(f"trials must be positive, got {trials}; a cell needs episodes")
    if not 0 <= successes <= trials:
        raise StatsInputError(
            f"successes must lie in [0, trials={trials}], got {successes}; check the records"
        )


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise StatsInputError(f"confidence must lie in (0, 1), got {confidence}")
    return float(ndtri(1.0 - (1.0 - confidence) / 2.0))


def wilson_interval(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """(lower, upper) of the Wilson score interval, as proportions in [0, 1]."""
    _check_counts(successes, trials)
    z = _z(confidence)
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2.0 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def wilson_half_width(successes: int, trials: int, confidence: float = 0.95) -> float:
    """Half the width of the Wilson interval, as a proportion (79/100 -> 0.0791)."""
    lo, hi = wilson_interval(successes, trials, confidence)
    return (hi - lo) / 2.0


def fisher_p(successes_a: int, trials_a: int, successes_b: int, trials_b: int) -> float:
    """Two-sided Fisher exact p-value for 'a and b share one success rate'.

    The 2x2 table is [[k_a, n_a - k_a], [k_b, n_b - k_b]] (scipy.stats.fisher_exact).
    """
    _check_counts(successes_a, trials_a)
    _check_counts(successes_b, trials_b)
    table = [
        [int(successes_a), int(trials_a - successes_a)],
        [int(successes_b), int(trials_b - successes_b)],
    ]
    return float(fisher_exact(table, alternative="two-sided").pvalue)


def mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


def sample_sd(values: Sequence[float]) -> float | None:
    """Sample standard deviation (ddof = 1); None for fewer than two values."""
    if len(values) < 2:
        return None
    m = sum(values) / len(values)
    return math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))


def median(values: Sequence[float]) -> float | None:
    if not values:
        return None
    s = sorted(values)
    mid = len(s) // 2
    return float(s[mid]) if len(s) % 2 else (s[mid - 1] + s[mid]) / 2.0


def quantile(values: Sequence[float], q: float) -> float | None:
    """Linear-interpolation quantile (numpy's default), q in [0, 1]."""
    if not values:
        return None
    s = sorted(values)
    pos = q * (len(s) - 1)
    lo = math.floor(pos)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (pos - lo)
