"""A study's evidence: every pair of its rows compared per scenario, Holm-adjusted over the study.

The rows of an amputation scenario are its methods' runs and, with replicates, the best of
each independent evolution (``files.method_rows``). Every pair of rows (the evolution's two
rows excepted: they share its first evolution's best) is compared on the scored runs' r_GP
by ``analysis.evidence.compare`` (A12 with its 95 % bootstrap interval, two-sided
Mann-Whitney U); the p-values of every pair of one study are then adjusted together
(Holm-Bonferroni) and each pair gets its verdict. The bootstrap of each cell is seeded by
the cell's name, so the same study gives the same numbers, byte for byte.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexagait.analysis import (
    Comparison,
    Interval,
    Verdict,
    compare,
    holm,
    iqm_ci,
    median_ci,
    runs_to_settle,
    seeded,
    verdict,
)
from hexagait.study.files import REPLICATE_BESTS, Run, method_order, method_rows
from hexagait.study.methods import UPPER_BOUND, by_role

#: Pairs of rows that are not compared: they share runs.
UNPAIRED = frozenset({frozenset({by_role(UPPER_BOUND), REPLICATE_BESTS})})


def scenario_order(tags: Iterable[str]) -> list[str]:
    """Scenario tags in the thesis's order (0, 4, 2), then the others."""
    return sorted(set(tags), key=lambda t: ("042".find(t[0]) if t else -1, t))


def score_rows(runs: Iterable[Run]) -> list[dict[str, Any]]:
    """Each amputation scenario's rows (``method_rows``) as plain records: scenario tag, row
    name (a method, or ``REPLICATE_BESTS``), r_GP (None: a failed run). A run may be in two
    rows (the first evolution's best is also the first replicate's best)."""
    runs = [r for r in runs if not r.damage]
    out = []
    for legs in sorted({r.legs for r in runs}):
        for name, members in method_rows(runs, legs).items():
            for r in members:
                out.append(
                    {"legs": r.scenario.tag, "method": name, "r_gp": r.r_gp if r.ok else None}
                )
    return out


def scores(rows: Iterable[Mapping[str, Any]], legs: str, method: str) -> np.ndarray:
    """The scored r_GP of one row of one scenario."""
    return np.array(
        [
            r["r_gp"]
            for r in rows
            if r["legs"] == legs and r["method"] == method and r["r_gp"] is not None
        ],
        dtype=float,
    )


def median_interval(values: np.ndarray, legs: str, row: str) -> Interval:
    """A row's median with its 95 % bootstrap interval, seeded by the cell's name: Table 1,
    Fig. 7's notches and the findings' medians show the same interval."""
    return median_ci(values, seeded(f"median {legs} {row}"))


def iqm_interval(values: np.ndarray, legs: str, row: str) -> Interval:
    """A row's interquartile mean with its 95 % bootstrap interval (seeded by the cell)."""
    return iqm_ci(values, seeded(f"iqm {legs} {row}"))


@dataclass(frozen=True)
class PairTest:
    """Row ``x`` against row ``y`` in one scenario: A12 = P(x > y) + ½ P(x = y), p and the
    Holm-adjusted p over the study's pairs."""

    legs: str
    x: str
    y: str
    n_x: int
    n_y: int
    comparison: Comparison
    p_holm: float

    @property
    def verdict(self) -> Verdict:
        """'holds' (x above y), 'reversed' or 'not settled' at the 5 % level, adjusted."""
        return verdict(self.comparison.a12, self.p_holm)


def _order(names: Iterable[str]) -> list[str]:
    names = set(names)
    known = method_order()
    return [m for m in known if m in names] + sorted(names - set(known))


def row_pairs(names: Sequence[str]) -> list[tuple[str, str]]:
    """The pairs of rows compared, (x, y) with x the later in ``method_order()``: (adapt,
    miguel), (evolve, miguel), (evolve, adapt), ..."""
    ordered = _order(names)
    return [
        (x, y)
        for j, x in enumerate(ordered)
        for y in ordered[:j]
        if frozenset({x, y}) not in UNPAIRED
    ]


def study_pairs(rows: Sequence[Mapping[str, Any]]) -> list[PairTest]:
    """Every pair of rows of every scenario of one study, Holm-adjusted together."""
    cells = []
    for legs in scenario_order(r["legs"] for r in rows):
        present = [m for m in {r["method"] for r in rows if r["legs"] == legs}]
        sample = {m: scores(rows, legs, m) for m in present}
        for x, y in row_pairs([m for m in present if len(sample[m])]):
            c = compare(sample[x], sample[y], seeded(f"a12 {legs} {x} {y}"))
            cells.append((legs, x, y, len(sample[x]), len(sample[y]), c))
    adjusted = holm([c[-1].p for c in cells])
    return [
        PairTest(legs, x, y, nx, ny, c, float(p))
        for (legs, x, y, nx, ny, c), p in zip(cells, adjusted, strict=True)
    ]


def find_pair(pairs: Iterable[PairTest], legs: str, x: str, y: str) -> PairTest | None:
    """The test of x against y in a scenario, if the study made it."""
    return next((p for p in pairs if (p.legs, p.x, p.y) == (legs, x, y)), None)


@dataclass(frozen=True)
class RunsToSettle:
    """A pair left not settled, and the runs per method that would settle it with 80 % power
    (``runs`` None: not within ``analysis.evidence.RUN_COUNTS``)."""

    test: PairTest
    factor: int
    runs: int | None
    power: float


def runs_to_settle_pairs(
    rows: Sequence[Mapping[str, Any]], pairs: Sequence[PairTest]
) -> list[RunsToSettle]:
    """For every pair left not settled: the fewest runs per method that give 80 % power at
    the 5 % level, by resampling the measured runs (a seeded bootstrap power simulation,
    ``analysis.evidence.runs_to_settle``). Holm's factor is the number of pairs left not
    settled: the settled pairs, whose p only shrinks with more runs, rank before them, so
    the first of them is multiplied by that many (the later by fewer: conservative)."""
    open_ = [t for t in pairs if t.verdict == "not settled"]
    out = []
    for t in open_:
        x, y = scores(rows, t.legs, t.x), scores(rows, t.legs, t.y)
        rng = seeded(f"power {t.legs} {t.x} {t.y}")
        n, reached = runs_to_settle(x, y, rng, factor=len(open_))
        out.append(RunsToSettle(t, len(open_), n, reached))
    return out


def policy_pairs(runs: Iterable[Run]) -> list[PairTest]:
    """The severity study's question at every damage point and method: is dropping the leg
    better than keeping it? x = '<method> drop', y = '<method> keep' (``legs`` holds the
    point's spec), A12 = P(drop > keep), Holm-adjusted over every point and method."""
    runs = [r for r in runs if r.damage]
    cells = []
    for spec in dict.fromkeys(r.damage for r in runs):
        for method in _order({r.method for r in runs if r.damage == spec}):
            sample = {
                policy: np.array(
                    [
                        r.r_gp
                        for r in runs
                        if r.damage == spec and r.method == method and r.policy == policy and r.ok
                    ]
                )
                for policy in ("drop", "keep")
            }
            if not (len(sample["drop"]) and len(sample["keep"])):
                continue
            c = compare(sample["drop"], sample["keep"], seeded(f"policy {spec} {method}"))
            x, y = f"{method} drop", f"{method} keep"
            cells.append((spec, x, y, len(sample["drop"]), len(sample["keep"]), c))
    adjusted = holm([c[-1].p for c in cells])
    return [
        PairTest(spec, x, y, nx, ny, c, float(p))
        for (spec, x, y, nx, ny, c), p in zip(cells, adjusted, strict=True)
    ]
