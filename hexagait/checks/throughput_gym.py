"""The walk ``hexagait throughput`` times with its gym option: the intact tripod's joint targets
through ``hexagait/Hexapod-v0``, one Gymnasium step per control iteration."""

from __future__ import annotations

import time
from collections.abc import Callable

import gymnasium
import numpy as np

from hexagait.gym import HEXAPOD_ID
from hexagait.model import ITERATIONS_PER_MC, TRIPOD, fixed_rhythm
from hexagait.sim import Setup


def tripod_steps(setup: Setup, cycles: int, now: Callable[[], float] = time.perf_counter) -> float:
    """Seconds (of the clock ``now``) to make the environment, reset it, play ``cycles`` MCs of
    the tripod's targets step by step and score the episode (as the scoring loop resets, walks
    and scores)."""
    targets = fixed_rhythm(
        TRIPOD, cycles * ITERATIONS_PER_MC, np.zeros(6, bool), setup.mapping
    ).targets
    t = now()
    env = gymnasium.make(HEXAPOD_ID, setup=setup, max_cycles=cycles)
    env.reset(seed=0)
    info: dict = {}
    for action in targets:
        info = env.step(action)[4]
    elapsed = now() - t
    if not info.get("r_gp", float("nan")) == info.get("r_gp"):
        raise RuntimeError(f"benchmark walk through the environment failed: {info.get('status')}")
    return elapsed
