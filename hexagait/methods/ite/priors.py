"""IT&E over a set of priors: several behaviour maps (one per damage class, each built by
``map_run.MapRun`` under a damaged ``Condition``) and the choice among them online.

APROL-style selection (Kaushik, Desreumaux & Mouret, "Adaptive Prior Selection for
Repertoire-based Online Adaptation in Robotics", Frontiers in Robotics and AI 6:151, 2020):
each prior keeps its own M-BOA Gaussian process (``mboa.IteState``: the map's descriptors,
its performance as the prior mean, its own kernel length), and every trial is observed by
all of them: the prior whose elite was walked ``tell``s it, every other ``observe``s it at
the behaviour the elite was mapped at (off its map: its nearest elite's prior mean). After
each trial every prior is weighed by the GP's log marginal likelihood of the normalised
performances observed so far under its mean (``log_likelihood``, one kernel for the whole
set: ``set_length``); the most likely prior
proposes the next trial with M-BOA's own upper confidence bound, and its posterior decides
the stop test. Before the first trial the likelihoods are equal: the prior whose damage
matches the told (or diagnosed) damage starts, else the one with the highest UCB.

Performance is normalised by one scale for the whole set (the highest best r_GP of its
maps), so that the priors' likelihoods compare the same numbers; a set of one map is
therefore M-BOA over that map, trial for trial (docs/ite.md).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.methods.ite.genome import MapEvaluation, measured, score_gait
from hexagait.methods.ite.map_file import MAP_CSV, BehaviourMap, read_map
from hexagait.methods.ite.mboa import (
    IteParams,
    IteState,
    ask,
    initial_state,
    kernel_length,
    matern52,
    observe,
    posterior,
    stop_reason,
    tell,
)
from hexagait.methods.ite.mboa_run import MAP_BEST, adaptation_summary, gait_json
from hexagait.methods.ite.trial_file import trial_row
from hexagait.model import POLICIES, Condition
from hexagait.sim import Setup

INTACT = "intact"


@dataclass(frozen=True)
class Prior:
    """One map of the set: its name (the subdirectory), the map and the damage it was built
    under (map.json's ``config.damage``: spec and policy; 'intact' and keep for none)."""

    name: str
    bmap: BehaviourMap
    damage: str = INTACT
    policy: str = "keep"

    def matches(self, condition: Condition) -> bool:
        """Built under ``condition``'s damage (the same canonical spec and policy)."""
        spec = condition.damage.spec if condition.damage.injuries else INTACT
        policy = condition.policy if condition.damage.injuries else "keep"
        return (self.damage, self.policy) == (spec, policy)


def prior_of(name: str, bmap: BehaviourMap) -> Prior:
    """A map as a prior, its damage read from its configuration."""
    damage = bmap.config.get("damage") or {}
    return Prior(name, bmap, str(damage.get("spec", INTACT)), str(damage.get("policy", "keep")))


def read_priors(directory: Path) -> tuple[Prior, ...]:
    """Every map in ``directory`` (each a subdirectory holding map.csv and map.json, as
    ``hexagait map`` writes them), in the order of their names."""
    directory = Path(directory)
    subdirs = sorted(p for p in directory.iterdir() if (p / MAP_CSV).is_file())
    if not subdirs:
        raise ValueError(f"{directory}: no map (a subdirectory holding {MAP_CSV}) in it")
    return tuple(prior_of(p.name, read_map(p)) for p in subdirs)


def log_likelihood(state: IteState, length: float | None = None) -> float:
    """The GP's log marginal likelihood of every observation of ``state`` under its prior
    mean: log N(y - m(X) | 0, K(X, X) + noise I) with ``mboa``'s Matern 5/2 kernel (0 with no
    observation), its length-scale ``length`` (the state's own by default)."""
    if not state.all_observed:
        return 0.0
    p = state.params
    idx = np.array(state.tried, dtype=int)
    dim = state.descriptors.shape[1]
    x = np.vstack([state.descriptors[idx], np.reshape(state.off_map, (-1, dim))])
    resid = np.concatenate(
        [
            np.array(state.observed) - state.prior[idx],
            np.array(state.off_map_observed) - np.array(state.off_map_prior),
        ]
    )
    kxx = matern52(x, x, length or state.length, p.variance) + p.noise * np.eye(len(x))
    chol = np.linalg.cholesky(kxx)
    z = np.linalg.solve(chol, resid)
    return float(
        -0.5 * z @ z - np.log(np.diag(chol)).sum() - 0.5 * len(x) * math.log(2.0 * math.pi)
    )


def max_ucb(state: IteState) -> float:
    """The highest upper confidence bound over the prior's untried elites (-inf: none)."""
    mu, sigma = posterior(state)
    ucb = mu + state.params.kappa * sigma
    ucb[list(state.tried)] = -np.inf
    return float(ucb.max())


def set_length(maps: Sequence[BehaviourMap], params: IteParams) -> float:
    """The length-scale the priors' likelihoods share: ``mboa.kernel_length`` over every
    map's descriptors at once. One kernel for all, so that the likelihoods differ by the
    priors' means alone, not by how widely each map happens to spread (a map of packed
    elites would otherwise win on a smaller determinant)."""
    return kernel_length(np.vstack([m.duty for m in maps]), params)


def select(
    states: Sequence[IteState],
    current: int | None = None,
    start: int | None = None,
    length: float | None = None,
) -> int:
    """The prior that proposes the next trial: the most likely one (``log_likelihood`` with
    the shared ``length``); among equals the current one, else ``start`` (the told damage's),
    else the highest UCB (the first of equals)."""
    ll = np.array([log_likelihood(s, length) for s in states])
    best = np.flatnonzero(ll == ll.max())
    if current is not None and current in best:
        return current
    if start is not None and start in best:
        return start
    ucb = [max_ucb(states[int(k)]) for k in best]
    return int(best[int(np.argmax(ucb))])


def start_prior(priors: Sequence[Prior], condition: Condition | None) -> int | None:
    """The prior built under ``condition``'s damage (the first of equals), None when nothing
    is told or none matches."""
    if condition is None:
        return None
    return next((k for k, p in enumerate(priors) if p.matches(condition)), None)


def run_priors(
    priors: Sequence[Prior],
    condition: Condition,
    seed: int = 0,
    setup: Setup | None = None,
    params: IteParams | None = None,
    evaluate: Callable[[int, int], Any] | None = None,
    told: bool = True,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Adapt to ``condition`` with M-BOA over a set of priors (APROL-style selection, module
    doc). ``told`` False: the start is not the told damage's prior (the likelihood alone
    decides). ``evaluate(k, j)`` walks prior k's elite j on the damaged robot (an object with
    ``r_gp``, ``speed``, ``status``). Returns (summary, history) as ``mboa_run.run_ite``; with
    more than one prior each row names its prior (``prior_map``, an index into the summary's
    ``priors``)."""
    if not priors:
        raise ValueError("a prior set needs at least one map")
    if condition.policy not in POLICIES:
        raise ValueError(f"policy: must be one of {', '.join(POLICIES)}, got {condition.policy!r}")
    setup = setup or Setup()
    params = params or IteParams()
    maps = [p.bmap for p in priors]

    def walk(k: int, j: int) -> MapEvaluation:
        return measured(score_gait(maps[k].gaits[j], condition, setup), setup)

    evaluate = evaluate or walk
    scale = max(float(np.max(m.r_gp)) for m in maps)
    if not scale > 0:
        raise ValueError("the maps' best r_GP must be positive to normalise performance")
    states = [initial_state(m.duty, m.r_gp / scale, params, seed) for m in maps]
    length = set_length(maps, params)
    start = start_prior(priors, condition) if told else None
    several = len(priors) > 1
    history: list[dict[str, Any]] = []
    best_r: float | None = None
    best: dict[str, Any] | None = None
    k = select(states, None, start, length)
    reason = stop_reason(states[k])
    while reason is None:
        bmap = maps[k]
        mu, sigma = posterior(states[k])
        j, states[k] = ask(states[k])
        out = evaluate(k, j)
        value = 0.0 if out.r_gp is None else out.r_gp / scale
        states[k], metrics = tell(states[k], j, value)
        for q in range(len(states)):
            if q != k:
                states[q], _ = observe(states[q], bmap.duty[j], value, trial=True)
        row = trial_row(
            j, int(bmap.cell[j]), bmap.duty[j], bmap.r_gp[j], mu[j] * scale, sigma[j] * scale, out
        )
        row["trial"] = states[k].trials
        if out.r_gp is not None and (best_r is None or out.r_gp > best_r):
            gait = gait_json(bmap.gaits[j], j, bmap, bmap.duty[j], "map")
            best_r, best = float(out.r_gp), {"trial": row["trial"], **gait, "speed": out.speed}
            if several:
                best["prior_map"] = priors[k].name
        row["best_r_gp"] = best_r
        row["max_predicted"] = metrics.max_predicted * scale
        if several:
            row["prior_map"] = k
        history.append(row)
        k = select(states, k, start, length)
        reason = stop_reason(states[k])
    intact = next((m for m, p in enumerate(priors) if p.damage == INTACT), 0)
    ref = maps[intact]
    state = states[k]
    speed = float(ref.speed[int(ref.best)])
    reference = (
        MAP_BEST
        if not several or priors[intact].damage == INTACT
        else f"best elite of {priors[intact].name} (the set holds no intact map)"
    )
    summary = adaptation_summary(
        condition, seed, state, reason, setup, best, best_r, speed, scale, history, reference
    )
    if several:
        summary |= {
            "priors": [p.name for p in priors],
            "prior_damage": [p.damage for p in priors],
            "start_prior": None if start is None else priors[start].name,
            "final_prior": priors[k].name,
            "log_likelihood": [log_likelihood(s, length) for s in states],
            "selection": "aprol",
        }
    return summary, history


# -- the prior set --------------------------------------------------------------------------
MANIFEST = "manifest.csv"
MANIFEST_COLUMNS = ("map", "damage", "lost", "episodes", "elites", "qd_score", "best_r_gp")


def prior_classes() -> tuple[tuple[int, ...], ...]:
    """The damage classes ``make priors`` builds a map for, as the legs lost: each single
    leg (0-5), then Mailer et al.'s S2-S4 (``FAILURE_CLASSES``) and their mirror images
    (``MIRROR``: left and right swapped), each class once."""
    from hexagait.model import FAILURE_CLASSES, MIRROR, N_LEGS

    classes: list[tuple[int, ...]] = [(leg,) for leg in range(N_LEGS)]
    for legs in FAILURE_CLASSES.values():
        for c in (tuple(sorted(legs)), tuple(sorted(MIRROR[leg] for leg in legs))):
            if c not in classes:
                classes.append(c)
    return tuple(classes)


def manifest_rows(directory: Path) -> list[dict[str, Any]]:
    """One row per map of the set in ``directory`` (its subdirectories' map.json, in the
    order of their names): its damage, episodes, elites, QD score (the search's when it was
    searched on other settings) and best r_GP."""
    rows = []
    for sub in sorted(p for p in Path(directory).iterdir() if (p / MAP_CSV).is_file()):
        side = json.loads((sub / "map.json").read_text())
        s = side["summary"]
        damage = s.get("damage") or {}
        best = s.get("best") or {}
        rows.append(
            {
                "map": sub.name,
                "damage": damage.get("spec", INTACT),
                "lost": "+".join(map(str, damage.get("lost", []))),
                "episodes": int(s["evaluations"]),
                "elites": int(s["elites"]),
                "qd_score": s.get("qd_score", s.get("search_qd_score")),
                "best_r_gp": best.get("r_gp"),
            }
        )
    return rows


def write_manifest(directory: Path) -> Path:
    """``manifest.csv`` of the prior set in ``directory`` (``manifest_rows``; an empty cell
    for a value not known, e.g. an unfinished map's judged best)."""
    import csv

    from hexagait.infra import atomic_open

    rows = manifest_rows(directory)
    if not rows:
        raise ValueError(f"{directory}: no map (a subdirectory holding {MAP_CSV}) in it")
    path = Path(directory) / MANIFEST
    with atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(MANIFEST_COLUMNS)
        for r in rows:
            w.writerow(["" if r[c] is None else r[c] for c in MANIFEST_COLUMNS])
    return path
