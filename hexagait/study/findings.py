"""The thesis's findings (ch. 6), checked on a study's results: do they hold, here and now?

Each finding is a comparison of the methods' r_GP per scenario, made the same way for every
study, so that the same findings can be compared across conditions (ground friction, body
mass, physics step, reward normalisers: docs/robustness.md) or engines (docs/sim2sim.md).
Each gets a verdict of its own (``study.evidence``: A12, two-sided Mann-Whitney U, Holm over
every pair of rows the study compares):

* ``evolution_upper_bound``: the evolution (its first evolution's best, the thesis's row)
  above both online methods: **holds** when both pairs hold, **reversed** when either is
  reversed, else **not settled**; A12 and the adjusted p of the weaker pair;
* ``replicates_upper_bound``: the same for the best of each independent evolution
  (the study's ``replicates``): the upper bound's spread;
* ``evolution_beats_every_online_run``: even the evolution's worst (of its best) individual
  beats every online run: an extreme, reported with no test (yes / no);
* ``proposed_beats_competitor``: the proposed (coordination-rule) method above the
  competitor (the thesis found this for the front and hind legs but the opposite for the
  middle leg);
* ``proposed_half_spread``: the proposed method's standard deviation at most half the
  competitor's, judged by the 95 % bootstrap interval of the ratio of the stds: holds when
  the interval lies at or below ½, reversed when it lies above;
* ``proposed_better_worst``: the proposed method's worst run above the competitor's worst run:
  an extreme, reported with no test (a failed run counts as below every scored run).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexagait.analysis import (
    NAN_INTERVAL,
    RUN_COUNTS,
    Interval,
    interval_verdict,
    seeded,
    std_ratio_ci,
)
from hexagait.study.evidence import (
    PairTest,
    find_pair,
    median_interval,
    policy_pairs,
    runs_to_settle_pairs,
    scenario_order,
    scores,
    study_pairs,
)
from hexagait.study.files import REPLICATE_BESTS, Run, method_order
from hexagait.study.methods import COMPETITOR, RULES, UPPER_BOUND, by_role

FINDINGS = (
    "evolution_upper_bound",
    "replicates_upper_bound",
    "evolution_beats_every_online_run",
    "proposed_beats_competitor",
    "proposed_half_spread",
    "proposed_better_worst",
)
FINDING_TEXT = {
    "evolution_upper_bound": "evolution above both online methods",
    "replicates_upper_bound": "each evolution's best (replicates) above both online methods",
    "evolution_beats_every_online_run": "evolution's worst (of its best) above every online run",
    "proposed_beats_competitor": "proposed method above the competitor",
    "proposed_half_spread": "proposed method's std at most half the competitor's",
    "proposed_better_worst": "proposed method's worst run above the competitor's worst",
}
#: What the thesis reported for each finding per scenario (legs 0, 4, 2), ch. 6 (it ran one
#: evolution per scenario: no replicates).
THESIS: dict[str, dict[str, bool]] = {
    "evolution_upper_bound": {"0": True, "4": True, "2": True},
    "replicates_upper_bound": {},
    "evolution_beats_every_online_run": {"0": True, "4": True, "2": True},
    "proposed_beats_competitor": {"0": True, "4": False, "2": True},
    "proposed_half_spread": {"0": True, "4": True, "2": True},
    "proposed_better_worst": {"0": True, "4": True, "2": True},
}


@dataclass(frozen=True)
class Judgement:
    """One finding in one scenario.

    ``verdict``: 'holds', 'reversed' or 'not settled' for a tested finding, 'yes' or 'no' for
    an extreme. ``effect``: A12 with its interval (the weaker pair of a two-pair finding), the
    std ratio with its interval (the spread finding) or None (an extreme); ``p_holm`` the
    adjusted p of a tested pair; ``extremes`` the two values an extreme finding compares."""

    verdict: str
    effect: Interval | None = None
    p_holm: float | None = None
    extremes: tuple[float, float] | None = None

    @property
    def holds(self) -> bool:
        return self.verdict in ("holds", "yes")

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verdict": self.verdict}
        if self.effect is not None:
            out["effect"] = [self.effect.point, self.effect.low, self.effect.high]
        if self.p_holm is not None:
            out["p_holm"] = self.p_holm
        if self.extremes is not None:  # a failed run (-inf) as null
            out["extremes"] = [v if math.isfinite(v) else None for v in self.extremes]
        return out


def _pair(test: PairTest) -> Judgement:
    return Judgement(test.verdict, test.comparison.a12, test.p_holm)


def _both(tests: Sequence[PairTest | None]) -> Judgement | None:
    """Row x above two rows: holds when both pairs hold, reversed when either is reversed;
    the effect and p of the weaker pair (the smaller A12)."""
    if any(t is None for t in tests):
        return None
    done = [t for t in tests if t is not None]
    weaker = min(done, key=lambda t: t.comparison.a12.point)
    verdicts = {t.verdict for t in done}
    word = (
        "reversed"
        if "reversed" in verdicts
        else ("holds" if verdicts == {"holds"} else "not settled")
    )
    return Judgement(word, weaker.comparison.a12, weaker.p_holm)


def scenario_findings(
    rows: Sequence[Mapping[str, Any]], legs: str, pairs: Sequence[PairTest] | None = None
) -> dict[str, Judgement | None]:
    """Each finding for one scenario; None when a row it needs has no scored run. ``pairs``:
    the study's pair tests (``study_pairs(rows)`` when not given)."""
    pairs = study_pairs(rows) if pairs is None else pairs
    # the proposed method, its competitor and the upper bound: the registry's roles
    rules, competitor, bound = (by_role(r) for r in (RULES, COMPETITOR, UPPER_BOUND))
    adapt, miguel, evolve = (scores(rows, legs, m) for m in (rules, competitor, bound))
    failed = {
        m: any(r["legs"] == legs and r["method"] == m and r["r_gp"] is None for r in rows)
        for m in (rules, competitor)
    }
    out: dict[str, Judgement | None] = dict.fromkeys(FINDINGS)
    for finding, row in (
        ("evolution_upper_bound", bound),
        ("replicates_upper_bound", REPLICATE_BESTS),
    ):
        out[finding] = _both([find_pair(pairs, legs, row, m) for m in (rules, competitor)])
    if len(evolve) and len(adapt) and len(miguel):
        online = float(np.concatenate([adapt, miguel]).max())
        worst = float(evolve.min())
        out["evolution_beats_every_online_run"] = Judgement(
            "yes" if worst > online else "no", extremes=(worst, online)
        )
    test = find_pair(pairs, legs, rules, competitor)
    if test is not None:
        out["proposed_beats_competitor"] = _pair(test)
    if len(adapt) and len(miguel):
        ratio = std_ratio_ci(adapt, miguel, seeded(f"std ratio {legs} {rules} {competitor}"))
        if math.isnan(ratio.point):
            ratio = NAN_INTERVAL
        out["proposed_half_spread"] = Judgement(interval_verdict(ratio, 0.5), ratio)
        worst_adapt = -math.inf if failed[rules] else float(adapt.min())
        worst_miguel = -math.inf if failed[competitor] else float(miguel.min())
        out["proposed_better_worst"] = Judgement(
            "yes" if worst_adapt > worst_miguel else "no", extremes=(worst_adapt, worst_miguel)
        )
    return out


def study_findings(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Judgement | None]]:
    """{finding: {scenario tag: judgement}} over the scenarios present in ``rows``."""
    pairs = study_pairs(rows)
    scenarios = scenario_order(r["legs"] for r in rows)
    per = {legs: scenario_findings(rows, legs, pairs) for legs in scenarios}
    return {f: {legs: per[legs][f] for legs in scenarios} for f in FINDINGS}


def medians(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Interval | None]]:
    """{scenario: {row: median r_GP with its 95 % bootstrap interval}}."""
    out: dict[str, dict[str, Interval | None]] = {}
    names = sorted({r["method"] for r in rows})
    for legs in scenario_order(r["legs"] for r in rows):
        out[legs] = {}
        for method in names:
            s = scores(rows, legs, method)
            out[legs][method] = median_interval(s, legs, method) if len(s) else None
    return out


def _number(x: float) -> str:
    return f"{x:.0f}" if math.isfinite(x) else ("failed" if x < 0 else "–")


def _cell(j: Judgement | None) -> str:
    """A table cell: the verdict (reversed and 'no' in bold) and its evidence."""
    if j is None:
        return "–"
    word = f"**{j.verdict}**" if j.verdict in ("reversed", "no") else j.verdict
    if j.extremes is not None:
        return f"{word} ({_number(j.extremes[0])} vs {_number(j.extremes[1])})"
    if j.effect is None or math.isnan(j.effect.point):
        return word
    e = j.effect
    if j.p_holm is None:  # the spread: the ratio and its interval
        return f"{word} (ratio {e.point:.2f} [{e.low:.2f}, {e.high:.2f}])"
    return f"{word} (A12 {e.point:.2f} [{e.low:.2f}, {e.high:.2f}], p {j.p_holm:.2g})"


def _mark(value: bool | None) -> str:
    return "–" if value is None else ("yes" if value else "**no**")


def findings_table(studies: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A Markdown table: one row per finding and scenario, one column per study (and the
    thesis's yes / no): each cell the verdict with its A12 [95 % interval] and Holm-adjusted
    p, the std ratio [interval], or the two extremes compared."""
    names = list(studies)
    found = {name: study_findings(rows) for name, rows in studies.items()}
    scenarios = scenario_order(legs for f in found.values() for d in f.values() for legs in d)
    head = "| finding | leg lost | thesis | " + " | ".join(names) + " |"
    lines = [head, "|" + " --- |" * (3 + len(names))]
    for f in FINDINGS:
        if all(found[n][f].get(legs) is None for n in names for legs in scenarios):
            continue  # e.g. no study has replicates
        for legs in scenarios:
            cells = [_cell(found[n][f].get(legs)) for n in names]
            thesis = _mark(THESIS[f].get(legs))
            lines.append(f"| {FINDING_TEXT[f]} | {legs} | {thesis} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def medians_table(studies: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A Markdown table of median r_GP [95 % bootstrap interval] per scenario and row, one
    column per study."""
    names = list(studies)
    meds = {name: medians(rows) for name, rows in studies.items()}
    order = {m: i for i, m in enumerate(method_order())}  # Table 1's
    keys = sorted(
        {(legs, m) for d in meds.values() for legs, by in d.items() for m, v in by.items() if v},
        key=lambda k: ("042".find(k[0][0]), k[0], order.get(k[1], len(order)), k[1]),
    )
    rows_out = []
    for legs, method in keys:
        cells = []
        for n in names:
            v = meds[n].get(legs, {}).get(method)
            cells.append("–" if v is None else f"{v.point:.0f} [{v.low:.0f}, {v.high:.0f}]")
        rows_out.append(f"| {legs} | {method} | " + " | ".join(cells) + " |")
    head = "| leg lost | method | " + " | ".join(names) + " |"
    return "\n".join([head, "|" + " --- |" * (2 + len(names)), *rows_out]) + "\n"


def holding(found: Mapping[str, Mapping[str, Judgement | None]]) -> dict[str, dict[str, Any]]:
    """The findings as plain data (the command's JSON output): each judgement's ``as_dict``
    or None."""
    return {
        f: {legs: (j.as_dict() if j is not None else None) for legs, j in by.items()}
        for f, by in found.items()
    }


def settle_table(studies: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """A Markdown table: per study, every pair of rows left not settled and the runs per
    method that would settle it with 80 % power (``study.evidence.runs_to_settle_pairs``)."""
    lines = [
        "| study | leg lost | x | y | A12 | Holm p | runs per method for 80 % power | "
        "power there | Holm factor |",
        "|" + " --- |" * 9,
    ]
    for name, rows in studies.items():
        for s in runs_to_settle_pairs(rows, study_pairs(rows)):
            t = s.test
            runs = f"{s.runs}" if s.runs is not None else f"> {RUN_COUNTS[-1]}"
            lines.append(
                f"| {name} | {t.legs} | {t.x} | {t.y} | {t.comparison.a12.point:.2f} | "
                f"{t.p_holm:.2g} | {runs} | {s.power:.2f} | {s.factor} |"
            )
    return "\n".join(lines) + "\n"


def policy_table(runs: Sequence[Run]) -> str:
    """A Markdown table of a severity study: at each damage point and method, dropping the
    leg against keeping it (``study.evidence.policy_pairs``); '' without damage points."""
    tests = policy_pairs(runs)
    if not tests:
        return ""
    lines = [
        f"Drop against keep at each damage point: A12 = P(drop > keep) [95 % interval], "
        f"two-sided Mann-Whitney U, Holm over all {len(tests)} points and methods; "
        "'holds': dropping is better, 'reversed': keeping is.",
        "",
        "| damage | method | n (drop, keep) | A12 [95 % CI] | p | Holm p | drop better? |",
        "|" + " --- |" * 7,
    ]
    for t in tests:
        a = t.comparison.a12
        word = t.verdict if t.verdict == "holds" else f"**{t.verdict}**"
        lines.append(
            f"| {t.legs} | {t.x.split()[0]} | {t.n_x}, {t.n_y} | {a.point:.2f} "
            f"[{a.low:.2f}, {a.high:.2f}] | {t.comparison.p:.2g} | {t.p_holm:.2g} | {word} |"
        )
    return "\n".join(lines) + "\n"
