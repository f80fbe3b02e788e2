"""Statistics of runs' rewards: Table 1's summary, Pearson's r (Fig. 10), the normal fits
(Fig. 8) and an evolution's progress per generation (Figs. 20-21)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike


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


def correlation(a: ArrayLike, b: ArrayLike) -> float:
    """Pearson's correlation coefficient of the finite pairs; nan when undefined."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) < 3 or np.std(x) == 0 or np.std(y) == 0:
        return math.nan
    return float(np.corrcoef(x, y)[0, 1])


def normal_pdf(x: ArrayLike, mean: float, std: float) -> np.ndarray:
    """Density of N(mean, std^2) (the fit of Fig. 8; std = population std of the runs)."""
    if std <= 0:
        return np.zeros_like(np.asarray(x, float))
    z = (np.asarray(x, float) - mean) / std
    return np.exp(-0.5 * z * z) / (std * math.sqrt(2 * math.pi))


def generation_stats(ind: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per generation of an evolution's individuals (columns generation, r_gp): generation,
    max, mean, min of the finite r_GP (failed individuals left out)."""
    gen = ind["generation"].astype(int)
    out: dict[str, list[float]] = {"generation": [], "max": [], "mean": [], "min": []}
    for g in np.unique(gen):
        r = ind["r_gp"][gen == g]
        r = r[np.isfinite(r)]
        if len(r) == 0:
            continue
        out["generation"].append(g)
        out["max"].append(r.max())
        out["mean"].append(r.mean())
        out["min"].append(r.min())
    return {k: np.asarray(v) for k, v in out.items()}
