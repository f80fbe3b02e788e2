"""M-BOA's run on the damaged robot: the loop of ``methods.ite.mboa``'s pure ask/tell with an
evaluator (by default a 5-MC episode of the elite under the method's condition), the gaits
known before the first pick (the hybrid's rule gait: ``observe``), and the run's summary.
Its files are ``methods.ite.trial_file``'s."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexagait.methods.ite.genome import Gait, MapEvaluation, measured, score_gait
from hexagait.methods.ite.map_file import BehaviourMap
from hexagait.methods.ite.mboa import (
    IteParams,
    IteState,
    ask,
    best_predicted,
    initial_state,
    observe,
    posterior,
    posterior_shift,
    predict_at,
    prior_at,
    stop_reason,
    tell,
)
from hexagait.methods.ite.trial_file import trial_row
from hexagait.model import POLICIES, Condition
from hexagait.sim import SCORE_CYCLES, Setup


@dataclass(frozen=True)
class Outcome:
    """What one trial measured (as ``MapEvaluation``; a fake evaluator may give only these)."""

    r_gp: float | None
    speed: float | None = None
    status: str = "ok"


def damaged_evaluator(
    bmap: BehaviourMap, condition: Condition, setup: Setup
) -> Callable[[int], MapEvaluation]:
    """Trial = elite ``j``'s gait walked for one 5-MC episode under ``condition``: its damage
    acting from the start, the legs it treats as lost lifted (under drop the damaged legs too,
    their joint damage still acting), as for every method (docs/damage.md)."""

    def evaluate(j: int) -> MapEvaluation:
        return measured(score_gait(bmap.gaits[j], condition, setup), setup)

    return evaluate


@dataclass(frozen=True)
class Known:
    """A gait outside the map whose performance on the damaged robot M-BOA is told before its
    first pick (the hybrid's rule gait, ``methods.ite.hybrid``): walked as a trial
    (``trial``), or measured while the robot walked it anyway (zero trials)."""

    gait: Gait
    outcome: MapEvaluation  # its r_GP (None: failed), status, duty factors, speed
    trial: bool
    source: str = "rules"
    stops: bool = True  # counts in the stop test (``observe``)


def run_ite(
    bmap: BehaviourMap,
    condition: Condition,
    seed: int = 0,
    setup: Setup | None = None,
    params: IteParams | None = None,
    evaluate: Callable[[int], Any] | None = None,
    known: Sequence[Known] = (),
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Adapt to ``condition`` (lost legs, and any damage under policy keep or drop) with
    M-BOA over ``bmap``; ``known`` gaits are observed first (``observe``).

    Returns (summary, history): the summary as ``hexagait ite`` prints it in JSON, the history
    one dict per trial (the rows of trials.csv; a known gait walked as a trial is a row with
    ``map_row`` -1). ``evaluate(j)`` walks map elite j on the damaged robot and returns an
    object with ``r_gp`` (None: failed), ``speed`` and ``status``."""
    if condition.policy not in POLICIES:
        raise ValueError(f"policy: must be one of {', '.join(POLICIES)}, got {condition.policy!r}")
    setup = setup or Setup()
    params = params or IteParams()
    evaluate = evaluate or damaged_evaluator(bmap, condition, setup)
    scale = float(np.max(bmap.r_gp))
    if not scale > 0:
        raise ValueError("the map's best r_GP must be positive to normalise performance")
    state = initial_state(bmap.duty, bmap.r_gp / scale, params, seed)
    history: list[dict[str, Any]] = []
    best_r: float | None = None
    best: dict[str, Any] | None = None  # the best gait's JSON

    def record(row: dict[str, Any], out: Any, gait: dict[str, Any]) -> None:
        nonlocal best_r, best
        if out.r_gp is not None and (best_r is None or out.r_gp > best_r):
            best_r, best = float(out.r_gp), {"trial": row["trial"], **gait, "speed": out.speed}
        row |= {"best_r_gp": best_r}

    told: list[dict[str, Any]] = []
    for k in known:
        mu_k, sigma_k = predict_at(state, k.outcome.duty)
        prior_k = prior_at(state, k.outcome.duty)
        value = 0.0 if k.outcome.r_gp is None else k.outcome.r_gp / scale
        state, metrics = observe(state, k.outcome.duty, value, k.trial, k.stops)
        row = trial_row(
            -1, -1, k.outcome.duty, prior_k * scale, mu_k * scale, sigma_k * scale, k.outcome
        )
        row["trial"] = state.trials if k.trial else 0
        record(row, k.outcome, gait_json(k.gait, -1, None, k.outcome.duty, k.source))
        row["max_predicted"] = metrics.max_predicted * scale
        (history if k.trial else told).append(row)
    reason = stop_reason(state)
    while reason is None:
        mu, sigma = posterior(state)
        j, state = ask(state)
        out = evaluate(j)
        value = 0.0 if out.r_gp is None else out.r_gp / scale
        state, metrics = tell(state, j, value)
        reason = metrics.stop
        row = trial_row(
            j, int(bmap.cell[j]), bmap.duty[j], bmap.r_gp[j], mu[j] * scale, sigma[j] * scale, out
        )
        row["trial"] = state.trials
        record(row, out, gait_json(bmap.gaits[j], j, bmap, bmap.duty[j], "map"))
        row["max_predicted"] = metrics.max_predicted * scale
        history.append(row)
    ref = int(bmap.best)
    speed = float(bmap.speed[ref])
    summary = adaptation_summary(
        condition, seed, state, reason, setup, best, best_r, speed, scale, history
    )
    if told:  # the known gaits observed at zero trials (the hybrid's), only with some
        summary["known"] = told
    return summary, history


#: The intact reference of an adaptation's speed percentage, unless a prior set says otherwise.
MAP_BEST = "map best elite (highest r_GP) on the intact robot"


def adaptation_summary(
    condition: Condition,
    seed: int,
    state: IteState,
    reason: str | None,
    setup: Setup,
    best: dict[str, Any] | None,
    best_r: float | None,
    intact_speed: float,
    scale: float,
    history: list[dict[str, Any]],
    intact_reference: str = MAP_BEST,
) -> dict[str, Any]:
    """An adaptation's summary (``run_ite``'s, and a prior set's): its trials and stop, the
    best trial (``best``, its ``speed`` taken out into the summary) against the intact
    reference's speed, and what the GP learned."""
    speed = None if best is None else best.pop("speed")
    episode_s = SCORE_CYCLES * setup.sim.mc_seconds
    return {
        "amputated": list(condition.told()),
        # a damage's keys only with one: an amputation's summary is as it was before them
        **(
            {}
            if condition.injury is None
            else {"damage": condition.damage.spec, "policy": condition.policy}
        ),
        "seed": seed,
        "trials": state.trials,
        "stop": reason,
        "damaged_seconds": state.trials * episode_s,
        "episode_seconds": episode_s,
        "r_gp": best_r,
        "speed": speed,
        "intact_speed": intact_speed,
        "intact_reference": intact_reference,
        "speed_percent": None
        if speed is None or intact_speed <= 0
        else 100.0 * speed / intact_speed,
        "best": best,
        "map_best_r_gp": scale,
        "kernel_length": state.length,
        "max_predicted": best_predicted(state) * scale if state.all_observed else None,
        "posterior_shift": posterior_shift(state),
        "history_r_gp": [h["r_gp"] for h in history],
    }


def gait_json(
    g: Gait, j: int, bmap: BehaviourMap | None, duty: Sequence[float], source: str
) -> dict[str, Any]:
    """The best gait as the summary reports it: a map elite's row, cell and intact r_GP
    (``source`` 'map'), or a known gait's (``map_row``, ``cell``, ``map_r_gp`` None)."""
    on_map = bmap is not None
    return {
        "map_row": j if on_map else None,
        "cell": int(bmap.cell[j]) if bmap is not None else None,
        "phases": list(g.rhythm.phases),
        "swing": g.rhythm.swing,
        "stride": list(g.stride),
        "lift": list(g.lift),
        "duty": [float(v) for v in duty],
        "map_r_gp": float(bmap.r_gp[j]) if bmap is not None else None,
        **({} if on_map else {"source": source}),
    }
