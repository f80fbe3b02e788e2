"""Agents of the benchmark's rhythm track (``hexagait.benchmark.run``): each is
``agent(env, seed)``, resets ``hexagait/HexapodRhythm-v0`` once and steps it until the episode
is truncated (the trial budget). Reset's ``info["damage"]`` tells them the damage (told
nothing, ``detect``: the diagnosis of the protocol's first trial); they use only its lost
legs (a lost leg's swing start is not searched), as the study's methods do.

* ``tripod``: no adaptation, one trial of the intact robot's tripod;
* ``random_rhythms``: uniform random rhythms, the floor.
* ``cmaes``: CMA-ES (``cma``, Hansen's pycma) over the free legs' swing starts and the swing
  duration, started from the tripod: the worked example of docs/gym.md.
* ``evolution``: the thesis's evolution (``methods.evolution.optimiser``'s ask/tell) with a
  population small enough for the budget.
* ``make_ite(map)``: IT&E's M-BOA (``methods.ite.mboa_run.run_ite``) over a behaviour map, its
  trials walked through the environment.
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from hexagait.methods.evolution import EvolutionConfig, ask, initial_state, tell
from hexagait.methods.evolution import rhythm_of as evolved_rhythm
from hexagait.methods.ite import BehaviourMap, IteParams, read_map, run_ite
from hexagait.model import (
    N_LEGS,
    SWING_MAX,
    SWING_MIN,
    TRIPOD,
    Condition,
    Damage,
    P,
    free_legs,
    reference_leg,
)

#: CMA-ES's population per generation and initial step (in units of the MC for a phase).
CMA_POPSIZE = 6
CMA_SIGMA = 0.15


def told(info: dict[str, Any]) -> Condition:
    """The condition reset's info names (the agent is told the damage, and keeps its legs)."""
    spec = str(info.get("damage", "intact"))
    return Condition(Damage() if spec == "intact" else Damage.parse([spec]))


def _done(out: tuple) -> bool:
    return bool(out[2] or out[3])


def tripod(env: gymnasium.Env, seed: int) -> None:
    """No adaptation: one trial of the intact robot's tripod on the damaged robot."""
    env.reset(seed=seed)
    env.step(np.array([*TRIPOD.phases, TRIPOD.swing]))


def random_rhythms(env: gymnasium.Env, seed: int) -> None:
    """Uniformly random rhythms until the budget is spent."""
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    space = env.action_space
    assert isinstance(space, gymnasium.spaces.Box)
    while not _done(env.step(rng.uniform(space.low, space.high))):
        pass


def _action(phases: np.ndarray, swing: float) -> np.ndarray:
    return np.array([*np.mod(phases, P), swing])


def _reflect(u: float) -> float:
    """A real number folded into [0, 1] (a triangle wave: CMA-ES needs no bounds)."""
    r = u % 2.0
    return r if r <= 1.0 else 2.0 - r


def cmaes(env: gymnasium.Env, seed: int) -> None:
    """CMA-ES maximising r_GP over the free legs' swing starts (in MCs, the reference leg
    held at 0) and the swing duration (folded into [π/3, π]), from the tripod."""
    import cma

    _, info = env.reset(seed=seed)
    lost = told(info).told()
    free, ref = free_legs(lost), reference_leg(lost)
    tripod = np.mod(np.array(TRIPOD.phases) - TRIPOD.phases[ref], P)
    # the tripod's swing, π, is the upper end of the range: start just inside the fold
    x0 = [*(tripod[list(free)] / P), 0.9]
    es = cma.CMAEvolutionStrategy(
        x0, CMA_SIGMA, {"popsize": CMA_POPSIZE, "seed": seed % 2**31 + 1, "verbose": -9}
    )

    def action(x: np.ndarray) -> np.ndarray:
        phases = np.zeros(N_LEGS)
        phases[list(free)] = np.asarray(x[: len(free)]) * P
        swing = SWING_MIN + _reflect(float(x[-1])) * (SWING_MAX - SWING_MIN)
        return _action(phases, swing)

    while True:
        xs = es.ask()
        losses = []
        for x in xs:
            out = env.step(action(x))
            losses.append(-float(out[1]))
            if _done(out):
                return
        with contextlib.redirect_stdout(io.StringIO()):  # pycma's notes on small populations
            es.tell(xs, losses)


def evolution(env: gymnasium.Env, seed: int) -> None:
    """The thesis's evolution (Algs. 1-2, its fixed swing P/3) with 8 individuals shrinking
    to 4: about four generations in 24 trials."""
    _, info = env.reset(seed=seed)
    lost = told(info).told()
    config = EvolutionConfig(generations=1000, population=8, min_population=4)
    state = initial_state(config, lost, seed)
    while True:
        candidates = ask(state)
        rewards: list[float | None] = []
        for i in candidates.pending:
            rhythm = evolved_rhythm(candidates.genes[i], lost, config.swing)
            out = env.step(_action(np.array(rhythm.phases), rhythm.swing))
            rewards.append(None if math.isnan(out[4]["r_gp"]) else float(out[4]["r_gp"]))
            if _done(out):
                return
        state, _ = tell(state, candidates, rewards)


@dataclass(frozen=True)
class _Trial:
    r_gp: float | None
    speed: float | None
    status: str


@dataclass(frozen=True)
class IteAgent:
    """IT&E over a behaviour map; its trials are the environment's steps. M-BOA stops by its
    own rule (``IteParams.stop_fraction``: best trial >= 0.9 of the best prediction) or at the
    budget; ``stop_fraction`` replaces 0.9 (above 1: it never stops before the budget)."""

    bmap: BehaviourMap
    stop_fraction: float | None = None
    #: the map file it was read from (``make_ite``), for the record
    source: str | None = None

    def describe(self) -> dict[str, Any]:
        """What a run's record says of this agent: its map (file, elites, archive, the
        MAP-Elites episodes and the engine it was built on, from the map's sidecar)."""
        built = self.bmap.config
        settings = built.get("map", {})
        return {
            "map": self.source,
            "elites": len(self.bmap.gaits),
            "archive": settings.get("archive"),
            "evaluations": settings.get("evaluations"),
            "engine": built.get("setup", {}).get("sim", {}).get("engine"),
            # M-BOA's settings but the cap, which is the benchmark's budget
            "params": {k: v for k, v in asdict(self.params(1)).items() if k != "max_trials"},
        }

    def params(self, budget: int) -> IteParams:
        """M-BOA's parameters for a run of ``budget`` trials."""
        params = IteParams(max_trials=int(budget))
        if self.stop_fraction is not None:
            params = replace(params, stop_fraction=self.stop_fraction)
        return params

    def __call__(self, env: gymnasium.Env, seed: int) -> None:
        _, info = env.reset(seed=seed)
        condition = told(info)
        unwrapped: Any = env.unwrapped
        # the trials left (the protocol's diagnostic trial spent, told nothing), else the budget
        budget: Any = getattr(env, "remaining", None) or unwrapped.max_trials
        amplitudes = bool(unwrapped.amplitudes)
        if self.bmap.genome != "rhythm" and not amplitudes:
            raise ValueError("a rhythm+amplitudes map needs HexapodRhythm-v0(amplitudes=True)")

        def evaluate(j: int) -> _Trial:
            g = self.bmap.gaits[j]
            extra = [*g.stride, *g.lift] if amplitudes else []
            _, _, _, _, i = env.step(np.array([*g.rhythm.phases, g.rhythm.swing, *extra]))
            r = i["r_gp"]
            return _Trial(
                None if math.isnan(r) else r,
                None if math.isnan(i["speed"]) else i["speed"],
                i["status"],
            )

        run_ite(self.bmap, condition, seed, unwrapped.setup, self.params(budget), evaluate)


def make_ite(map_path: str | Path, stop_fraction: float | None = None) -> IteAgent:
    """The IT&E agent over the map in ``map_path`` (map.csv or its directory; a grid or a
    CVT map alike, M-BOA reads the elites' duty factors)."""
    return IteAgent(read_map(Path(map_path)), stop_fraction, str(map_path))
