"""Scoring a fixed gait rhythm: the yardstick every method is measured with (``score``).

A fixed rhythm is walked from MC phase 0 for ``cycles`` MCs with the given legs amputated
from the start; r_GP is taken over the final five MCs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from hexagait.model import (
    ITERATIONS_PER_MC,
    NO_DAMAGE,
    REFERENCE_GAITS,
    Condition,
    GaitRhythm,
    Morphology,
    P,
    damage_vector,
    fixed_rhythm,
)
from hexagait.sim import (
    SCORE_CYCLES,
    RunResult,
    Setup,
    check_cycles,
    damaged_setup,
    phases_json,
    play,
    play_batch,
    score,
    slip_ratios,
    term_contributions,
    window_start,
)


def score_rhythm(
    rhythm: GaitRhythm,
    condition: Condition = NO_DAMAGE,
    cycles: int = SCORE_CYCLES,
    setup: Setup | None = None,
    full: bool = True,
) -> RunResult:
    """Walk ``rhythm`` for ``cycles`` MCs under ``condition`` and score it (``full=False``:
    lean sensing, enough for r_GP, as the evolution uses it). The legs the condition treats as
    lost (``Condition.told``) are lifted; its damage (``Condition.injury``) acts from the
    start: its shortened legs change the robot, its joint damage the servos."""
    check_cycles(cycles)
    damage = condition.injury
    setup = damaged_setup(setup or Setup(), damage)
    amp = damage_vector(condition.told())

    tr = fixed_rhythm(rhythm, cycles * ITERATIONS_PER_MC, amp, setup.mapping)
    return score(tr, play(tr, setup, full, damage), setup)


def score_rhythms(
    walks: Sequence[tuple[GaitRhythm, Condition]],
    cycles: int = SCORE_CYCLES,
    setup: Setup | None = None,
    threads: int = 1,
    full: bool = False,
) -> list[RunResult]:
    """``score_rhythm`` (lean sensing unless ``full``) for many (rhythm, condition) walks at
    once: batched on an engine that batches (``episode.play_batch``), the same results."""
    check_cycles(cycles)
    setup = setup or Setup()
    trajectories = [
        fixed_rhythm(rhythm, cycles * ITERATIONS_PER_MC, damage_vector(c.told()), setup.mapping)
        for rhythm, c in walks
    ]
    damages = [c.injury for _, c in walks]
    recordings = play_batch(trajectories, setup, damages, threads, full)
    return [
        score(tr, rec, damaged_setup(setup, d))
        for tr, rec, d in zip(trajectories, recordings, damages, strict=True)
    ]


def summary(
    result: RunResult,
    amputated: Iterable[int],
    cycles: int,
    seed: int | None,
    morphology: Morphology | None = None,
) -> dict[str, Any]:
    """The JSON fields shared by ``score``, ``adapt`` and ``miguel`` (docs/architecture.md).

    ``slip_ratio`` is the stance feet's sliding over the body's travel in the scored window,
    ``slip_ratio_kinematic`` the part of it inherent to the commanded joint angles
    (``hexagait.sim.slip``); both need the model (``morphology``, default: the intact robot).
    """
    amp = damage_vector(amputated)
    tr = result.trajectory
    last = min(result.n, tr.n) - 1
    rec = result.recording
    dist = rec.position[-1] - rec.position[0]
    slip = slip_ratios(rec, tr.s_sw, tr.amputated, morphology or Morphology(), window_start(rec.n))
    return {
        "r_gp": result.r_gp,
        "phases": phases_json(tr.phases[last], amp),
        "swing": float(tr.swing[last]),
        "amputated": sorted(int(i) for i in np.flatnonzero(amp)),
        "cycles": cycles,
        "seed": seed,
        "status": result.status,
        "failed_at_iteration": rec.failed_at,
        "distance_m": [float(dist[0]), float(dist[1])],
        "reward_terms": reward_terms_json(result),
        **slip,
    }


def reward_terms_json(result: RunResult) -> dict[str, float] | None:
    """Each reward term's contribution to r_GP (``reward.term_contributions``); None when
    the run has no r_GP."""
    if result.r_gp is None:
        return None
    return term_contributions(result.weighted, ITERATIONS_PER_MC, SCORE_CYCLES)


def rhythm_reward_terms(
    phases: Iterable[float | None], swing: float, condition: Condition, setup: Setup
) -> dict[str, float] | None:
    """Walk a fixed rhythm once more under ``condition`` (lean sensing, as the evolution
    scores it) and return its reward terms; ``phases`` may hold None for the lost legs."""
    rhythm = GaitRhythm(tuple(0.0 if p is None else float(p) for p in phases), swing)
    return reward_terms_json(score_rhythm(rhythm, condition, SCORE_CYCLES, setup, full=False))


def parse_phases(text: str, amputated: Iterable[int] = ()) -> tuple[float, ...]:
    """Six comma-separated swing starts in radians; '-' (or any value) for amputated legs."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 6:
        raise ValueError(f"phases: needs six comma-separated values, got {len(parts)}")
    amp = set(amputated)
    out = []
    for leg, part in enumerate(parts):
        if part in ("-", "") and leg in amp:
            out.append(0.0)
            continue
        try:
            value = float(part)
        except ValueError:
            hint = " (only an amputated leg may be '-')" if part in ("-", "") else ""
            raise ValueError(f"`phases`: leg {leg} value {part!r} is not a number{hint}") from None
        if not math.isfinite(value):
            raise ValueError(f"`phases`: leg {leg} value {part!r} is not finite")
        out.append(0.0 if leg in amp else value % P)
    return tuple(out)


def rhythm_from_options(
    gait: str | None, phases: str | None, swing: float | None, amputated: Iterable[int]
) -> GaitRhythm:
    if gait and phases:
        raise ValueError("give either `gait` or `phases`/`swing`, not both")
    if gait:
        if swing is not None:
            raise ValueError("swing: goes with `phases`; a reference gait has its own")
        return REFERENCE_GAITS[gait]
    if phases is None or swing is None:
        raise ValueError("give `gait` tripod|ripple|wave, or both `phases` and `swing`")
    return GaitRhythm(parse_phases(phases, amputated), swing)
