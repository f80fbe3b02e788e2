"""The evolution-algorithm upper bound (thesis 5.3, Algs. 1-2) as an ask/tell optimiser.

The search space is the swing starts of the free functional legs (eq. 30): leg 3 (hind
right) is fixed at phase 0 to remove the phase-shift symmetry, or its mirror leg 2 when leg 3
is the amputated one; the swing duration is fixed at P/3. Everything here is pure:

    state = initial_state(config, amputated, seed)
    while not state.done:
        cands = ask(state)                       # state in -> candidates out
        rewards = evaluate(cands.to_evaluate)    # anything: a loop, a process pool, a cluster
        state, metrics = tell(state, cands, rewards)  # rewards in -> next state out

Every random number is drawn from a ``numpy.random.Generator`` rebuilt from the bit-generator
state held in the state object, and the state after the draws travels with the candidates,
so a checkpoint of the state (``state_to_json``) resumes the run exactly.

Failed runs (the robot tipped over or the simulation blew up, r_GP is None) have no fitness:
they are never drawn as parents and rank below every scored individual, so they become elites
only when a generation has fewer scored individuals than elite places (docs/deviations.md).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.model import N_LEGS, SWING_MAX, SWING_MIN, GaitRhythm, P, free_legs, reference_leg


def _exact(x: float) -> Fraction:
    """The decimal a user wrote (1.3, 0.15) as an exact fraction: floor/ceil of n/1.3 and
    0.15 n must not depend on binary rounding (0.15 * 20 is 3.0000000000000004 in floats)."""
    return Fraction(repr(float(x)))


@dataclass(frozen=True)
class EvolutionConfig:
    """Parameters of Algs. 1-2; the defaults are the thesis's (5.3.2)."""

    generations: int = param(50, "Generations (g_count).", low=1)
    population: int = param(200, "Size of generation 1 (n).", low=1)
    min_population: int = param(20, "Smallest generation (n_min).", low=1)
    shrink: float = param(1.3, "n_i = floor(max(n_{i-1} / this, n_min)) (Alg. 1).", low=1)
    elite_fraction: float = param(0.15, "b: ceil(b n) elites (Alg. 2).", low=0, high=1)
    alpha: float = param(1.0 / 16.0, "Crossover range enlargement (Alg. 2).", low=0)
    # epsilon > 0 keeps every scored individual's parent probability positive
    epsilon: float = param(
        1.0 / 16.0, "Parent-probability offset and minimal spread (Alg. 2).", low=0, low_open=True
    )
    sigma: float = param(8.8, "Mutation std = this / generation (Alg. 1).", low=0)
    swing: float = param(
        P / 3.0, "Fixed swing duration, in [P/6, P/2] (5.3.1).", default_text="P/3 = 2.0944"
    )

    def __post_init__(self) -> None:
        def need(ok: bool, message: str) -> None:
            if not ok:
                raise ValueError(message)

        check_ranges(self)
        need(
            self.min_population <= self.population,
            f"min_population: must be in [1, `population` = {self.population}], "
            f"got {self.min_population}",
        )
        need(
            SWING_MIN - 1e-9 <= self.swing <= SWING_MAX + 1e-9,
            f"swing: must be in [P/6, P/2] = [{SWING_MIN:.4f}, {SWING_MAX:.4f}], got {self.swing}",
        )
        sizes = self.sizes()
        for g in range(1, len(sizes)):
            elites = self.elite_count(sizes[g - 1])
            need(
                elites <= sizes[g],
                f"elite_fraction: {self.elite_fraction} keeps {elites} elites of "
                f"{sizes[g - 1]} but generation {g + 1} has only {sizes[g]} places",
            )

    # -- schedules (pure functions of the configuration) ----------------------------------
    def next_size(self, previous: int) -> int:
        """n_i = floor(max(n_{i-1} / shrink, n_min)) (Alg. 1 line 10), with the ordinary floor:
        the thesis's strict 'l < a' would give 19, not the 20 it reports in its last
        generation (docs/deviations.md)."""
        return max(math.floor(Fraction(previous) / _exact(self.shrink)), self.min_population)

    def sizes(self) -> tuple[int, ...]:
        """Population size of generations 1..g_count."""
        out = [self.population]
        for _ in range(1, self.generations):
            out.append(self.next_size(out[-1]))
        return tuple(out)

    def elite_count(self, previous: int) -> int:
        """m_best = ceil(b n) with n the size of the generation the elites come from
        (Alg. 2 line 1), with the ordinary ceiling (see ``next_size``)."""
        return math.ceil(_exact(self.elite_fraction) * previous)

    def sigma_at(self, generation: int) -> float:
        """sigma_i = 8.8 / i for generation i >= 2 (Alg. 1 line 9)."""
        return self.sigma / generation

    def evaluations(self) -> tuple[int, ...]:
        """Simulations per generation: every individual of the first, the children after."""
        sizes = self.sizes()
        return (sizes[0],) + tuple(
            sizes[g] - self.elite_count(sizes[g - 1]) for g in range(1, len(sizes))
        )

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def wrap(x: np.ndarray) -> np.ndarray:
    """x mod P in [0, P). ``np.mod`` of a tiny negative number rounds up to P itself; such a
    value is the phase 0."""
    y = np.mod(x, P)
    return np.where(y >= P, 0.0, y)


def phases_of(genes: np.ndarray, amputated: Iterable[int]) -> np.ndarray:
    """Six swing starts per individual: genes on the free legs, 0 on the fixed leg and on
    amputated legs (whose value no controller reads). ``genes`` is (k,) or (n, k)."""
    genes = np.asarray(genes, dtype=float)
    out = np.zeros(genes.shape[:-1] + (N_LEGS,))
    out[..., list(free_legs(amputated))] = genes
    return out


def rhythm_of(genes: np.ndarray, amputated: Iterable[int], swing: float) -> GaitRhythm:
    return GaitRhythm(tuple(float(p) for p in phases_of(genes, amputated)), swing, "evolved")


# -- the pieces of Alg. 2 ------------------------------------------------------------------
def ranking(rewards: np.ndarray) -> np.ndarray:
    """Indices from best to worst (get_ith_best): scored individuals by descending r_GP, ties
    to the lower index, then failed ones (NaN) by index."""
    rewards = np.asarray(rewards, dtype=float)
    key = np.where(np.isnan(rewards), np.inf, -rewards)
    return np.argsort(key, kind="stable")


def parent_probabilities(rewards: np.ndarray, epsilon: float) -> np.ndarray:
    """p_i proportional to r_i - min(r) + epsilon (Alg. 2 lines 3-4) over scored individuals;
    a failed one (NaN) gets 0. When every individual failed, all are equally likely."""
    rewards = np.asarray(rewards, dtype=float)
    valid = ~np.isnan(rewards)
    if not valid.any():
        return np.full(len(rewards), 1.0 / len(rewards))
    w = np.where(valid, rewards - np.min(rewards[valid], initial=np.inf) + epsilon, 0.0)
    return w / w.sum()


def crossover_bounds(a: np.ndarray, b: np.ndarray, alpha: float, epsilon: float):
    """[min - alpha d, max + alpha d] with d = max(|a - b|, epsilon), per gene (Alg. 2 l. 10-11).

    The parents' phases are compared on the line [0, P), as in the thesis, not on the circle."""
    d = np.maximum(np.abs(a - b), epsilon)
    return np.minimum(a, b) - alpha * d, np.maximum(a, b) + alpha * d


def generator(rng_state: Mapping[str, Any]) -> np.random.Generator:
    """A Generator positioned at ``rng_state`` (a ``bit_generator.state`` dict)."""
    bit = getattr(np.random, rng_state["bit_generator"])()
    bit.state = copy.deepcopy(rng_state)
    return np.random.Generator(bit)


# -- state and candidates ------------------------------------------------------------------
def _frozen(a: np.ndarray, dtype: Any) -> np.ndarray:
    a = np.array(a, dtype=dtype, copy=True)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class EvolutionState:
    """The optimiser after ``generation`` finished generations (0: none yet)."""

    config: EvolutionConfig
    amputated: tuple[int, ...]
    generation: int
    genes: np.ndarray  # (n, k) the last finished generation; k = number of free legs
    rewards: np.ndarray  # (n,) r_GP; NaN for a failed run
    elite: np.ndarray  # (n,) True where the individual was carried over, not simulated
    rng_state: Mapping[str, Any] = field(repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "amputated", tuple(sorted(int(i) for i in self.amputated)))
        k = len(free_legs(self.amputated))
        object.__setattr__(self, "genes", _frozen(self.genes, float).reshape(-1, k))
        object.__setattr__(self, "rewards", _frozen(self.rewards, float))
        object.__setattr__(self, "elite", _frozen(self.elite, bool))
        object.__setattr__(self, "rng_state", copy.deepcopy(self.rng_state))
        n = len(self.genes)
        if len(self.rewards) != n or len(self.elite) != n:
            raise ValueError("genes, rewards and elite flags differ in length")

    @property
    def done(self) -> bool:
        return self.generation >= self.config.generations

    @property
    def free_legs(self) -> tuple[int, ...]:
        return free_legs(self.amputated)

    @property
    def fixed_leg(self) -> int:
        """The reference leg, whose swing start is held at 0 (5.3.1; ``legs.reference_leg``)."""
        return reference_leg(self.amputated)


@dataclass(frozen=True)
class Candidates:
    """Generation ``generation`` as proposed by ``ask``: children first, then the elites
    (Alg. 2 lines 5-17). Only the children need rewards."""

    generation: int
    genes: np.ndarray  # (m, k)
    elite: np.ndarray  # (m,) bool
    inherited: np.ndarray  # (m,) the elites' rewards (NaN for children)
    parents: np.ndarray  # (m, 2) indices into the previous generation; -1 where none
    source: np.ndarray  # (m,) for an elite its index in the previous generation, else -1
    sigma: float  # the mutation scale used (0 for the first generation)
    rng_state: Mapping[str, Any] = field(repr=False)

    @property
    def pending(self) -> np.ndarray:
        """Indices of the individuals to evaluate."""
        return np.flatnonzero(~self.elite)

    @property
    def to_evaluate(self) -> np.ndarray:
        return self.genes[~self.elite]


def initial_state(config: EvolutionConfig, amputated: Iterable[int], seed: int) -> EvolutionState:
    """Before the first generation: no individuals, the generator seeded from ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    amputated = tuple(amputated)
    k = len(free_legs(amputated))
    return EvolutionState(
        config,
        amputated,
        0,
        np.zeros((0, k)),
        np.zeros(0),
        np.zeros(0, bool),
        np.random.default_rng(int(seed)).bit_generator.state,
    )


def ask(state: EvolutionState) -> Candidates:
    """The next generation's individuals. Pure: the same state gives the same candidates."""
    if state.done:
        raise ValueError(f"the run has finished all {state.config.generations} generations")
    cfg = state.config
    rng = generator(state.rng_state)
    g = state.generation + 1
    k = len(state.free_legs)
    if g == 1:
        # Alg. 1 lines 2-5: uniform over [0, P)^k
        n = cfg.population
        genes = rng.uniform(0.0, P, size=(n, k))
        none = np.full(n, -1)
        return Candidates(
            g,
            genes,
            np.zeros(n, bool),
            np.full(n, np.nan),
            np.full((n, 2), -1),
            none,
            0.0,
            rng.bit_generator.state,
        )
    # Alg. 1 lines 8-12 and Alg. 2
    sigma = cfg.sigma_at(g)
    m = cfg.next_size(len(state.genes))
    m_best = cfg.elite_count(len(state.genes))
    m_hat = m - m_best
    p = parent_probabilities(state.rewards, cfg.epsilon)
    parents = rng.choice(len(state.genes), size=(m_hat, 2), p=p)  # lines 6-7, with replacement
    a, b = state.genes[parents[:, 0]], state.genes[parents[:, 1]]
    lo, hi = crossover_bounds(a, b, cfg.alpha, cfg.epsilon)
    children = rng.uniform(lo, hi)  # line 11
    children = wrap(children + sigma * rng.standard_normal(children.shape))  # line 12
    best = ranking(state.rewards)[:m_best]  # lines 15-17
    return Candidates(
        g,
        np.vstack([children, state.genes[best]]),
        np.concatenate([np.zeros(m_hat, bool), np.ones(m_best, bool)]),
        np.concatenate([np.full(m_hat, np.nan), state.rewards[best]]),
        np.vstack([parents, np.full((m_best, 2), -1)]),
        np.concatenate([np.full(m_hat, -1), best]),
        sigma,
        rng.bit_generator.state,
    )


@dataclass(frozen=True)
class GenerationMetrics:
    """What one generation achieved (as evosax's ``tell`` returns its metrics)."""

    generation: int
    best: float | None  # None: every individual failed
    mean: float | None
    worst: float | None
    failed: int


def tell(
    state: EvolutionState, candidates: Candidates, rewards: Sequence[float | None]
) -> tuple[EvolutionState, GenerationMetrics]:
    """The state after ``candidates`` were scored, and the generation's metrics; ``rewards``
    (None or NaN = failed run) align with ``candidates.pending``. Elites keep their inherited
    reward."""
    if candidates.generation != state.generation + 1:
        raise ValueError(
            f"candidates of generation {candidates.generation} do not follow "
            f"generation {state.generation}"
        )
    pending = candidates.pending
    if len(rewards) != len(pending):
        raise ValueError(f"expected {len(pending)} rewards, got {len(rewards)}")
    merged = np.array(candidates.inherited, dtype=float)
    merged[pending] = [np.nan if r is None else float(r) for r in rewards]
    scored = merged[np.isfinite(merged)]
    metrics = GenerationMetrics(
        candidates.generation,
        float(scored.max()) if len(scored) else None,
        float(scored.mean()) if len(scored) else None,
        float(scored.min()) if len(scored) else None,
        int(len(merged) - len(scored)),
    )
    new_state = EvolutionState(
        state.config,
        state.amputated,
        candidates.generation,
        candidates.genes,
        merged,
        candidates.elite,
        candidates.rng_state,
    )
    return new_state, metrics


# -- checkpoints -----------------------------------------------------------------------------
def _floats(a: np.ndarray) -> list[float | None]:
    return [None if math.isnan(x) else float(x) for x in np.asarray(a, dtype=float).ravel()]


def state_to_json(state: EvolutionState) -> dict[str, Any]:
    """A JSON-ready dict that ``state_from_json`` turns back into the identical state
    (floats are written with their shortest exact repr; the generator state is integers)."""
    return {
        "config": state.config.as_dict(),
        "amputated": list(state.amputated),
        "generation": state.generation,
        "genes": [_floats(row) for row in state.genes],
        "rewards": _floats(state.rewards),
        "elite": [bool(e) for e in state.elite],
        "rng_state": state.rng_state,
    }


def state_from_json(data: dict[str, Any]) -> EvolutionState:
    k = len(free_legs(data["amputated"]))
    genes = np.array(data["genes"], dtype=float).reshape(-1, k)
    rewards = np.array([np.nan if r is None else r for r in data["rewards"]], dtype=float)
    return EvolutionState(
        EvolutionConfig(**data["config"]),
        tuple(data["amputated"]),
        int(data["generation"]),
        genes,
        rewards,
        np.array(data["elite"], dtype=bool),
        data["rng_state"],
    )
