"""Evidence you can weigh: bootstrap intervals, effect sizes, rank tests and their verdicts.

Per method and scenario, the median and the interquartile mean (IQM, the mean of the middle
50 %: Agarwal et al., *Deep RL at the Edge of the Statistical Precipice*, NeurIPS 2021) with
95 % bootstrap intervals; per pair of methods the Vargha-Delaney effect size
A12 = P(X > Y) + ½ P(X = Y) (the probability of improvement) with its interval, the two-sided
Mann-Whitney U p-value and, over every pair of one study, the Holm-Bonferroni adjusted p
(Arcuri & Briand 2011/2014 recommend this trio for randomised search algorithms).

The bootstraps are ``scipy.stats.bootstrap``'s percentile intervals (docs/deviations.md: why
percentile and not BCa), each drawn from an explicit ``numpy.random.Generator``; ``seeded``
derives one from a stable label so that the reports stay byte-identical on re-runs.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

#: Resamples of every bootstrap (scipy's default).
RESAMPLES = 9999
#: The intervals' confidence level and the tests' level.
CONFIDENCE = 0.95
ALPHA = 0.05


def _scipy_stats() -> ModuleType:
    """``scipy.stats``, imported on first use: it costs one to three seconds, which every
    command that imports the analysis layer would otherwise pay at start-up, before it can
    even refuse a locked output directory."""
    from scipy import stats

    return stats


Verdict = Literal["holds", "reversed", "not settled"]
VERDICTS: tuple[Verdict, ...] = ("holds", "reversed", "not settled")


@dataclass(frozen=True)
class Interval:
    """A point estimate and its 95 % interval [low, high] (nan: no data)."""

    point: float
    low: float
    high: float

    def __str__(self) -> str:
        return f"{self.point:.2f} [{self.low:.2f}, {self.high:.2f}]"


@dataclass(frozen=True)
class Comparison:
    """Two samples compared: A12 = P(X > Y) + ½ P(X = Y) with its interval, and the two-sided
    Mann-Whitney U p-value."""

    a12: Interval
    p: float


NAN_INTERVAL = Interval(math.nan, math.nan, math.nan)


def seeded(label: str) -> np.random.Generator:
    """A generator seeded by a stable label (CRC-32 of its UTF-8 bytes): the same label gives
    the same draws in every process and on every run."""
    return np.random.default_rng(zlib.crc32(label.encode()))


def _finite(x: ArrayLike) -> np.ndarray:
    v = np.asarray(x, dtype=float).ravel()
    return v[np.isfinite(v)]


def _bootstrap(
    samples: tuple[np.ndarray, ...],
    statistic: Callable[..., np.ndarray],
    rng: np.random.Generator,
) -> tuple[float, float]:
    """scipy's percentile bootstrap interval of a vectorised statistic (``axis`` keyword)."""
    res = _scipy_stats().bootstrap(
        samples,
        statistic,
        n_resamples=RESAMPLES,
        confidence_level=CONFIDENCE,
        method="percentile",
        vectorized=True,
        paired=False,
        batch=1000,  # bounds the memory of A12's pairwise comparisons
        random_state=rng,
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _one_sample_ci(
    x: ArrayLike, rng: np.random.Generator, statistic: Callable[..., np.ndarray]
) -> Interval:
    v = _finite(x)
    if len(v) == 0:
        return NAN_INTERVAL
    point = float(statistic(v, axis=-1))
    if len(v) == 1:  # scipy needs two observations; one has no spread to resample
        return Interval(point, point, point)
    low, high = _bootstrap((v,), statistic, rng)
    return Interval(point, low, high)


def _iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.asarray(_scipy_stats().trim_mean(x, 0.25, axis=axis))


def median_ci(x: ArrayLike, rng: np.random.Generator) -> Interval:
    """The median of the finite values with its 95 % percentile-bootstrap interval."""
    return _one_sample_ci(x, rng, np.median)


def iqm_ci(x: ArrayLike, rng: np.random.Generator) -> Interval:
    """The interquartile mean (``scipy.stats.trim_mean(x, 0.25)``, rliable's IQM) of the finite
    values with its 95 % percentile-bootstrap interval."""
    return _one_sample_ci(x, rng, _iqm)


def _a12(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    """A12 along the last axis (the bootstrap's batches lead)."""
    x = np.moveaxis(np.asarray(x, float), axis, -1)
    y = np.moveaxis(np.asarray(y, float), axis, -1)
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return np.asarray(gt + 0.5 * eq)


def a12(x: ArrayLike, y: ArrayLike) -> float:
    """Vargha-Delaney A12 = P(X > Y) + ½ P(X = Y) over all pairs of finite values (nan when
    either sample is empty): 0.5 no effect, 1 every x above every y."""
    vx, vy = _finite(x), _finite(y)
    if len(vx) == 0 or len(vy) == 0:
        return math.nan
    return float(_a12(vx, vy))


def mann_whitney_p(x: ArrayLike, y: ArrayLike) -> float:
    """Two-sided Mann-Whitney U p-value (scipy's ``method='auto'``); 1 when every value of
    both samples is the same (no ranks to compare), nan when either sample is empty."""
    vx, vy = _finite(x), _finite(y)
    if len(vx) == 0 or len(vy) == 0:
        return math.nan
    if np.all(np.concatenate([vx, vy]) == vx[0]):
        return 1.0
    return float(_scipy_stats().mannwhitneyu(vx, vy, alternative="two-sided").pvalue)


def compare(x: ArrayLike, y: ArrayLike, rng: np.random.Generator) -> Comparison:
    """A12 of x over y with its 95 % bootstrap interval (each sample resampled on its own),
    and the two-sided Mann-Whitney U p-value."""
    vx, vy = _finite(x), _finite(y)
    if len(vx) == 0 or len(vy) == 0:
        return Comparison(NAN_INTERVAL, math.nan)
    point = a12(vx, vy)
    if len(vx) == 1 and len(vy) == 1:
        interval = Interval(point, point, point)
    elif len(vx) == 1 or len(vy) == 1:  # scipy needs two observations in each sample
        one, many = (vx, vy) if len(vx) == 1 else (vy, vx)
        flip = len(vx) != 1

        def statistic(m: np.ndarray, axis: int = -1) -> np.ndarray:
            value = _a12(np.broadcast_to(one, m.shape[:-1] + (1,)), m)
            return 1.0 - value if flip else value

        low, high = _bootstrap((many,), statistic, rng)
        interval = Interval(point, low, high)
    else:
        low, high = _bootstrap((vx, vy), _a12, rng)
        interval = Interval(point, low, high)
    return Comparison(interval, mann_whitney_p(vx, vy))


def std_ratio_ci(x: ArrayLike, y: ArrayLike, rng: np.random.Generator) -> Interval:
    """std(x) / std(y) (population std, ddof = 0, as Table 1) with its 95 % bootstrap
    interval; inf where only y's resample has no spread, 1 where neither has (equal: both
    zero), so that small samples still get an interval."""
    vx, vy = _finite(x), _finite(y)
    if len(vx) < 2 or len(vy) < 2:
        return NAN_INTERVAL

    def ratio(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
        sa, sb = np.std(a, axis=axis), np.std(b, axis=axis)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(np.where((sa == 0) & (sb == 0), 1.0, sa / sb))

    point = float(ratio(vx, vy))
    low, high = _bootstrap((vx, vy), ratio, rng)
    return Interval(point, low, high)


def holm(p_values: Sequence[float] | ArrayLike) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values, in the input's order: the k-th smallest of m is
    multiplied by m - k + 1, made monotone (never below a smaller one's) and capped at 1.
    nan (a comparison not made) stays nan and does not count in m."""
    p = np.asarray(p_values, dtype=float).ravel()
    out = np.full(p.shape, np.nan)
    tested = np.flatnonzero(np.isfinite(p))
    m = len(tested)
    if m == 0:
        return out
    order = tested[np.argsort(p[tested], kind="stable")]
    scaled = (m - np.arange(m)) * p[order]
    out[order] = np.minimum(np.maximum.accumulate(scaled), 1.0)
    return out


def verdict(a12: float | Interval, p_adjusted: float, alpha: float = ALPHA) -> Verdict:
    """'holds' (x above y) or 'reversed' (y above x) when the adjusted p is below ``alpha``,
    else 'not settled' (also when nothing was tested)."""
    effect = a12.point if isinstance(a12, Interval) else float(a12)
    if not (math.isfinite(p_adjusted) and p_adjusted < alpha and math.isfinite(effect)):
        return "not settled"
    if effect > 0.5:
        return "holds"
    if effect < 0.5:
        return "reversed"
    return "not settled"


def interval_verdict(interval: Interval, bound: float, below: bool = True) -> Verdict:
    """A claim 'the statistic is at most ``bound``' (``below``; else 'above') judged by its
    95 % interval: 'holds' when the whole interval is on the claimed side, 'reversed' when it
    is wholly on the other, else 'not settled'."""
    if not (math.isfinite(interval.low) and not math.isnan(interval.high)):
        return "not settled"
    inside = interval.high <= bound if below else interval.low > bound
    outside = interval.low > bound if below else interval.high <= bound
    return "holds" if inside else ("reversed" if outside else "not settled")


# -- how many runs would settle it ----------------------------------------------------------
#: The runs per method tried by ``runs_to_settle``, in order.
RUN_COUNTS = (10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200, 300, 500, 1000)
#: Simulated studies per run count.
SIMULATIONS = 2000


def power(
    x: ArrayLike,
    y: ArrayLike,
    runs: int,
    rng: np.random.Generator,
    factor: float = 1.0,
    alpha: float = ALPHA,
    simulations: int = SIMULATIONS,
) -> float:
    """The chance that ``runs`` new runs per method settle the comparison in the direction
    the samples show: x and y resampled (with replacement, ``runs`` each) ``simulations``
    times, each a two-sided Mann-Whitney U test whose p, multiplied by ``factor`` (Holm's
    factor for this comparison; 1: none), must be below ``alpha``."""
    vx, vy = _finite(x), _finite(y)
    if len(vx) == 0 or len(vy) == 0 or runs < 1:
        return math.nan
    direction = np.sign(a12(vx, vy) - 0.5)
    if direction == 0:
        return 0.0
    xs = rng.choice(vx, size=(simulations, runs))
    ys = rng.choice(vy, size=(simulations, runs))
    with np.errstate(divide="ignore", invalid="ignore"):
        res = _scipy_stats().mannwhitneyu(
            xs, ys, axis=1, alternative="two-sided", method="asymptotic"
        )
    p = np.nan_to_num(np.asarray(res.pvalue, float), nan=1.0)  # all tied: nothing to rank
    side = np.sign(np.asarray(res.statistic, float) / (runs * runs) - 0.5) == direction
    return float(np.mean((p * factor < alpha) & side))


def runs_to_settle(
    x: ArrayLike,
    y: ArrayLike,
    rng: np.random.Generator,
    factor: float = 1.0,
    target: float = 0.8,
    alpha: float = ALPHA,
    counts: Sequence[int] = RUN_COUNTS,
) -> tuple[int | None, float]:
    """The fewest runs per method (of ``counts``) whose ``power`` reaches ``target``, and that
    power; (None, the power at the largest count) when none does."""
    reached = math.nan
    for n in counts:
        reached = power(x, y, n, rng, factor, alpha)
        if reached >= target:
            return n, reached
    return None, reached


# -- rank agreement of two fidelities ---------------------------------------------------------
def _ranked(x: np.ndarray) -> np.ndarray:
    """Values for ranking: a failed episode (nan) ranks below every finite one (a search
    keeps none of them), failures tied."""
    v = np.asarray(x, dtype=float)
    return np.where(np.isfinite(v), v, -np.inf)


def _spearman(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
    """Spearman's rho along ``axis`` (the bootstrap's batches lead): Pearson's r of the
    ranks, ties at their mean rank (``scipy.stats.rankdata``)."""
    stats = _scipy_stats()
    rx = stats.rankdata(x, axis=axis)
    ry = stats.rankdata(y, axis=axis)
    rx = rx - rx.mean(axis=axis, keepdims=True)
    ry = ry - ry.mean(axis=axis, keepdims=True)
    den = np.sqrt((rx**2).sum(axis=axis) * (ry**2).sum(axis=axis))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.asarray((rx * ry).sum(axis=axis) / den)


def spearman_ci(x: ArrayLike, y: ArrayLike, rng: np.random.Generator) -> Interval:
    """Spearman's rho of paired values (``scipy.stats.spearmanr``'s; nan, a failed episode,
    ranks last) with its 95 % percentile-bootstrap interval over the pairs."""
    a, b = _ranked(np.ravel(x)), _ranked(np.ravel(y))
    if len(a) != len(b):
        raise ValueError(f"spearman_ci: {len(a)} values against {len(b)}")
    if len(a) < 3:
        return NAN_INTERVAL
    point = float(_scipy_stats().spearmanr(a, b).statistic)
    res = _scipy_stats().bootstrap(
        (a, b),
        _spearman,
        n_resamples=RESAMPLES,
        confidence_level=CONFIDENCE,
        method="percentile",
        vectorized=True,
        paired=True,
        batch=1000,
        random_state=rng,
    )
    return Interval(point, float(res.confidence_interval.low), float(res.confidence_interval.high))


def top_overlap(x: ArrayLike, y: ArrayLike, fraction: float = 0.1) -> float:
    """The share of ``y``'s best ``fraction`` (at least one) that ``x``'s best ``fraction``
    holds too; nan ranks last, ties to the earlier item."""
    a, b = _ranked(np.ravel(x)), _ranked(np.ravel(y))
    k = max(1, math.ceil(fraction * len(a) - 1e-9))
    top_a = set(np.argsort(-a, kind="stable")[:k].tolist())
    top_b = set(np.argsort(-b, kind="stable")[:k].tolist())
    return len(top_a & top_b) / k
