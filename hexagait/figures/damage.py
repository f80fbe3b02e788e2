"""The severity study's figures (``hexagait experiment`` with damage): one per damaged site
(a ladder).

Per ladder, two panels against the ladder's value (severity rising to the right): (a) r_GP
of each method under keep (solid), drop (dashed) and, for the rule method, limp (dash-dot),
the median with its interquartile band;
(b) the median forward speed as a percentage of the intact robot's, where *intact* is the
intact tripod's speed in the study's reference log (``reference/tripod.csv``: the same
denominator for every method and ladder, also for ladders without an identity point).
A dotted vertical line of the method's colour marks where drop overtakes keep
(``analysis.damage.crossing``). ``write_damage_table`` writes the drop-vs-keep table
(damage.md) with those crossings, limp's column and where limp beats both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes

from hexagait.analysis import (
    Crossing,
    Interval,
    LimpComparison,
    Spread,
    compare_limp,
    crossing,
    percent_of,
    seeded,
    spread,
)
from hexagait.figures.common import fig_path, method_colour, method_label, new_figure, save
from hexagait.infra import write_text
from hexagait.model import ITERATIONS_PER_MC, LIMP, RULE_POLICIES, Damage
from hexagait.sim import RAW_COLUMNS, SCORE_CYCLES
from hexagait.study import METHODS, LoadedStudy, NoData

#: What the ladder's value means, per kind (its axis label) and whether a smaller value is
#: the worse damage (the axis is then inverted, so that severity rises to the right).
VALUE_LABELS = {
    "weak": ("stall torque kept, fraction F", True),
    "slow": ("no-load speed kept, fraction F", True),
    "short": ("tibia length kept, fraction F", True),
    "locked": ("angle the joint is held at (rad)", False),
}
POLICY_STYLES = {"keep": "-", "drop": "--", "limp": "-."}
#: The intact tripod's raw forward term in a reference log (``r1`` in logs written before
#: the terms were named).
_FORWARD_COLUMNS = (RAW_COLUMNS[0], "r1")


@dataclass(frozen=True)
class Ladder:
    """One damaged site's points in the study, with each method's runs per policy."""

    site: str  # 'weak:4'
    kind: str
    specs: tuple[str, ...]  # each point's canonical spec, in results.csv's order
    values: np.ndarray  # each point's value (F or the angle)
    methods: tuple[str, ...]

    @property
    def name(self) -> str:
        """The figure's file stem: 'damage_weak4', 'damage_locked2.cf'."""
        return "damage_" + self.site.replace(":", "").replace("+", "_")


def ladders(study: LoadedStudy) -> list[Ladder]:
    """The study's damage points grouped by site, in results.csv's order."""
    by_site: dict[str, list[Damage]] = {}
    for spec in study.damage_points():
        d = Damage.parse([spec])
        by_site.setdefault(d.site, []).append(d)
    out = []
    for site, points in by_site.items():
        specs = tuple(d.spec for d in points)
        methods = tuple(
            m
            for m in study.methods()
            if any(r.method == m for r in study.runs if r.damage in specs)
        )
        values = np.array([math.nan if d.severity is None else d.severity for d in points])
        out.append(Ladder(site, points[0].injuries[0].kind, specs, values, methods))
    if not out:
        raise NoData(
            "results.csv has no damage points (run a severity study: experiment with damage)"
        )
    return out


def values_of(
    study: LoadedStudy, ladder: Ladder, method: str, policy: str, column: str = "r_gp"
) -> list[list[float]]:
    """Per point of the ladder: the scored runs' ``column`` (r_gp or speed)."""
    return [
        [float(getattr(r, column)) for r in study.select_damage(spec, policy, method, True)]
        for spec in ladder.specs
    ]


def policies_run(study: LoadedStudy, ladder: Ladder, method: str) -> tuple[str, ...]:
    """The policies ``method`` has runs under at some point of the ladder (limp: adapt's)."""
    return tuple(
        p
        for p in RULE_POLICIES
        if any(study.select_damage(spec, p, method) for spec in ladder.specs)
    )


def intact_speed(study: LoadedStudy) -> float:
    """The intact tripod's forward speed (m per MC) over its scored window; nan if absent."""
    log = study.references.get("tripod")
    if log is None:
        return math.nan
    column = next((c for c in _FORWARD_COLUMNS if c in log), None)
    if column is None:
        return math.nan
    window = np.isfinite(log["r_cum"])
    if window.sum() < SCORE_CYCLES * ITERATIONS_PER_MC:
        return math.nan
    return float(np.sum(log[column][window]) / SCORE_CYCLES)


def crossings(study: LoadedStudy, ladder: Ladder) -> dict[str, Crossing]:
    """Per method: where drop's median r_GP overtakes keep's along the ladder."""
    out = {}
    for m in ladder.methods:
        keep = spread(values_of(study, ladder, m, "keep")).median
        drop = spread(values_of(study, ladder, m, "drop")).median
        out[m] = crossing(ladder.values, keep, drop)
    return out


def _axis(ax: Axes, ladder: Ladder) -> None:
    label, inverted = VALUE_LABELS.get(ladder.kind, ("value", False))
    ax.set_xlabel(label + (" (damage worse →)" if inverted else ""))
    ax.set_xticks(ladder.values)
    if inverted and not ax.xaxis_inverted():
        ax.invert_xaxis()


def draw_severity(
    ax: Axes,
    ladder: Ladder,
    by_method: dict[str, dict[str, Spread]],
    ylabel: str,
    marks: dict[str, Crossing] | None = None,
) -> None:
    """Median and band of each method and policy against the ladder's value; ``marks``:
    the crossing of each method, drawn as a dotted vertical line."""
    x = ladder.values
    for m, by_policy in by_method.items():
        colour = method_colour(m)
        for policy, s in by_policy.items():
            ax.plot(
                x,
                s.median,
                POLICY_STYLES[policy],
                marker="o",
                ms=4,
                color=colour,
                lw=1.6,
                label=f"{method_label(m)}, {policy}",
            )
            ax.fill_between(x, s.low, s.high, color=colour, alpha=0.12, lw=0)
        c = (marks or {}).get(m)
        if c is not None and c.severity is not None:
            ax.axvline(c.severity, color=colour, ls=":", lw=1.4)
            ax.annotate(
                f"drop > keep from {c.severity:.2f}",
                (c.severity, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(3, -12 - 11 * list(by_method).index(m)),
                textcoords="offset points",
                fontsize=7,
                color=colour,
            )
    _axis(ax, ladder)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def fig_damage(study: LoadedStudy, ladder: Ladder, out: Path, fmt: str = "png") -> Path:
    """One ladder: (a) r_GP, (b) speed as % of the intact tripod's, crossings marked."""
    fig = new_figure(figsize=(12, 4.4), layout="constrained")
    left, right = fig.subplots(1, 2)
    marks = crossings(study, ladder)
    rewards = {
        m: {p: spread(values_of(study, ladder, m, p)) for p in policies_run(study, ladder, m)}
        for m in ladder.methods
    }
    draw_severity(left, ladder, rewards, "r_GP (median, IQR band)", marks)
    left.set_title("(a) r_GP; dotted: where drop overtakes keep", fontsize=9)
    left.legend(fontsize=7, loc="lower left", ncol=2)
    reference = intact_speed(study)
    speeds: dict[str, dict[str, Spread]] = {}
    for m in ladder.methods:
        speeds[m] = {}
        for p in policies_run(study, ladder, m):
            s = spread(values_of(study, ladder, m, p, "speed"))
            speeds[m][p] = Spread(
                percent_of(s.median, reference),
                percent_of(s.low, reference),
                percent_of(s.high, reference),
                s.n,
            )
    draw_severity(right, ladder, speeds, "forward speed, % of the intact tripod's")
    right.set_title(
        f"(b) speed (intact tripod: {reference:.3f} m per MC)"
        if math.isfinite(reference)
        else "(b) speed (no intact reference in the study)",
        fontsize=9,
    )
    fig.suptitle(f"Severity study: {ladder.site} ({len(ladder.specs)} points)")
    return save(fig, fig_path(out, ladder.name, fmt))


def plot_damage(study: LoadedStudy, out: Path, fmt: str = "png") -> list[Path]:
    """Every ladder's figure and the drop-vs-keep table (damage.md); nothing (and no notice)
    for a study without damage points, such as the thesis's."""
    if not study.damage_points():
        return []
    found = ladders(study)
    return [fig_damage(study, ladder, out, fmt) for ladder in found] + [
        write_damage_table(study, out)
    ]


def _cell(v: float) -> str:
    return "–" if not math.isfinite(v) else f"{v:.0f}"


def _limp_cells(
    study: LoadedStudy, ladder: Ladder, m: str, i: int, reference: float
) -> tuple[str, str, str, str]:
    """limp's n, median r_GP, its lead over the better of keep and drop, speed % (or dashes)."""
    if "limp" not in policies_run(study, ladder, m):
        return ("–", "–", "–", "–")
    k, d, lp = (spread(values_of(study, ladder, m, p)).median[i] for p in ("keep", "drop", "limp"))
    n = spread(values_of(study, ladder, m, "limp")).n[i]
    speed = spread(values_of(study, ladder, m, "limp", "speed")).median
    return (str(n), _cell(lp), _cell(lp - max(k, d)), _cell(percent_of(speed, reference)[i]))


def limping() -> str:
    """The method that limps (the rule method: the registry entry whose policies hold limp)."""
    return next(m for m, e in METHODS.items() if LIMP in e.policies)


def limp_leads(study: LoadedStudy, ladder: Ladder, method: str | None = None) -> list[str]:
    """The ladder's points at which limp's median r_GP is above both keep's and drop's
    (``method``: the limping one by default)."""
    method = method or limping()
    if "limp" not in policies_run(study, ladder, method):
        return []
    med = {p: spread(values_of(study, ladder, method, p)).median for p in RULE_POLICIES}
    return [
        spec
        for i, spec in enumerate(ladder.specs)
        if med["limp"][i] > max(med["keep"][i], med["drop"][i])
    ]


def limp_comparisons(study: LoadedStudy) -> list[LimpComparison]:
    """The rule method's limp against the better of its keep and drop at every point that is
    not an identity (scored runs), Holm-adjusted over all of them (``compare_limp``)."""
    points = []
    rules = limping()
    for ladder in ladders(study):
        if "limp" not in policies_run(study, ladder, rules):
            continue
        for spec in ladder.specs:
            if Damage.parse([spec]).is_identity:
                continue
            values = [
                [r.r_gp for r in study.select_damage(spec, p, rules, True)] for p in RULE_POLICIES
            ]
            points.append((spec, values[0], values[1], values[2]))
    return compare_limp(points, seeded("limp against the better of keep and drop"))


def _interval(i: Interval) -> str:
    return f"{i.point:.0f} [{i.low:.0f}, {i.high:.0f}]" if math.isfinite(i.point) else "–"


def limp_section(study: LoadedStudy) -> list[str]:
    """damage.md's statistics of limp against the better of keep and drop, and the target."""
    found = limp_comparisons(study)
    if not found:
        return []
    lines = [
        "# limp against the better of keep and drop (rule method)",
        "",
        "Every point that is not an identity: limp's median r_GP with its 95 % bootstrap "
        "interval; the better of keep and drop (the higher median) with its own; A12 of limp "
        "over it (P(limp > better) + ½ P(tie), 95 % bootstrap interval), the two-sided "
        f"Mann-Whitney p and the Holm-adjusted p over all {len(found)} points; verdict at "
        "0.05: holds (limp above), reversed (limp below), not settled.",
        "",
        "| damage | n limp / better | limp | better | its median | A12 | p | Holm p | verdict |",
        "| :--- | ---: | ---: | :--- | ---: | ---: | ---: | ---: | :--- |",
    ]
    for c in found:
        a = c.versus.a12
        n_limp = len(study.select_damage(c.spec, "limp", limping(), True))
        n_best = len(study.select_damage(c.spec, c.better, limping(), True))
        lines.append(
            f"| {c.spec} | {n_limp} / {n_best} | {_interval(c.median)} | {c.better} | "
            f"{_interval(c.better_median)} | {a.point:.2f} [{a.low:.2f}, {a.high:.2f}] | "
            f"{c.versus.p:.2g} | {c.p_adjusted:.2g} | {c.verdict} |"
        )
    below = [c.spec for c in found if c.below]
    above = [c.spec for c in found if c.above_both]
    need = math.ceil(len(found) / 3)
    met = not below and len(above) >= need
    lines += [
        "",
        f"Significantly below the better: {len(below)} of {len(found)} points"
        + (f" ({', '.join(below)})" if below else "")
        + f". Significantly above both: {len(above)} of {len(found)}"
        + (f" ({', '.join(above)})" if above else "")
        + f"; the target (none below, at least {need} above) is "
        + ("met." if met else "missed."),
        "",
    ]
    return lines


def write_damage_table(study: LoadedStudy, out: Path) -> Path:
    """damage.md: per ladder and point, each method's median r_GP under keep and drop (and
    speed, % of the intact tripod's, and the median trials on the damaged robot), the rule
    method's under limp, then where drop overtakes keep and where limp beats both."""
    reference = intact_speed(study)
    lines = [
        "# Severity study: keep, drop and limp",
        "",
        "Median r_GP over the scored runs (n per policy); speed: median forward speed as % of "
        "the intact tripod's"
        + (f" ({reference:.4f} m per MC)." if math.isfinite(reference) else " (not in study).")
        + " limp is the rule method's alone; its lead is over the better of keep and drop."
        " trials: median trials on the damaged robot (results.csv's `trials`).",
        "",
    ]
    for ladder in ladders(study):
        lines += [
            f"## {ladder.site}",
            "",
            "| damage | method | n keep / drop / limp | r_GP keep | r_GP drop | drop − keep "
            "| r_GP limp | limp − better | speed keep, % | speed drop, % | speed limp, % "
            "| trials keep / drop |",
            "| :--- | :--- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
        ]
        for i, spec in enumerate(ladder.specs):
            for m in ladder.methods:
                k = spread(values_of(study, ladder, m, "keep"))
                d = spread(values_of(study, ladder, m, "drop"))
                ks = spread(values_of(study, ladder, m, "keep", "speed")).median
                ds = spread(values_of(study, ladder, m, "drop", "speed")).median
                kt = spread(values_of(study, ladder, m, "keep", "trials")).median[i]
                dt = spread(values_of(study, ladder, m, "drop", "trials")).median[i]
                ln, lr, lead, lsp = _limp_cells(study, ladder, m, i, reference)
                lines.append(
                    f"| {spec} | {method_label(m)} | {k.n[i]} / {d.n[i]} / {ln} | "
                    f"{_cell(k.median[i])} | {_cell(d.median[i])} | "
                    f"{_cell(d.median[i] - k.median[i])} | {lr} | {lead} | "
                    f"{_cell(percent_of(ks, reference)[i])} | "
                    f"{_cell(percent_of(ds, reference)[i])} | {lsp} | "
                    f"{_cell(kt)} / {_cell(dt)} |"
                )
        lines += ["", "Where drop overtakes keep (median r_GP, interpolated):", ""]
        for m, c in crossings(study, ladder).items():
            if c.severity is None:
                text = "never in the range"
            else:
                text = f"at {c.severity:.3g}" + ("" if c.stays else " (not for good)")
            lines.append(f"* {method_label(m)}: {text}")
        if "limp" in policies_run(study, ladder, limping()):
            leads = limp_leads(study, ladder)
            lines += [
                "",
                f"Where limp beats both keep and drop (median r_GP, {method_label(limping())}): "
                + (", ".join(leads) if leads else "nowhere on this ladder"),
            ]
        lines.append("")
    lines += limp_section(study)
    return write_text(Path(out) / "damage.md", "\n".join(lines))
