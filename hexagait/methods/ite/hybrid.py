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
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.ite.genome import Gait, MapEvaluation, measured, score_gait
from hexagait.methods.ite.map_file import BehaviourMap
from hexagait.methods.ite.mboa import IteParams
from hexagait.methods.ite.mboa_run import Known, run_ite
from hexagait.model import Condition, GaitRhythm
from hexagait.sim import RunResult, Setup

ENTRIES = ("observation", "trial", "guide")
DEFAULT_ENTRY = "guide"


def rule_gait(data: dict[str, Any]) -> Gait:
    """The rhythm a rule-method run ended with (``run_adapt``'s summary) as a gait: its final
    swing starts, the reference leg at 0, a lost leg's start 0 (it is lifted, never walked)."""
    phases = tuple(0.0 if p is None else float(p) for p in data["phases_aligned"])
    return Gait(GaitRhythm(phases, float(data["swing"]), "rules"))


def run_hybrid(
    bmap: BehaviourMap,
    condition: Condition,
    seed: int = 0,
    setup: Setup | None = None,
    params: IteParams | None = None,
    adapt: AdaptParams | None = None,
    entry: str = DEFAULT_ENTRY,
    evaluate: Callable[[int], Any] | None = None,
) -> tuple[dict[str, Any], list[dict[str, Any]], RunResult]:
    """The rule method (seeded by ``seed``, as its own runs) under ``condition``, then M-BOA
    over ``bmap`` told its gait as ``entry``; returns (summary, history) as ``run_ite`` and the
    rule gait's episode (the adapt run's, or its trial's). ``evaluate`` as ``run_ite``'s."""
    if entry not in ENTRIES:
        raise ValueError(f"entry: must be one of {', '.join(ENTRIES)}, got {entry!r}")
    setup = setup or Setup()
    episode, data = run_adapt(condition, seed, setup, adapt)
    gait = rule_gait(data)
    if entry == "trial":
        episode = score_gait(gait, condition, setup)
    outcome: MapEvaluation = measured(episode, setup)
    summary, history = run_ite(
        bmap,
        condition,
        seed,
        setup,
        params,
        evaluate,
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
    return summary, history, episode
