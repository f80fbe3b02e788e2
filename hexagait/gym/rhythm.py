"""``hexagait/HexapodRhythm-v0``: one step is one trial, a gait rhythm walked for the 5-MC
scored episode of ``hexagait score`` and scored with r_GP.

The interface for black-box adaptation (Bayesian optimisation, evolution strategies,
bandits; IT&E's M-BOA is one such user): the robot is set up anew for every trial, as the
evolution and IT&E's trials are.

* **Action**: six swing starts in [0, 2π) and the swing duration in [π/3, π]
  (``model.rhythm.SWING_MIN``/``SWING_MAX``); with ``amplitudes=True`` twelve more numbers,
  the per-leg stride (BC) and lift (CF) scales of IT&E's ``rhythm+amplitudes`` genome in
  [0.25, 1] (``methods.ite.genome.Gait``). A lost leg's swing start is ignored.
* **Reward**: the trial's r_GP; ``failure_reward`` (default 0, what M-BOA observes for a
  failed trial) when the robot tipped over or the simulation blew up.
* **Observation**: the last trial's summary (``SUMMARY_PARTS``): r_GP (the reward), speed
  (m per MC), the five reward terms' contributions to r_GP and whether it failed; zeros
  before the first trial.
* **End**: never terminated (a failed trial is one bad sample); truncated after
  ``max_trials`` trials. ``damage_at`` counts trials: the first ``damage_at`` trials walk the
  intact robot.
* ``last_episode``: the last trial's scored episode (fully sensed, ``sim.episode.RunResult``),
  None before the first: what the robot sensed, for a diagnoser (the benchmark told nothing).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np

from hexagait.gym.base import HexapodBase, count
from hexagait.methods import reward_terms_json
from hexagait.methods.ite import SCALE_MAX, SCALE_MIN, Gait, score_gait
from hexagait.model import N_LEGS, SWING_MAX, SWING_MIN, Condition, Damage, GaitRhythm, P
from hexagait.sim import TERM_NAMES, RunResult

SUMMARY_PARTS = ("r_gp", "speed", *(f"r_gp_{name}" for name in TERM_NAMES), "failed")
#: Trials per episode by default: "a few dozen", the scale of IT&E's adaptations.
MAX_TRIALS = 40


def action_bounds(amplitudes: bool) -> tuple[np.ndarray, np.ndarray]:
    """The rhythm action's Box bounds (phases, swing, then stride and lift scales)."""
    low = [0.0] * N_LEGS + [SWING_MIN]
    high = [P] * N_LEGS + [SWING_MAX]
    if amplitudes:
        low += [SCALE_MIN] * (2 * N_LEGS)
        high += [SCALE_MAX] * (2 * N_LEGS)
    return np.array(low), np.array(high)


def gait_of(action: Any, amplitudes: bool) -> Gait:
    """The gait an action names, clipped into the action's bounds (phases wrapped)."""
    low, high = action_bounds(amplitudes)
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape != low.shape:
        raise ValueError(f"a rhythm action has {len(low)} numbers, got {a.size}")
    if not np.isfinite(a).all():
        raise ValueError("a rhythm action must be finite")
    phases = np.mod(a[:N_LEGS], P)
    swing = float(np.clip(a[N_LEGS], SWING_MIN, SWING_MAX))
    rhythm = GaitRhythm(tuple(phases.tolist()), swing)
    if not amplitudes:
        return Gait(rhythm)
    scales = np.clip(a[N_LEGS + 1 :], low[N_LEGS + 1 :], high[N_LEGS + 1 :])
    return Gait(rhythm, tuple(scales[:N_LEGS].tolist()), tuple(scales[N_LEGS:].tolist()))


class HexapodRhythmEnv(HexapodBase):
    """One 5-MC trial of a gait rhythm per step (see the module's docstring)."""

    def __init__(
        self,
        engine: str | None = None,
        amplitudes: bool = False,
        max_trials: int = MAX_TRIALS,
        failure_reward: float = 0.0,
        **world: Any,
    ) -> None:
        super().__init__(engine, **world)
        count(max_trials, "max_trials")
        if not math.isfinite(failure_reward):
            raise ValueError(f"failure_reward must be finite, got {failure_reward!r}")
        self.amplitudes = bool(amplitudes)
        self.max_trials = max_trials
        self.failure_reward = float(failure_reward)
        low, high = action_bounds(self.amplitudes)
        self.action_space = gymnasium.spaces.Box(low, high, dtype=np.float64)
        self.observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (len(SUMMARY_PARTS),), dtype=np.float64
        )
        self._trial = -1
        self._ground = self.setup  # the episode's ground (reset's terrain options)
        self.last_episode: RunResult | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        ep = self.episode_damage(options)
        self._damage, self._at = ep.damage, ep.at
        self._ground = self.episode_ground(options)
        self._trial = 0
        self.last_episode = None
        return np.zeros(len(SUMMARY_PARTS)), {"trial": 0, "damage": ep.damage.spec}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._trial < 0 or self._trial >= self.max_trials:
            raise RuntimeError("the episode is over (or never started): call reset()")
        gait = gait_of(action, self.amplitudes)
        damage = self._damage if self._trial >= self._at else Damage()
        self.claim(self.world(damage, self._ground))  # the trial resets the engine instance
        result = score_gait(gait, Condition(damage), self._ground)
        self.last_episode = result
        self._trial += 1
        r_gp = result.r_gp
        failed = r_gp is None
        reward = self.failure_reward if r_gp is None else float(r_gp)
        contributions = reward_terms_json(result) or dict.fromkeys(TERM_NAMES, 0.0)
        speed = result.speed
        obs = np.array(
            [
                reward,
                0.0 if speed is None else speed,
                *(contributions[name] for name in TERM_NAMES),
                1.0 if failed else 0.0,
            ],
            dtype=np.float64,
        )
        info: dict[str, Any] = {f"reward_{name}": contributions[name] for name in TERM_NAMES}
        info.update(
            r_gp=math.nan if r_gp is None else float(r_gp),
            speed=math.nan if speed is None else speed,
            status=result.status,
            trial=self._trial,
            damage=damage.spec,
        )
        return obs, reward, False, self._trial >= self.max_trials, info
