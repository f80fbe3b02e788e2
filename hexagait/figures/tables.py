"""Table 1 (table1.md, table1.csv), Table 1 by reward term (table1_terms.md) and every pair
of Table 1's rows compared (table1_pairs.md, table1_pairs.csv).

The statistics come from :func:`hexagait.analysis.stats.statistics` (std: ddof = 0), the
intervals and tests from :mod:`hexagait.study.evidence` (95 % percentile bootstrap, A12,
Mann-Whitney U, Holm over the study's pairs)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from hexagait.analysis import statistics
from hexagait.figures.common import method_label
from hexagait.infra import write_text
from hexagait.model import RULE_POLICIES, Scenario
from hexagait.sim import TERM_NAMES
from hexagait.study import (
    LoadedStudy,
    NoData,
    PairTest,
    Run,
    iqm_interval,
    median_interval,
    score_rows,
    study_pairs,
)

TABLE_COLUMNS = (
    "legs",
    "method",
    "n",
    "failed",
    "min",
    "max",
    "median",
    "mean",
    "std_ddof0",
    "trials_median",
    # appended: the median's and the interquartile mean's 95 % bootstrap intervals
    "median_low",
    "median_high",
    "iqm",
    "iqm_low",
    "iqm_high",
)
#: Table 1 of a study with damage points (``hexagait experiment`` with damage): a damage column (the
#: canonical spec and the policy) after the legs; a study without keeps ``TABLE_COLUMNS``.
DAMAGE_TABLE_COLUMNS = ("legs", "damage", "policy") + TABLE_COLUMNS[1:]
#: Table 1's statistic columns and the keys of ``statistics`` they show.
_STATISTICS = {"min": "min", "max": "max", "median": "median", "mean": "mean", "std_ddof0": "std"}


#: table1_pairs.csv's columns: the pair (x against y) in a scenario, A12 = P(x > y) + ½ P(x = y)
#: with its 95 % interval, the two-sided Mann-Whitney U p, Holm's adjusted p, the verdict.
PAIR_COLUMNS = (
    "legs",
    "x",
    "y",
    "n_x",
    "n_y",
    "a12",
    "a12_low",
    "a12_high",
    "p",
    "p_holm",
    "verdict",
)


def _stats_row(runs: list[Run], cell: str, **head: object) -> dict[str, object]:
    """One row of Table 1; ``cell`` names it for the seeds of its bootstraps."""
    scored = [r.r_gp for r in runs if r.ok]
    st = statistics(scored)
    row: dict[str, object] = {**head, "n": len(scored), "failed": len(runs) - len(scored)}
    row.update({column: st[key] for column, key in _STATISTICS.items()})
    trials = [r.trials for r in runs if np.isfinite(r.trials)]  # nan: not recorded
    row["trials_median"] = float(np.median(trials)) if trials else None
    values = np.asarray(scored, float)
    for name, interval in (
        ("median", median_interval(values, cell, str(head["method"]))),
        ("iqm", iqm_interval(values, cell, str(head["method"]))),
    ):
        ok = bool(len(values))
        if name == "iqm":
            row["iqm"] = interval.point if ok else None
        row[f"{name}_low"] = interval.low if ok else None
        row[f"{name}_high"] = interval.high if ok else None
    return row


def table1_rows(study: LoadedStudy) -> list[dict[str, object]]:
    """Per scenario (0, 4, 2, then others) and row (Miguel, proposed, evolution, with
    replicates the best of each evolution, IT&E): the statistics of r_GP over the scored runs,
    the median's and the IQM's 95 % intervals; failed runs are only counted. Then, in a study
    with damage points, each point and policy (its rows carry ``damage`` and ``policy``)."""
    out = []
    for legs in study.scenarios():
        tag = Scenario(legs).tag
        for m, runs in study.rows(legs).items():
            out.append(_stats_row(runs, tag, legs=tag, method=m))
    for spec in study.damage_points():
        for policy in RULE_POLICIES:
            for m in study.methods():
                runs = study.select_damage(spec, policy, m)
                if runs:
                    tag = runs[0].scenario.tag
                    cell = f"{tag} {spec} {policy}"
                    row = _stats_row(runs, cell, legs=tag, damage=spec, policy=policy, method=m)
                    out.append(row)
    if not out:
        raise NoData("results.csv has no runs")
    return out


def write_table1(study: LoadedStudy, out: Path) -> list[Path]:
    """Table 1 as table1.md (Markdown) and table1.csv."""
    rows = table1_rows(study)
    damaged = any(row.get("damage") for row in rows)
    columns = DAMAGE_TABLE_COLUMNS if damaged else TABLE_COLUMNS
    lines = [
        "# Table 1: r_GP per amputated leg and method",
        "",
        "n: scored runs; failed: runs that tipped over or blew up (not in the statistics);",
        "std: population standard deviation (NumPy's default, ddof = 0); trials: median over",
        "the runs of the trials spent on the damaged robot (candidate gaits walked there: 0 for",
        "the proposed method and Miguel, the evaluations of the evolution, IT&E's trials).",
        "Intervals: 95 % percentile bootstrap (9999 resamples, seeded per cell); IQM: the mean",
        "of the middle 50 % of the runs. The evolution's row is the best individuals of its",
        "first evolution (the thesis's protocol); 'best of each evolution' is one value per",
        "independent evolution (the study's `replicates`): the spread of the upper bound.",
        "",
        "| amputated leg | "
        + ("damage | " if damaged else "")
        + "method | n | failed | min | max | median | median 95 % CI | IQM [95 % CI] | mean "
        + "| std (ddof=0) | trials on the damaged robot |",
        "| :--- | " + (":--- | " if damaged else "") + ":--- |" + " ---: |" * 10,
    ]
    previous = None
    for row in rows:
        scenario = Scenario.from_tag(str(row["legs"])).table_label
        group = (row["legs"], row.get("damage"), row.get("policy"))
        cells = [scenario if group != previous else ""]
        if damaged:
            label = f"{row['damage']}, {row['policy']}" if row.get("damage") else "–"
            cells.append(label if group != previous else "")
        previous = group
        cells += [method_label(str(row["method"])), str(row["n"]), str(row["failed"])]
        cells += ["–" if row[k] is None else f"{row[k]:.1f}" for k in ("min", "max", "median")]
        cells.append(_interval_text(row, "median_low", "median_high"))
        iqm = row["iqm"]
        interval = _interval_text(row, "iqm_low", "iqm_high")
        cells.append("–" if not isinstance(iqm, float) else f"{iqm:.1f} {interval}")
        cells += ["–" if row[k] is None else f"{row[k]:.1f}" for k in ("mean", "std_ddof0")]
        trials = row["trials_median"]
        cells.append("–" if trials is None else f"{trials:g}")
        lines.append("| " + " | ".join(cells) + " |")
    md = write_text(Path(out) / "table1.md", "\n".join(lines) + "\n")
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        values = [row.get(k, "") for k in columns]
        writer.writerow(
            ["" if v is None else (repr(v) if isinstance(v, float) else v) for v in values]
        )
    table = write_text(Path(out) / "table1.csv", buf.getvalue())
    return [md, table]


def _interval_text(row: dict[str, object], low: str, high: str) -> str:
    lo, hi = row[low], row[high]
    if not isinstance(lo, float) or not isinstance(hi, float):
        return "–"
    return f"[{lo:.1f}, {hi:.1f}]"


def pair_rows(study: LoadedStudy) -> list[PairTest]:
    """Every pair of Table 1's rows per scenario, Holm-adjusted over the study (NoData: no
    scenario has two rows with scored runs)."""
    pairs = study_pairs(score_rows(study.runs))
    if not pairs:
        raise NoData("no scenario has two methods with scored runs to compare")
    return pairs


def write_table1_pairs(study: LoadedStudy, out: Path) -> list[Path]:
    """table1_pairs.md and table1_pairs.csv (``PAIR_COLUMNS``): every pair of rows per
    scenario, A12 = P(x > y) + ½ P(x = y) with its 95 % interval, the two-sided Mann-Whitney
    U p, the Holm-adjusted p over every pair of the study, and the verdict."""
    pairs = pair_rows(study)
    lines = [
        "# Table 1, pair by pair: A12, Mann-Whitney U, Holm",
        "",
        "A12 = P(x > y) + ½ P(x = y) over the scored runs' r_GP (0.5: no effect; 1: every run",
        "of x above every run of y) with its 95 % percentile-bootstrap interval; p: two-sided",
        f"Mann-Whitney U; Holm p: adjusted over all {len(pairs)} pairs of this study. Verdict:",
        "x above y **holds** or is **reversed** when Holm p < 0.05, else **not settled**.",
        "",
        "| amputated leg | x | y | n (x, y) | A12 [95 % CI] | p | Holm p | verdict |",
        "| :--- | :--- | :--- | ---: | ---: | ---: | ---: | :--- |",
    ]
    previous = None
    for t in pairs:
        label = Scenario.from_tag(t.legs).table_label if t.legs != previous else ""
        previous = t.legs
        a = t.comparison.a12
        word = t.verdict if t.verdict == "holds" else f"**{t.verdict}**"
        lines.append(
            f"| {label} | {method_label(t.x)} | {method_label(t.y)} | {t.n_x}, {t.n_y} | "
            f"{a.point:.2f} [{a.low:.2f}, {a.high:.2f}] | {t.comparison.p:.2g} | "
            f"{t.p_holm:.2g} | {word} |"
        )
    md = write_text(Path(out) / "table1_pairs.md", "\n".join(lines) + "\n")
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(PAIR_COLUMNS)
    for t in pairs:
        a = t.comparison.a12
        values: tuple[object, ...] = (t.legs, t.x, t.y, t.n_x, t.n_y, a.point, a.low, a.high)
        values += (t.comparison.p, t.p_holm, t.verdict)
        writer.writerow([repr(v) if isinstance(v, float) else v for v in values])
    table = write_text(Path(out) / "table1_pairs.csv", buf.getvalue())
    return [md, table]


def write_table1_terms(study: LoadedStudy, out: Path) -> Path:
    """Table 1 by reward term as table1_terms.md: per scenario and method, the median over the
    scored runs of each term's contribution to r_GP (the terms add up to r_GP run by run, so
    the medians need not add up to the median r_GP)."""
    head = " | ".join(f"{n} (r{j + 1})" for j, n in enumerate(TERM_NAMES))
    lines = [
        "# Table 1 by reward term: median contribution to r_GP",
        "",
        "Each term's contribution is r_GP of that weighted term alone (thesis eq. 33 split into",
        "its five terms); per run they add up to r_GP. n: scored runs with recorded terms.",
        "",
        f"| amputated leg | method | n | median r_GP | {head} |",
        "| :--- | :--- | ---: | ---: |" + " ---: |" * len(TERM_NAMES),
    ]
    previous = None
    count = 0
    for legs in study.scenarios():
        for m in study.methods(legs):
            runs = [r for r in study.select(legs, m) if r.ok and np.all(np.isfinite(r.terms))]
            if not runs:
                continue
            count += 1
            terms = np.array([r.terms for r in runs])
            tag = Scenario(legs).tag
            scenario = Scenario(legs).table_label
            cells = [scenario if tag != previous else "", method_label(m), str(len(runs))]
            previous = tag
            cells.append(f"{np.median([r.r_gp for r in runs]):.1f}")
            cells += [f"{v:.1f}" for v in np.median(terms, axis=0)]
            lines.append("| " + " | ".join(cells) + " |")
    if not count:
        raise NoData("results.csv has no reward terms (written before they were recorded)")
    return write_text(Path(out) / "table1_terms.md", "\n".join(lines) + "\n")
