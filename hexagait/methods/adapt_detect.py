"""The rule method told nothing: the diagnosis drives the rules.

The damage strikes at the protocol's random instant (``adapt.amputation_iteration``, the
same draw as the told method's for the same seed; a shortened leg from the start) on a
robot whose controller walks on, told nothing (``diagnosis.episodes``). The diagnoser reads
each iteration's sensing as it comes (``diagnosis.offline.Diagnoser.step``); when it raises
its alarm after iteration d, the rules are told from iteration d + 1 on what it diagnosed: a
lost leg becomes the damage vector, any other damage goes to limp (``model.limp``) with the
diagnosed kind and severity. No alarm: the robot walks on as it was.

The controller reads no sensor but the diagnosis, and the simulation is deterministic, so the
walk is computed in two passes that are one walk: the first walks on told nothing and finds
d; the second is the rules told at d + 1, whose commands up to iteration d are the first
pass's, so its sensing, and the diagnosis, up to d are too (``run_detect`` checks it).

``run_told_late`` is the cost of latency alone: the told method told a fixed number of
iterations after the strike (the body lifts a lost leg at the strike; the controller walks on
until told), with no diagnoser in the loop.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from hexagait.methods import adapt
from hexagait.methods.diagnosis import diagnoser as dg
from hexagait.methods.diagnosis.episodes import play_untold
from hexagait.methods.diagnosis.observation import observations
from hexagait.methods.diagnosis.offline import Diagnoser, diagnose
from hexagait.model import DIAGNOSED, ITERATIONS_PER_MC, LIMP, N_LEGS, Condition, Damage
from hexagait.sim import RunResult, Setup, log_columns


def diagnosis_columns(timeline: list[dg.Diagnosis]) -> dict[str, np.ndarray]:
    """The diagnosis per iteration for the log: alarm, diagnosed leg (-1: none), CUSUMs."""
    cols: dict[str, np.ndarray] = {
        "diag_alarm": np.array([d.alarm for d in timeline]),
        "diag_leg": np.array([d.legs[0] if d.legs else -1 for d in timeline]),
    }
    ev = np.array([d.evidence for d in timeline])
    for leg in range(N_LEGS):
        cols[f"diag_evidence{leg}"] = ev[:, leg]
    return cols


def told_damage(diagnosis: dg.Diagnosis) -> Damage | None:
    """The damage the rules are told: the diagnosis as a damage spec (None: intact)."""
    spec = diagnosis.spec
    return None if spec == "intact" else Damage.parse([spec])


def untold_rhythm(params: adapt.AdaptParams) -> adapt.RhythmRun:
    """The rules told nothing: the tripod walked unchanged for as many MCs as an intact told
    run lasts (the warm-up, the MC of the strike, the settling MCs). The rules adapt only
    once told (before, ``simulate_rhythm`` walks the rhythm unchanged), so this is
    ``simulate_rhythm`` told at its very last iteration."""
    cycles = params.warmup_cycles + 1 + params.settle_cycles
    short = replace(params, max_cycles=cycles)
    return adapt.simulate_rhythm((), cycles * ITERATIONS_PER_MC - 1, short)


def _pass(
    told: Condition | None, told_at: int | None, setup: Setup, params: adapt.AdaptParams
) -> tuple[adapt.RhythmRun, Any]:
    """The rules told the diagnosed condition ``told`` from iteration ``told_at`` (lost legs
    adapted to; the rest kept, dropped or limping as its policy says; None: told nothing):
    their rhythm run and trajectory."""
    if told_at is None:
        rhythm = untold_rhythm(params)
        return rhythm, adapt.trajectory_of(rhythm, setup.mapping)
    rhythm = adapt.simulate_rhythm(told.told() if told is not None else (), told_at, params)
    trajectory = adapt.trajectory_of(rhythm, setup.mapping)
    if told is not None and told.policy == LIMP:
        trajectory = adapt.limp_trajectory(trajectory, told.damage, told_at, setup)
    return rhythm, trajectory


def run_detect(
    damage: Damage | None,
    seed: int,
    setup: Setup | None = None,
    params: adapt.AdaptParams | None = None,
    diagnoser: Diagnoser | None = None,
    policy: str = LIMP,
) -> tuple[RunResult, dict[str, Any]]:
    """The thesis protocol with the damage untold: returns the scored walk and its summary
    (``run_adapt``'s fields and ``detect``: the diagnosis, the iteration it was made, the
    latency in iterations, MCs and seconds). ``policy``: what the rules do with a diagnosed
    damage short of a loss (limp by default; keep or drop as the told method can)."""
    params = params or adapt.AdaptParams()
    design = setup or Setup()
    diagnoser = diagnoser or Diagnoser.shipped()
    rng = np.random.default_rng(seed)
    at = adapt.amputation_iteration(rng, params)
    strike_at = 0 if damage is not None and damage.changes_geometry else at
    dt = design.sim.control_dt

    # pass 1: walk on told nothing, diagnose online
    rhythm, trajectory = _pass(None, None, design, params)
    first = play_untold(trajectory, design, damage, at)
    timeline = diagnose(observations(log_columns(first, dt)), diagnoser)
    alarm = next((d for d in timeline if d.alarm), None)
    result = first
    told = told_damage(alarm) if alarm is not None else None
    if alarm is not None:
        told_at = alarm.iteration + 1
        diagnosed = Condition(told, policy, DIAGNOSED) if told is not None else None
        rhythm, trajectory = _pass(diagnosed, told_at, design, params)
        result = play_untold(trajectory, design, damage, at)
        timeline = diagnose(observations(log_columns(result, dt)), diagnoser)
        again = next((d for d in timeline if d.alarm), None)
        if again is None or again.iteration != alarm.iteration or again.spec != alarm.spec:
            raise RuntimeError("detect: the told walk's diagnosis differs before it was told")
    extra = {**adapt.log_columns(rhythm), **diagnosis_columns(timeline)}
    result = replace(result, extra_columns=extra)
    latency = None if alarm is None else alarm.iteration - strike_at + 1
    detect = {
        "diagnosis": alarm.as_dict() if alarm is not None else None,
        "diagnosed": told.spec if told is not None else "intact",
        "true_damage": (damage or Damage()).spec,
        "strike_iteration": strike_at,
        "alarm_iteration": None if alarm is None else alarm.iteration,
        "told_iteration": None if alarm is None else alarm.iteration + 1,
        "latency_iterations": latency,
        "latency_mc": None if latency is None else latency / ITERATIONS_PER_MC,
        "latency_s": None if latency is None else latency * dt,
        "diagnoser": diagnoser.params.as_dict(),
    }
    phase = adapt.strike_phase(at)
    data = {
        **adapt.rhythm_summary(result, rhythm, seed, design, phase, at),
        "damage": (damage or Damage()).spec,
        "policy": "detect" if policy == LIMP else f"detect-{policy}",
        "damage_from_start": bool(damage is not None and damage.changes_geometry),
        "detect": detect,
    }
    return result, data


def run_told_late(
    condition: Condition,
    seed: int,
    delay: int,
    setup: Setup | None = None,
    params: adapt.AdaptParams | None = None,
) -> tuple[RunResult, dict[str, Any]]:
    """The told method told ``delay`` iterations late: ``condition``'s damage strikes at the
    protocol's instant for ``seed`` (``run_adapt``'s), the controller walks on told nothing
    and is told ``condition`` (its lost legs, its policy) from ``delay`` iterations after it.
    ``delay`` 0 is ``run_adapt``'s walk."""
    if delay < 0:
        raise ValueError(f"delay: must be at least 0 iterations, got {delay}")
    params = params or adapt.AdaptParams()
    design = setup or Setup()
    adapt.validate(condition, params)
    at = adapt.amputation_iteration(np.random.default_rng(seed), params)
    told_at = at + delay
    if told_at >= params.max_cycles * ITERATIONS_PER_MC:
        raise ValueError(f"delay: {delay} iterations tells the method after the run's end")
    rhythm, trajectory = _pass(condition, told_at, design, params)
    result = play_untold(trajectory, design, condition.damage, at)
    result = replace(result, extra_columns=adapt.log_columns(rhythm))
    phase = adapt.strike_phase(at)
    data = {
        **adapt.rhythm_summary(result, rhythm, seed, design, phase, at),
        "damage": condition.spec,
        "policy": condition.policy,
        "strike_iteration": at,
        "told_iteration": told_at,
        "delay_iterations": delay,
        "delay_mc": delay / ITERATIONS_PER_MC,
    }
    return result, data
