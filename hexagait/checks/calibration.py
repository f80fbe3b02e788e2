"""Calibration of the reward's scale normalisers beta from the reference gaits.

The thesis sets beta so that every term is "of a similar scale" on its model. We derive them
the same way on ours: walk tripod, ripple and wave on the intact robot, take each term's mean
magnitude m_j over the three gaits, and choose the power of ten that brings m_j into
(0.1, 1]: beta_j = 10^-ceil(log10 m_j). Rounding to the *nearest* power instead lets the
penalties outweigh the forward term for ripple and wave (docs/deviations.md), which the thesis
rules out: all three reference gaits must score r_GP > 0.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from hexagait.methods import score_rhythm
from hexagait.model import NO_DAMAGE, REFERENCE_GAITS
from hexagait.sim import ALPHA, TERM_NAMES, RewardWeights, Setup, r_gp


def beta_for(mean_magnitude: float) -> float:
    """The power of ten that maps ``mean_magnitude`` into (0.1, 1]."""
    if not (mean_magnitude > 0 and math.isfinite(mean_magnitude)):
        raise ValueError(f"cannot normalise a term of mean magnitude {mean_magnitude}")
    return 10.0 ** -math.ceil(math.log10(mean_magnitude))


def calibrate(setup: Setup | None = None) -> dict[str, Any]:
    """Measure the reference gaits and derive beta; also report their r_GP with it."""
    setup = setup or Setup()
    runs = {name: score_rhythm(g, NO_DAMAGE, 5, setup) for name, g in REFERENCE_GAITS.items()}
    for name, run in runs.items():
        if run.status != "ok":
            raise RuntimeError(f"calibration walk with the {name} gait failed: {run.status}")
    means = {name: np.abs(run.terms).mean(axis=0) for name, run in runs.items()}
    overall = np.mean(list(means.values()), axis=0)
    beta = tuple(beta_for(float(m)) for m in overall)
    weights = RewardWeights(alpha=ALPHA, beta=beta, name="calibrated")
    scored = {}
    for name, run in runs.items():
        scored[name] = r_gp(replace(run, weights=weights).reward)
    return {
        "alpha": list(ALPHA),
        "beta": list(beta),
        "rule": "beta_j = 10^-ceil(log10 mean|r_j|) over intact tripod, ripple, wave (5 MCs)",
        "mean_abs_terms": {
            name: dict(zip(TERM_NAMES, map(float, m), strict=True)) for name, m in means.items()
        },
        "mean_abs_overall": dict(zip(TERM_NAMES, map(float, overall), strict=True)),
        "r_gp": scored,
    }
