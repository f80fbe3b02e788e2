"""Summary statistics of a set of runs' rewards (Table 1)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def statistics(values: Iterable[float | None]) -> dict[str, float | None]:
    """min, max, median, mean and the population std (ddof = 0, as Table 1) of the values
    that are not None or nan, and their count ``n``."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return {"min": None, "max": None, "median": None, "mean": None, "std": None, "n": 0}
    return {
        "min": float(v.min()),
        "max": float(v.max()),
        "median": float(np.median(v)),
        "mean": float(v.mean()),
        "std": float(v.std()),
        "n": int(len(v)),
    }
