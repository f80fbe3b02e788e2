"""Reward reached against trials on the damaged robot: best-so-far curves (pure)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np


def best_so_far(values: np.ndarray) -> np.ndarray:
    """Running maximum, failed (nan) values skipped; nan until the first finite value."""
    v = np.where(np.isfinite(values), values, -np.inf)
    out = np.maximum.accumulate(v) if len(v) else v
    return np.where(np.isfinite(out), out, np.nan)


def evolution_curve(individuals: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(evaluation 1..n, best-so-far r_GP) over the individuals an evolution walked, in the
    order it walked them (elite copies left out: they were not walked again)."""
    walked = np.asarray(individuals["elite"]) == 0
    r = np.asarray(individuals["r_gp"], dtype=float)[walked]
    return np.arange(1, len(r) + 1), best_so_far(r)


def trial_curves(histories: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(trial 1..T, best-so-far per run and trial, shape (runs, T)) of runs' per-trial r_GP;
    a run shorter than T keeps its final best (it stopped: its gait does not change)."""
    if not histories or any(len(h) == 0 for h in histories):
        raise ValueError("trial_curves needs at least one run with at least one trial")
    longest = max(len(h) for h in histories)
    curves = np.full((len(histories), longest), np.nan)
    for i, h in enumerate(histories):
        b = best_so_far(np.asarray(h, dtype=float))
        curves[i, : len(b)] = b
        curves[i, len(b) :] = b[-1]
    return np.arange(1, longest + 1), curves


def column_quantiles(curves: np.ndarray, q: Sequence[float]) -> np.ndarray:
    """Quantiles ``q`` of each column over its finite values, shape (len(q), columns)."""
    out = np.full((len(q), curves.shape[1]), np.nan)
    for j in range(curves.shape[1]):
        col = curves[:, j][np.isfinite(curves[:, j])]
        if len(col):
            out[:, j] = np.quantile(col, q)
    return out
