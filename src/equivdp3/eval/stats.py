"""The aggregate of an evaluation: success rate with its 95% Wilson interval, subgoal
rates, planner latency median and p95, episode length, stalls and clipping.

Wilson score interval for k successes in n episodes at z = 1.96:
``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with p = k / n
(computed by scipy's ``binomtest(k, n).proportion_ci(method="wilson")``).
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np
from scipy.stats import binomtest

from equivdp3.records import EpisodeRecord


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


def aggregate(records: list[EpisodeRecord]) -> dict[str, Any]:
    n = len(records)
    k = sum(bool(r.success) for r in records)
    lo, hi = wilson_interval(k, n)
    names = sorted({name for r in records for name in r.subgoals})
    subgoal_rates = {
        name: (sum(r.subgoals.get(name) is not None for r in records) / n if n else 0.0)
        for name in names
    }
    latencies = np.asarray([x for r in records for x in r.chunk_latency_ms], dtype=float)
    lengths = np.asarray([r.length for r in records], dtype=float)
    return {
        "n_episodes": n,
        "n_success": k,
        "success_rate": k / n if n else 0.0,
        "pc_success": 100.0 * k / n if n else 0.0,
        "success_ci95": [lo, hi],
        "subgoal_rates": subgoal_rates,
        "latency_ms": {
            "n_chunks": int(latencies.size),
            "median": float(np.median(latencies)) if latencies.size else None,
            "p95": float(np.percentile(latencies, 95)) if latencies.size else None,
        },
        "avg_length": float(lengths.mean()) if n else None,
        "stalls": int(sum(r.stalls for r in records)),
        "clipped": int(sum(r.clipped for r in records)),
        "failure_reasons": dict(
            Counter(r.failure_reason or "unknown" for r in records if not r.success)
        ),
    }
