"""A run's path and gait from its scored window, on plain arrays: the path turned to a common
start, thinned for drawing, the final gait cycle, and the worst, median and best of a set."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from hexagait.model import ITERATIONS_PER_MC, N_LEGS, P, reference_leg

#: Paths are drawn with at most this many points each (keeps SVG and PDF files small).
PATH_POINTS = 300


def forward_path(cols: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The path (columns x, y, yaw) moved to start at the origin and turned so the initial
    heading is +y."""
    x = cols["x"] - cols["x"][0]
    y = cols["y"] - cols["y"][0]
    turn = math.pi / 2 - float(cols["yaw"][0])
    c, s = math.cos(turn), math.sin(turn)
    return c * x - s * y, s * x + c * y


def thinning(n: int, points: int = PATH_POINTS) -> np.ndarray:
    """At most about ``points`` indices of n, evenly spaced, the last one included."""
    step = max(1, math.ceil(n / points))
    return np.unique(np.append(np.arange(0, n, step), n - 1))


def final_cycle(
    cols: Mapping[str, np.ndarray], legs: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """One MC of swing indicators (columns sw0..sw5) from the end of a path, starting where
    the reference leg last lifts off with a whole MC still to come (so φ_ref reads 0, as in
    the thesis).

    Returns (s_sw (n, 6), phase of each row from 0). Falls back to the last MC as it is
    when the reference leg never lifts off in the window.
    """
    s_sw = np.stack([cols[f"sw{leg}"] for leg in range(N_LEGS)], axis=1) > 0.5
    n = len(s_sw)
    span = min(n, ITERATIONS_PER_MC)
    ref = s_sw[:, reference_leg(legs)].astype(int)
    rises = np.flatnonzero(np.diff(ref) > 0) + 1
    rises = rises[rises <= n - span]
    start = int(rises[-1]) if len(rises) else n - span
    return s_sw[start : start + span], np.arange(span) * P / ITERATIONS_PER_MC


def worst_median_best(values: Sequence[float]) -> list[tuple[str, int]]:
    """Indices of the worst, median and best finite values (median: the lower middle when
    their number is even; ties keep the given order); [] when none is finite."""
    finite = [i for i, v in enumerate(values) if math.isfinite(v)]
    ok = sorted(finite, key=lambda i: values[i])
    if not ok:
        return []
    return [("worst", ok[0]), ("median", ok[(len(ok) - 1) // 2]), ("best", ok[-1])]
