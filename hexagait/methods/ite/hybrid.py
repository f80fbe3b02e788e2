"""Rules + IT&E: M-BOA told the coordination-rule method's answer first.

The rule method (thesis ch. 4) answers a damage with zero trials: it adapts its rhythm while
the robot walks on. IT&E (Cully et al. 2015) improves with trials. The hybrid runs the rule
method first, then M-BOA over the map with the rule gait's measured performance already in
the Gaussian process, so that the map's elites near the rule gait's behaviour are predicted
from it and the search starts from the rule method's answer rather than from nothing. Two
ways in (``ENTRIES``):

* ``observation``: the rule method's own run on the damaged robot (``run_adapt``: it walks,
  adapts and is scored over its final five MCs, zero trials) is the observation: its r_GP at
  the duty factors its feet showed in that window;
* ``trial``: the rule method's final rhythm is walked as M-BOA's first trial (a 5-MC episode
  from rest, as every trial), observed at that trial's duty factors; it counts as a trial;
* ``guide``: as ``observation``, but left out of the stop test: the rule gait guides the GP and
  stays the answer to beat, and only a trial can end the search.

Either way the observation is at a behaviour that is not one of the map's elites, so its prior
mean is that of the nearest elite (``mboa.prior_at``), and the hybrid's answer is the best of
the rule gait and the trials. ``DEFAULT_ENTRY`` is the one the study runs (chosen by
measurement, docs/ite.md).

Told nothing (``detect``): the rule stage is ``adapt_detect.run_detect`` (the damage strikes
untold, the diagnosis of the robot's own sensing tells the rules), and M-BOA is then told the
*diagnosed* condition (``Condition(diagnosis, policy, DIAGNOSED)``; intact without an alarm):
its trials lift the legs the diagnosis treats as lost, on the robot the true damage strikes
(``walk_told``: a truly lost leg the diagnosis missed is lifted by the body, as in
``diagnosis.episodes``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.adapt_detect import run_detect
from hexagait.methods.diagnosis.episodes import strike
from hexagait.methods.ite.genome import Gait, MapEvaluation, measured, scaled, score_gait
from hexagait.methods.ite.map_file import BehaviourMap
from hexagait.methods.ite.mboa import IteParams
from hexagait.methods.ite.mboa_run import Known, run_ite
from hexagait.model import (
    DIAGNOSED,
    ITERATIONS_PER_MC,
    LIMP,
    Condition,
    Damage,
    GaitRhythm,
    damage_vector,
    fixed_rhythm,
)
from hexagait.sim import SCORE_CYCLES, RunResult, Setup, damaged_setup, play_batch, score

#: The evaluator of M-BOA's trials given the condition it is told: ``trials(told)(j)`` walks
#: map elite j on the damaged robot (``run_ite``'s ``evaluate``).
Trials = Callable[[Condition], Callable[[int], Any]]

ENTRIES = ("observation", "trial", "guide")
DEFAULT_ENTRY = "guide"


def rule_gait(data: dict[str, Any]) -> Gait:
    """The rhythm a rule-method run ended with (``run_adapt``'s summary) as a gait: its final
    swing starts, the reference leg at 0, a lost leg's start 0 (it is lifted, never walked)."""
    phases = tuple(0.0 if p is None else float(p) for p in data["phases_aligned"])
    return Gait(GaitRhythm(phases, float(data["swing"]), "rules"))


def walk_told(
    gait: Gait, truth: Condition, told: Condition, setup: Setup | None = None
) -> RunResult:
    """``gait`` walked for one 5-MC trial by a controller told ``told`` (the legs it treats
    as lost lifted in its trajectory) on the robot ``truth`` damages from the start (its
    joint damage and shortened legs acting; a leg truly lost that ``told`` does not lift is
    lifted by the body whatever is commanded, ``diagnosis.episodes.strike``). When ``told``
    treats the same legs as lost as ``truth`` it is ``score_gait(gait, truth, setup)``."""
    setup = setup or Setup()
    if told.told() == truth.told():
        return score_gait(gait, truth, setup)
    damage = truth.injury
    walked = damaged_setup(setup, damage)
    amp = damage_vector(told.told())
    n = SCORE_CYCLES * ITERATIONS_PER_MC
    trajectory = scaled(fixed_rhythm(gait.rhythm, n, amp, walked.mapping), gait, walked.mapping)
    missed = [leg for leg in truth.damage.lost if not amp[leg]]
    lost = Damage.parse([f"lost:{leg}" for leg in missed]) if missed else None
    body = strike(trajectory, lost, 0, walked)
    recording = play_batch([body], setup, [damage], full=True)[0]
    return score(trajectory, recording, walked)


def diagnosed_condition(diagnosed: str, policy: str) -> Condition:
    """What M-BOA is told after the rule stage told nothing: the diagnosed damage (``run_detect``'s
    ``detect.diagnosed``; 'intact' without an alarm) under ``policy`` (keep or drop), known as
    ``DIAGNOSED``."""
    damage = Damage() if diagnosed == "intact" else Damage.parse([diagnosed])
    return Condition(damage, policy, DIAGNOSED)


def run_hybrid(
    bmap: BehaviourMap,
    condition: Condition,
    seed: int = 0,
    setup: Setup | None = None,
    params: IteParams | None = None,
    adapt: AdaptParams | None = None,
    entry: str = DEFAULT_ENTRY,
    trials: Trials | None = None,
    detect: bool = False,
) -> tuple[dict[str, Any], list[dict[str, Any]], RunResult]:
    """The rule method (seeded by ``seed``, as its own runs) under ``condition``, then M-BOA
    over ``bmap`` told its gait as ``entry``; returns (summary, history) as ``run_ite`` and the
    rule gait's episode (the adapt run's, or its trial's). ``trials(told)`` is the evaluator
    of M-BOA's trials given the condition it is told (default: ``walk_told`` of the elite on
    the robot ``condition`` damages).

    ``detect``: the method is told nothing. ``condition`` is then the truth the robot walks
    under; the rule stage is ``run_detect`` (the rules treat a diagnosed damage short of a
    loss as limp in an amputation scenario, else as ``condition.policy`` says, as the study's
    untold rule method), and M-BOA is told ``diagnosed_condition`` under ``condition.policy``.
    The summary adds ``detect``, ``run_detect``'s diagnosis."""
    if entry not in ENTRIES:
        raise ValueError(f"entry: must be one of {', '.join(ENTRIES)}, got {entry!r}")
    setup = setup or Setup()
    told, detected = condition, None
    if detect:
        rule_policy = LIMP if condition.is_amputation else condition.policy
        episode, data = run_detect(condition.damage, seed, setup, adapt, None, rule_policy)
        detected = data["detect"]
        told = diagnosed_condition(detected["diagnosed"], condition.policy)
    else:
        episode, data = run_adapt(condition, seed, setup, adapt)
    gait = rule_gait(data)
    if entry == "trial":
        episode = walk_told(gait, condition, told, setup)
    outcome: MapEvaluation = measured(episode, setup)

    def elite(j: int) -> MapEvaluation:
        return measured(walk_told(bmap.gaits[j], condition, told, setup), setup)

    summary, history = run_ite(
        bmap,
        told,
        seed,
        setup,
        params,
        trials(told) if trials is not None else elite,
        known=(Known(gait, outcome, trial=entry == "trial", stops=entry != "guide"),),
    )
    summary["rules"] = {
        "entry": entry,
        "phases": list(gait.rhythm.phases),
        "swing": gait.rhythm.swing,
        "r_gp": outcome.r_gp,
        "duty": list(outcome.duty),
        "adapt_r_gp": data["r_gp"],
        "adapt_cycles": data["cycles"],
        "settled": data["settled"],
    }
    if detected is not None:
        summary["detect"] = detected
    return summary, history, episode
