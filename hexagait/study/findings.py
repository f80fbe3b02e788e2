"""The thesis's findings (ch. 6), checked on a study's results: do they hold, here and now?

Each finding is a comparison of the methods' r_GP per scenario, made the same way for every
study, so that the same findings can be compared across conditions (ground friction, body
mass, physics step, reward normalisers: docs/robustness.md) or engines (docs/sim2sim.md):

* ``evolution_upper_bound``: the evolution's median beats both online methods' medians;
* ``evolution_beats_every_online_run``: even the evolution's worst of its best individuals beats
  every online run (the strong form);
* ``proposed_beats_competitor``: the proposed (coordination-rule) method's median beats the
  competitor's (the thesis found this for the front and hind legs but the opposite for the
  middle leg);
* ``proposed_half_spread``: the proposed method's standard deviation is at most half the
  competitor's;
* ``proposed_better_worst``: the proposed method's worst run beats the competitor's worst run.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from hexagait.study.files import Run

FINDINGS = (
    "evolution_upper_bound",
    "evolution_beats_every_online_run",
    "proposed_beats_competitor",
    "proposed_half_spread",
    "proposed_better_worst",
)
FINDING_TEXT = {
    "evolution_upper_bound": "evolution's median above both online methods'",
    "evolution_beats_every_online_run": "evolution's worst (of its best) above every online run",
    "proposed_beats_competitor": "proposed method's median above the competitor's",
    "proposed_half_spread": "proposed method's std at most half the competitor's",
    "proposed_better_worst": "proposed method's worst run above the competitor's worst",
}
#: What the thesis reported for each finding per scenario (legs 0, 4, 2), ch. 6.
THESIS = {
    "evolution_upper_bound": {"0": True, "4": True, "2": True},
    "evolution_beats_every_online_run": {"0": True, "4": True, "2": True},
    "proposed_beats_competitor": {"0": True, "4": False, "2": True},
    "proposed_half_spread": {"0": True, "4": True, "2": True},
    "proposed_better_worst": {"0": True, "4": True, "2": True},
}


def score_rows(runs: Iterable[Run]) -> list[dict[str, Any]]:
    """The fields the findings read of each run: scenario tag, method, r_GP (None: failed)."""
    return [
        {"legs": r.scenario.tag, "method": r.method, "r_gp": r.r_gp if r.ok else None} for r in runs
    ]


def _scores(rows: Iterable[Mapping[str, Any]], legs: str, method: str) -> np.ndarray:
    return np.array(
        [
            r["r_gp"]
            for r in rows
            if r["legs"] == legs and r["method"] == method and r["r_gp"] is not None
        ],
        dtype=float,
    )


def scenario_findings(rows: Sequence[Mapping[str, Any]], legs: str) -> dict[str, bool | None]:
    """Each finding for one scenario; None when a method it needs has no scored run.

    A failed run (no r_GP) counts as below every scored run for the worst-run findings."""
    adapt, miguel, evolve = (_scores(rows, legs, m) for m in ("adapt", "miguel", "evolve"))
    failed = {
        m: any(r["legs"] == legs and r["method"] == m and r["r_gp"] is None for r in rows)
        for m in ("adapt", "miguel")
    }
    out: dict[str, bool | None] = dict.fromkeys(FINDINGS)
    if len(evolve) and len(adapt) and len(miguel):
        online = np.concatenate([adapt, miguel])
        out["evolution_upper_bound"] = bool(
            np.median(evolve) > max(np.median(adapt), np.median(miguel))
        )
        out["evolution_beats_every_online_run"] = bool(evolve.min() > online.max())
    if len(adapt) and len(miguel):
        out["proposed_beats_competitor"] = bool(np.median(adapt) > np.median(miguel))
        out["proposed_half_spread"] = bool(adapt.std() <= 0.5 * miguel.std())
        worst_adapt = -np.inf if failed["adapt"] else adapt.min()
        worst_miguel = -np.inf if failed["miguel"] else miguel.min()
        out["proposed_better_worst"] = bool(worst_adapt > worst_miguel)
    return out


def study_findings(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, bool | None]]:
    """{finding: {scenario tag: holds?}} over the scenarios present in ``rows``."""
    scenarios = sorted({r["legs"] for r in rows}, key=lambda t: ("042".find(t[0]), t))
    per = {legs: scenario_findings(rows, legs) for legs in scenarios}
    return {f: {legs: per[legs][f] for legs in scenarios} for f in FINDINGS}


def medians(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float | None]]:
    """{scenario: {method: median r_GP}}."""
    out: dict[str, dict[str, float | None]] = {}
    for r in rows:
        out.setdefault(r["legs"], {})
    for legs in out:
        for method in sorted({r["method"] for r in rows}):
            s = _scores(rows, legs, method)
            out[legs][method] = float(np.median(s)) if len(s) else None
    return out


def _mark(value: bool | None) -> str:
    return "–" if value is None else ("yes" if value else "**no**")


def findings_table(studies: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A Markdown table: one row per finding and scenario, one column per study (and the
    thesis), 'yes' where the finding holds."""
    names = list(studies)
    found = {name: study_findings(rows) for name, rows in studies.items()}
    scenarios = sorted(
        {legs for f in found.values() for d in f.values() for legs in d},
        key=lambda t: ("042".find(t[0]), t),
    )
    head = "| finding | leg lost | thesis | " + " | ".join(names) + " |"
    lines = [head, "|" + " --- |" * (3 + len(names))]
    for f in FINDINGS:
        for legs in scenarios:
            cells = [_mark(found[n][f].get(legs)) for n in names]
            thesis = _mark(THESIS[f].get(legs))
            lines.append(f"| {FINDING_TEXT[f]} | {legs} | {thesis} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def medians_table(studies: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A Markdown table of median r_GP per scenario and method, one column per study."""
    names = list(studies)
    meds = {name: medians(rows) for name, rows in studies.items()}
    rows_out = []
    keys = sorted(
        {(legs, m) for d in meds.values() for legs, by in d.items() for m in by},
        key=lambda k: ("042".find(k[0][0]), k[0], k[1]),
    )
    for legs, method in keys:
        cells = []
        for n in names:
            v = meds[n].get(legs, {}).get(method)
            cells.append("–" if v is None else f"{v:.0f}")
        rows_out.append(f"| {legs} | {method} | " + " | ".join(cells) + " |")
    head = "| leg lost | method | " + " | ".join(names) + " |"
    return "\n".join([head, "|" + " --- |" * (2 + len(names)), *rows_out]) + "\n"
