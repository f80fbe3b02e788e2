"""r_GP reached within a budget of trials on the damaged robot, and the rules + IT&E hybrid
against the rule method and IT&E alone at each budget.

Within a budget of k trials a run's answer is the best gait it has by then: the rule method's
(``adapt``) is its own run's r_GP whatever k (it tries nothing); IT&E's the best of its first k
trials; the hybrid's (``ite+rules``) the best of its rule gait (observed at zero trials, or its
first trial) and its first k trials. A run that stopped before k keeps its answer (it stopped:
the robot walks that gait on). Each run's trials are its record's ``summary.history`` and, for
the hybrid, ``summary.known`` (the rule gait observed at zero trials).

``budget_pairs`` compares, per scenario and budget, the hybrid with each method alone (A12 and
two-sided Mann-Whitney U, ``analysis.evidence.compare``), Holm-adjusted over every comparison
of the study.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hexagait.analysis import compare, holm, seeded
from hexagait.model import Scenario
from hexagait.study.evidence import PairTest
from hexagait.study.files import (
    LoadedStudy,
    load_study,
    read_record,
    record_file,
    run_name,
)
from hexagait.study.methods import HYBRID, METHODS, by_role

#: The budgets reported: 1, 3 and 5 trials.
BUDGETS = (1, 3, 5)


def hybrid() -> str:
    """The hybrid's method name (the registry's role)."""
    return by_role(HYBRID)


def alone() -> tuple[str, ...]:
    """What the hybrid is compared with at every budget: the methods it combines."""
    return METHODS[hybrid()].combines


def _at(method: str, k: int) -> str:
    """A row's name at budget ``k``: the method's own for one that tries nothing (its value at
    zero trials holds at every budget), else 'method@k'."""
    return method if METHODS[method].online else f"{method}@{k}"


def _finite(values: Sequence[float | None]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(v)]


def reached(study: LoadedStudy, legs: tuple[int, ...], method: str, budget: int) -> np.ndarray:
    """Per run of ``method`` on the amputation scenario ``legs``: the best r_GP within
    ``budget`` trials (nan: nothing walked by then). Raises ValueError for a method with no
    runs there."""
    if budget < 0:
        raise ValueError(f"budget: must be at least 0 trials, got {budget}")
    root = study.root
    runs = sorted((r for r in study.runs if r.method == method and not r.damage and r.legs == legs),
                  key=lambda r: r.run)  # fmt: skip
    if not runs:
        raise ValueError(f"no {method} runs for legs {Scenario(legs).tag!r} in {root}")
    if method in METHODS and METHODS[method].online:  # tries nothing: its r_GP at any budget
        return np.array([r.r_gp if r.ok else math.nan for r in runs], dtype=float)
    out = []
    for r in runs:
        summary = read_record(record_file(root, run_name(method, r.scenario, r.run)))["summary"]
        tried = [h["r_gp"] for h in summary["history"][:budget]]
        known = [h["r_gp"] for h in summary.get("known", ())]
        best = _finite(tried + known)
        out.append(max(best) if best else math.nan)
    return np.array(out, dtype=float)


def budget_pairs(study: LoadedStudy | Path, budgets: Sequence[int] = BUDGETS) -> list[PairTest]:
    """The hybrid against each method alone, per scenario with hybrid runs and per budget:
    ``PairTest`` with ``x`` 'ite+rules@k' and ``y`` 'adapt' or 'ite@k', Holm over all.
    ``study``: a loaded study or its directory."""
    if not isinstance(study, LoadedStudy):
        study = load_study(study)
    both = hybrid()
    scenarios = [s for s in study.scenarios() if study.select(s, both)]
    cells = []
    for legs in scenarios:
        for k in budgets:
            values_x = reached(study, legs, both, k)
            for other in alone():
                if not study.select(legs, other):
                    continue
                y = _at(other, k)
                values = reached(study, legs, other, k)
                tag = Scenario(legs).tag
                c = compare(values_x, values, seeded(f"budget {tag} {both}@{k} {y}"))
                cells.append((tag, f"{both}@{k}", y, values_x, values, c))
    p_holm = holm([c.p for *_, c in cells]) if cells else np.array([])
    return [
        PairTest(tag, x, y, int(np.isfinite(a).sum()), int(np.isfinite(b).sum()), c, float(p))
        for (tag, x, y, a, b, c), p in zip(cells, p_holm, strict=True)
    ]


def budget_table(
    study: LoadedStudy, pairs: Sequence[PairTest], budgets: Sequence[int] = BUDGETS
) -> str:
    """A Markdown table: per scenario and budget, the medians reached by the hybrid, the rule
    method and IT&E, and the hybrid's A12 [95 % CI] and Holm p against each (``pairs``, the
    study's ``budget_pairs`` at the same ``budgets``)."""
    by_cell = {(t.legs, t.x, t.y): t for t in pairs}
    lines = [
        "| legs | trials | rules + IT&E | rules | IT&E | A12 vs rules [95 % CI], Holm p "
        "| A12 vs IT&E [95 % CI], Holm p |",
        "| :--- | ---: | ---: | ---: | ---: | :--- | :--- |",
    ]
    both = hybrid()
    for legs in [s for s in study.scenarios() if study.select(s, both)]:
        tag = Scenario(legs).tag
        for k in budgets:
            med = [
                float(np.nanmedian(reached(study, legs, m, k))) if study.select(legs, m) else None
                for m in (both, *alone())
            ]
            cells = []
            for other in alone():
                t = by_cell.get((tag, f"{both}@{k}", _at(other, k)))
                if t is None:
                    cells.append("–")
                    continue
                a = t.comparison.a12
                cells.append(
                    f"{a.point:.2f} [{a.low:.2f}, {a.high:.2f}], {t.p_holm:.2g} ({t.verdict})"
                )
            values = " | ".join("–" if m is None else f"{m:.0f}" for m in med)
            lines.append(f"| {tag} | {k} | {values} | {' | '.join(cells)} |")
    return "\n".join(lines) + "\n"
