"""Intelligent Trial and Error's adaptation step, M-BOA (Cully, Clune, Tarapore & Mouret,
Nature 521:503, 2015), on the damaged robot.

A Gaussian process over the behaviour descriptors (the six duty factors) whose prior mean is
the map's performance: with no observation the posterior mean is the map. Each trial walks the
map's elite with the highest upper confidence bound mu + kappa sigma on the damaged robot
for one 5-MC episode, and the observed r_GP updates the GP, which moves the predictions of
every elite with a similar behaviour. The search stops when the best trial reaches
``stop_fraction`` of the best predicted performance (the maximum of the posterior mean over
the map), or after ``max_trials`` trials.

This module is the pure ask/tell optimiser (as ``methods.evolution.optimiser``): everything
is immutable: ``initial_state`` -> ``ask`` -> ``tell`` -> ... until ``stop_reason``; ``tell``
returns ``(state, metrics)`` (evosax style: the trial's metrics, the stop test's values among
them). ``methods.ite.mboa_run.run_ite`` is the loop over the damaged robot (or any
evaluator), ``methods.ite.trial_file`` its files (trials.csv, ite.json).

Performance is normalised by the map's best r_GP (so that Cully's kappa = 0.05 and the
kernel's unit variance keep their meaning); a failed trial is observed as 0. The posterior
is computed in closed form with NumPy (docs/ite.md: measured against scikit-learn's
``GaussianProcessRegressor`` with the same fixed kernel, to which a test holds it equal).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param

#: IteParams.length_scale's choices: rho relative to the map's spread, or absolute
LENGTH_SCALES = ("map", "cube")


@dataclass(frozen=True)
class IteParams:
    """M-BOA's parameters; defaults from Cully et al. 2015 (Methods) unless noted."""

    kappa: float = param(0.05, "UCB exploration weight (on normalised r_GP).", low=0)
    rho: float = param(
        0.4,
        "Matern 5/2 length-scale in descriptor space (with length_scale map: in units of "
        "the map's spread).",
        low=0,
        low_open=True,
    )
    #: ours (docs/deviations.md): Cully's rho = 0.4 was set for maps that span the unit cube
    length_scale: str = param(
        "map",
        "How rho is read: 'map' scales it by the map's spread (the elites' RMS pairwise "
        "descriptor distance over the unit cube's), 'cube' takes it as it is.",
        choices=LENGTH_SCALES,
    )
    variance: float = param(1.0, "Kernel variance k(x, x).", low=0, low_open=True)
    #: limbo's default, as Cully's code
    noise: float = param(0.001, "GP observation noise variance.", low=0)
    stop_fraction: float = param(
        0.9, "Stop when the best trial reaches this fraction of the best prediction.", low=0
    )
    #: ours: Cully et al. stop on the criterion alone
    max_trials: int = param(20, "Trial cap: the most trials on the damaged robot.", low=1)

    def __post_init__(self) -> None:
        check_ranges(self)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def matern52(a: np.ndarray, b: np.ndarray, rho: float, variance: float = 1.0) -> np.ndarray:
    """Matern 5/2 kernel between the rows of ``a`` (n, d) and ``b`` (m, d)."""
    d2 = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    r = np.sqrt(np.maximum(d2, 0.0)) * (math.sqrt(5.0) / rho)
    return variance * (1.0 + r + r * r / 3.0) * np.exp(-r)


@dataclass(frozen=True)
class IteState:
    """The map (descriptors, prior mean), the trials so far and the tie-break generator."""

    params: IteParams
    descriptors: np.ndarray = field(repr=False)  # (N, 6)
    #: the kernel's length-scale in descriptor units (``kernel_length``; fixed at the start)
    length: float
    prior: np.ndarray = field(repr=False)  # (N,) normalised prior mean
    tried: tuple[int, ...] = ()
    observed: tuple[float, ...] = ()  # normalised performance of each trial
    rng_state: Mapping[str, Any] = field(default_factory=dict, repr=False)
    #: observations at behaviours outside the map (``observe``: the hybrid's rule gait):
    #: their descriptors, the prior mean there and the normalised performance observed
    off_map: tuple[tuple[float, ...], ...] = ()
    off_map_prior: tuple[float, ...] = ()
    off_map_observed: tuple[float, ...] = ()
    off_map_trials: int = 0  # how many of them were trials on the damaged robot
    #: whether each counts in the stop test (False: it guides the GP, the trials must stop it)
    off_map_stops: tuple[bool, ...] = ()

    @property
    def trials(self) -> int:
        return len(self.tried) + self.off_map_trials

    @property
    def all_observed(self) -> tuple[float, ...]:
        """Every observation's normalised performance, the map's elites' and the others'."""
        return self.observed + self.off_map_observed


def initial_state(
    descriptors: np.ndarray, prior: np.ndarray, params: IteParams | None = None, seed: int = 0
) -> IteState:
    descriptors = np.asarray(descriptors, dtype=float)
    prior = np.asarray(prior, dtype=float)
    if descriptors.ndim != 2 or len(descriptors) != len(prior) or not len(prior):
        raise ValueError("the map needs one descriptor row per prior value, and at least one")
    rng_state = np.random.default_rng(np.random.SeedSequence(seed)).bit_generator.state
    params = params or IteParams()
    length = kernel_length(descriptors, params)
    return IteState(params, descriptors, length, prior, rng_state=rng_state)


def descriptor_spread(descriptors: np.ndarray) -> float:
    """The root-mean-square distance between two elites drawn independently from the map,
    sqrt(2 sum_i Var(d_i)), over that of two points uniform in the unit cube, sqrt(dim/6):
    1 for a map that spreads like the cube Cully's rho was set for, less for one packed into
    a part of it."""
    d = np.asarray(descriptors, dtype=float)
    return float(math.sqrt(2.0 * d.var(axis=0).sum()) / math.sqrt(d.shape[1] / 6.0))


def kernel_length(descriptors: np.ndarray, params: IteParams) -> float:
    """The Matern kernel's length-scale over ``descriptors``: ``rho`` times the map's spread
    (``length_scale`` 'map') or ``rho`` itself ('cube', and a map with no spread: one elite,
    or elites that all share a descriptor)."""
    spread = descriptor_spread(descriptors)
    if params.length_scale == "cube" or not spread > 0:
        return params.rho
    return params.rho * spread


def posterior(state: IteState) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and standard deviation at every elite (normalised units)."""
    p = state.params
    if not state.all_observed:
        return state.prior.copy(), np.full(len(state.prior), math.sqrt(p.variance))
    idx = np.array(state.tried, dtype=int)
    x = np.vstack([state.descriptors[idx], np.reshape(state.off_map, (-1, x_dim(state)))])
    resid = np.concatenate(
        [
            np.array(state.observed) - state.prior[idx],
            np.array(state.off_map_observed) - np.array(state.off_map_prior),
        ]
    )
    kxx = matern52(x, x, state.length, p.variance) + p.noise * np.eye(len(x))
    chol = np.linalg.cholesky(kxx)
    ks = matern52(state.descriptors, x, state.length, p.variance)  # (N, t)
    alpha = np.linalg.solve(chol.T, np.linalg.solve(chol, resid))
    mu = state.prior + ks @ alpha
    v = np.linalg.solve(chol, ks.T)  # (t, N)
    var = np.maximum(p.variance - (v * v).sum(0), 0.0)
    return mu, np.sqrt(var)


def x_dim(state: IteState) -> int:
    """The behaviour descriptor's length (six duty factors)."""
    return int(state.descriptors.shape[1])


def prior_at(state: IteState, descriptor: Sequence[float]) -> float:
    """The map's prior mean at a behaviour outside the map: the value of its nearest elite
    in descriptor space (the map as a nearest-neighbour function; docs/deviations.md)."""
    d = np.asarray(descriptor, dtype=float)
    if d.shape != (x_dim(state),):
        raise ValueError(f"a descriptor has {x_dim(state)} numbers, got {d.shape}")
    return float(state.prior[int(np.argmin(((state.descriptors - d) ** 2).sum(1)))])


def predict_at(state: IteState, descriptor: Sequence[float]) -> tuple[float, float]:
    """Posterior mean and standard deviation at a behaviour outside the map (normalised)."""
    extra = _replace(
        state,
        descriptors=np.vstack([state.descriptors, np.asarray(descriptor, dtype=float)]),
        prior=np.append(state.prior, prior_at(state, descriptor)),
    )
    mu, sigma = posterior(extra)
    return float(mu[-1]), float(sigma[-1])


def ask(state: IteState) -> tuple[int, IteState]:
    """The untried elite with the highest UCB (exact ties broken by the seeded generator).

    Untried: the simulation is deterministic, so walking an elite again tells nothing new."""
    mu, sigma = posterior(state)
    ucb = mu + state.params.kappa * sigma
    ucb[list(state.tried)] = -np.inf
    if not np.isfinite(ucb).any():
        raise ValueError("every elite of the map has been tried")
    best = np.flatnonzero(ucb == ucb.max())
    if len(best) == 1:
        return int(best[0]), state
    rng = np.random.default_rng()
    rng.bit_generator.state = state.rng_state
    pick = int(rng.choice(best))
    return pick, _replace(state, rng_state=rng.bit_generator.state)


@dataclass(frozen=True)
class TrialMetrics:
    """What one trial told M-BOA, in normalised performance (``tell``'s second result)."""

    trial: int  # trials so far, this one included
    index: int  # the elite walked
    observed: float  # its performance
    best_observed: float  # the best performance so far
    max_predicted: float  # the maximum of the posterior mean over the map after it
    target: float  # stop_fraction x max_predicted: the stop test's threshold
    stop: str | None  # stop_reason of the new state


def tell(state: IteState, index: int, value: float) -> tuple[IteState, TrialMetrics]:
    """The state after observing normalised performance ``value`` at elite ``index``, and
    the trial's metrics."""
    if not math.isfinite(value):
        raise ValueError(f"an observation must be finite, got {value}")
    new = _replace(
        state, tried=(*state.tried, int(index)), observed=(*state.observed, float(value))
    )
    return new, _metrics(new, int(index), float(value))


def observe(
    state: IteState,
    descriptor: Sequence[float],
    value: float,
    trial: bool = False,
    stops: bool = True,
) -> tuple[IteState, TrialMetrics]:
    """The state after observing normalised performance ``value`` at a behaviour outside the
    map (the hybrid's rule gait), and the metrics (``index`` -1). Its prior mean there is
    ``prior_at``; ``trial``: it was walked as a trial on the damaged robot (it counts), else
    it was measured while the robot walked it anyway (it does not). ``stops`` False: it is
    left out of the stop test (only the trials can end the search)."""
    if not math.isfinite(value):
        raise ValueError(f"an observation must be finite, got {value}")
    d = tuple(float(v) for v in descriptor)
    new = _replace(
        state,
        off_map=(*state.off_map, d),
        off_map_prior=(*state.off_map_prior, prior_at(state, d)),
        off_map_observed=(*state.off_map_observed, float(value)),
        off_map_trials=state.off_map_trials + int(trial),
        off_map_stops=(*state.off_map_stops, bool(stops)),
    )
    return new, _metrics(new, -1, float(value))


def _metrics(new: IteState, index: int, value: float) -> TrialMetrics:
    predicted = best_predicted(new)
    return TrialMetrics(
        trial=new.trials,
        index=index,
        observed=value,
        best_observed=max(new.all_observed),
        max_predicted=predicted,
        target=new.params.stop_fraction * predicted,
        stop=_stop_reason(new, predicted),
    )


def best_predicted(state: IteState) -> float:
    """The maximum of the posterior mean over the map (normalised)."""
    return float(posterior(state)[0].max())


def posterior_shift(state: IteState) -> float:
    """How far the trials moved the GP from the map: the mean over the map's elites of
    |posterior mean - prior mean|, in units of the map's best r_GP (the normalisation of
    ``run_ite``). 0 before any trial; a map whose predictions the damaged robot confirms
    stays near 0, so across an engine gap it measures the gap as M-BOA sees it."""
    return float(np.mean(np.abs(posterior(state)[0] - state.prior)))


def stop_reason(state: IteState) -> str | None:
    """'target' when the best trial reaches stop_fraction x the best prediction, 'cap' at
    max_trials, 'exhausted' when every elite was tried, else None."""
    return _stop_reason(state, best_predicted(state) if state.all_observed else math.nan)


def _stop_reason(state: IteState, predicted: float) -> str | None:
    """``stop_reason`` with the best prediction ``predicted`` already computed."""
    stopping = zip(state.off_map_observed, state.off_map_stops, strict=True)
    seen = state.observed + tuple(v for v, stops in stopping if stops)
    if seen and max(seen) >= state.params.stop_fraction * predicted:
        return "target"
    if state.trials >= state.params.max_trials:
        return "cap"
    if len(state.tried) >= len(state.prior):
        return "exhausted"
    return None


def _replace(state: IteState, **changes: Any) -> IteState:
    from dataclasses import replace

    return replace(state, **changes)
