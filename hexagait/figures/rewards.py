"""Rewards: the reference gaits' reward (Fig. 6), each method's runs sorted and as box plots
with the median's 95 % interval as notches (Fig. 7), histograms with normal fits (Fig. 8) and
the probability of improvement of every pair of methods (rliable's plot)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.analysis import normal_pdf, statistics
from hexagait.figures.common import (
    OTHER_COLOUR,
    fig_path,
    method_colour,
    method_label,
    new_figure,
    phase_axis,
    save,
    scenario_rows,
)
from hexagait.figures.tables import pair_rows
from hexagait.model import ITERATIONS_PER_MC, REFERENCE_GAITS, P, Scenario
from hexagait.study import METHODS, LoadedStudy, NoData, PairTest, median_interval

#: The reference gaits' colours in Fig. 6.
GAIT_COLOURS = dict(zip(REFERENCE_GAITS, ("#1f77b4", "#ff7f0e", "#2ca02c"), strict=True))


# -- Fig. 6: reward of the reference gaits ---------------------------------------------------
def _scored_window(cols: Mapping[str, np.ndarray]) -> np.ndarray:
    """Indices of the last 5 MCs with a cumulative reward (the scored window)."""
    return np.flatnonzero(np.isfinite(cols["r_cum"]))[-5 * ITERATIONS_PER_MC :]


def draw_reward_within_mc(ax: Axes, references: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    """Each gait log's reward per iteration over the 5th scored MC."""
    for name, cols in references.items():
        last = _scored_window(cols)[-ITERATIONS_PER_MC:]
        colour = GAIT_COLOURS.get(name, OTHER_COLOUR)
        ax.plot(cols["phi_mc"][last], cols["r"][last], color=colour, lw=1.4, label=name)
    ax.set_xlabel("MC phase φ_MC (rad), 5th MC")
    ax.set_ylabel("reward r per iteration")
    phase_axis(ax)
    ax.legend(fontsize=8)
    ax.set_title("reward within one MC")


def draw_cumulative_reward(ax: Axes, references: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    """Each gait log's cumulative reward over the 5 scored MCs; r_GP, its mean over the 5th
    MC, as a dot at the end and a dashed line over the 5th MC."""
    for name, cols in references.items():
        colour = GAIT_COLOURS.get(name, OTHER_COLOUR)
        window = _scored_window(cols)
        x = (np.arange(len(window)) + 1) * P / ITERATIONS_PER_MC
        r_cum = cols["r_cum"][window]
        r_gp = float(np.mean(r_cum[-ITERATIONS_PER_MC:]))
        ax.plot(x, r_cum, color=colour, lw=1.4, label=f"{name}: r_GP = {r_gp:.1f}")
        ax.hlines(r_gp, x[-ITERATIONS_PER_MC], x[-1], color=colour, ls="--", lw=1)
        ax.plot(x[-1], r_gp, "o", color=colour, ms=6)
    ax.axvline(4 * P, color="red", ls="--", lw=1, label="start of the 5th MC")
    ax.set_xlim(0, 5 * P)
    ax.set_xticks([k * P for k in range(6)], ["0", "2π", "4π", "6π", "8π", "10π"])
    ax.set_xlabel("MC phase over the 5 scored MCs (rad)")
    ax.set_ylabel("cumulative reward r_c")
    ax.legend(fontsize=8)
    ax.set_title("cumulative reward; r_GP is its mean over the 5th MC")


def reference_reward_figure(references: Mapping[str, Mapping[str, np.ndarray]]) -> Figure:
    """Fig. 6: reward within the 5th MC (top) and its cumulative sum over the 5 scored MCs
    (bottom), from the reference gaits' logs."""
    if not references:
        raise NoData("no reference gait logs (reference/*.csv)")
    fig = new_figure(figsize=(9, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1)
    draw_reward_within_mc(top, references)
    draw_cumulative_reward(bottom, references)
    fig.suptitle("Fig. 6 — reward of the reference gaits (intact robot)")
    return fig


def fig06_reference_reward(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    fig = reference_reward_figure(study.references)
    return save(fig, fig_path(out, "fig06_reference_reward", fmt))


# -- Fig. 7: sorted runs and box plots -------------------------------------------------------
def scored_rewards(
    study: LoadedStudy, legs: tuple[int, ...], replicates: bool = False
) -> dict[str, tuple[np.ndarray, int]]:
    """Per method with a scored run: (its scored runs' r_GP in run order, the number of
    failed runs); with ``replicates`` also the row of each evolution's best."""
    out = {}
    for m, runs in study.rows(legs).items():
        if m not in study.methods(legs) and not replicates:
            continue
        r = np.array([x.r_gp for x in runs if x.ok])
        if len(r):
            out[m] = (r, len(runs) - len(r))
    return out


def draw_sorted_runs(ax: Axes, rewards: Mapping[str, tuple[np.ndarray, int]], title: str) -> None:
    """Each method's runs sorted from worst to best (method -> (r_GP, failed runs))."""
    for m, (values, failed) in rewards.items():
        r = np.sort(values)
        note = f", {failed} failed" if failed else ""
        ax.plot(
            np.arange(1, len(r) + 1),
            r,
            "o-",
            ms=3.5,
            lw=1.2,
            color=method_colour(m),
            label=f"{method_label(m)} (n = {len(r)}{note})",
        )
    ax.set_xlabel("run, sorted from worst to best")
    ax.set_ylabel("r_GP")
    ax.set_title(title)
    ax.legend(fontsize=8)


def draw_boxes(
    ax: Axes,
    values: Mapping[str, np.ndarray],
    title: str,
    medians: Mapping[str, tuple[float, float]] | None = None,
) -> None:
    """A box plot of each method's r_GP (method -> values); with ``medians`` (method ->
    the median's 95 % interval) notched at those intervals."""
    intervals = None if medians is None else [medians[m] for m in values]
    box = ax.boxplot(
        list(values.values()),
        patch_artist=True,
        widths=0.6,
        notch=medians is not None,
        conf_intervals=intervals,
    )
    for patch, m in zip(box["boxes"], values, strict=True):
        patch.set_facecolor(method_colour(m))
        patch.set_alpha(0.6)
    labels = [method_label(m) for m in values]
    ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    ax.set_ylabel("r_GP")
    ax.set_title(title)


def _reward_rows(study: LoadedStudy) -> list[tuple[int, ...]]:
    return scenario_rows(study, lambda s: any(r.ok for r in study.runs if r.legs == s))


def rewards_figure(study: LoadedStudy) -> Figure:
    """Fig. 7: per scenario, each method's runs sorted (left) and box plots (right)."""
    rows = _reward_rows(study)
    fig = new_figure(figsize=(12, 3.4 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), 2, squeeze=False, gridspec_kw={"width_ratios": [2, 1]})
    for (left, right), legs in zip(axes, rows, strict=True):
        rewards = scored_rewards(study, legs, replicates=True)
        title = Scenario(legs).title
        draw_sorted_runs(left, rewards, f"{title}: runs sorted by reward")
        boxes = {m: np.sort(r) for m, (r, _) in rewards.items()}
        tag = Scenario(legs).tag
        medians = {}
        for m, v in boxes.items():
            ci = median_interval(v, tag, m)
            medians[m] = (ci.low, ci.high)
        draw_boxes(right, boxes, f"{title}: distribution", medians)
    fig.suptitle(
        "Fig. 7 — reward r_GP achieved by each method (notches: the median's 95 % bootstrap "
        "interval)"
    )
    return fig


def fig07_rewards(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(rewards_figure(study), fig_path(out, "fig07_rewards", fmt))


# -- Fig. 8: histograms with fitted normals --------------------------------------------------
def draw_histograms(ax: Axes, values: Mapping[str, np.ndarray], title: str) -> None:
    """Every method's r_GP histogram on common bins (method -> values)."""
    every = np.concatenate(list(values.values()))
    edges = np.histogram_bin_edges(every, bins=min(30, max(5, len(every) // 3)))
    for m, v in values.items():
        c = method_colour(m)
        ax.hist(v, bins=edges.tolist(), color=c, alpha=0.35)
        ax.hist(v, bins=edges.tolist(), color=c, histtype="step", lw=1.5, label=method_label(m))
    ax.set_xlabel("r_GP")
    ax.set_ylabel("runs")
    ax.set_title(title)
    ax.legend(fontsize=8)


def draw_normal_fits(ax: Axes, values: Mapping[str, np.ndarray], title: str) -> None:
    """Histograms with a normal of the runs' mean and population std, scaled to counts
    (method -> values; none: a note)."""
    if not values:
        ax.text(
            0.5,
            0.5,
            "no Miguel or proposed runs",
            ha="center",
            transform=ax.transAxes,
            color="grey",
        )
    else:
        both = np.concatenate(list(values.values()))
        detail = np.histogram_bin_edges(both, bins=min(20, max(5, len(both) // 3)))
        width = detail[1] - detail[0] if len(detail) > 1 else 1.0
        lo, hi = detail[0], detail[-1]
        span = hi - lo if hi > lo else 1.0
        xs = np.linspace(lo - 0.25 * span, hi + 0.25 * span, 400)
        tallest = 0
        for m, v in values.items():
            st = statistics(v)
            mean, std = float(st["mean"] or 0.0), float(st["std"] or 0.0)
            ax.hist(
                v,
                bins=detail.tolist(),
                color=method_colour(m),
                alpha=0.5,
                label=f"{method_label(m)}: mean {mean:.1f}, std {std:.1f}",
            )
            tallest = max(tallest, int(np.histogram(v, detail)[0].max()))
            # the normal scaled to counts: n runs spread over bins of this width
            ax.plot(xs, len(v) * width * normal_pdf(xs, mean, std), color=method_colour(m), lw=1.8)
        # a narrow fit peaks far above its bars; keep the bars readable, clip the peak
        ax.set_ylim(0, 1.4 * tallest)
        ax.legend(fontsize=8)
    ax.set_xlabel("r_GP")
    ax.set_ylabel("runs")
    ax.set_title(title)


def histograms_figure(study: LoadedStudy) -> Figure:
    """Fig. 8: per scenario, histograms of every method (left); Miguel and proposed with
    normal fits (right)."""
    rows = _reward_rows(study)
    fig = new_figure(figsize=(12, 3.4 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), 2, squeeze=False)
    for (left, right), legs in zip(axes, rows, strict=True):
        values = {m: r for m, (r, _) in scored_rewards(study, legs).items()}
        title = Scenario(legs).title
        draw_histograms(left, values, f"{title}: all methods")
        online = {m: v for m, v in values.items() if m in METHODS and METHODS[m].online}
        draw_normal_fits(right, online, f"{title}: Miguel and proposed, normal fits")
    fig.suptitle("Fig. 8 — histograms of r_GP (fits: mean and population std of the runs)")
    return fig


def fig08_histograms(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(histograms_figure(study), fig_path(out, "fig08_histograms", fmt))


# -- the probability of improvement (Agarwal et al. 2021, rliable) --------------------------
def draw_improvement(ax: Axes, pairs: list[PairTest], title: str) -> None:
    """One row per pair (x vs y): A12 = P(x > y) as a point with its 95 % interval, the 0.5
    line (no improvement); the Holm-adjusted p beside each row."""
    pairs = list(reversed(pairs))  # the first pair on top
    for k, t in enumerate(pairs):
        a = t.comparison.a12
        colour = method_colour(t.x)
        ax.plot([a.low, a.high], [k, k], color=colour, lw=6, alpha=0.45, solid_capstyle="butt")
        ax.plot([a.point], [k], "o", color=colour, ms=6, mec="black", mew=0.6)
        ax.text(1.04, k, f"p = {t.p_holm:.2g}", va="center", fontsize=7, color="0.3")
    ax.axvline(0.5, color="0.4", ls="--", lw=1)
    ax.set_yticks(range(len(pairs)), [f"{method_label(t.x)} vs {method_label(t.y)}" for t in pairs])
    ax.tick_params(axis="y", labelsize=8)
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.7, len(pairs) - 0.3)
    ax.set_xlabel("P(X > Y)")
    ax.set_title(title, fontsize=10)


def improvement_figure(study: LoadedStudy) -> Figure:
    """The probability of improvement of every pair of rows, one panel per scenario."""
    pairs = pair_rows(study)
    tags = list(dict.fromkeys(t.legs for t in pairs))
    rows = max(sum(t.legs == tag for t in pairs) for tag in tags)
    fig = new_figure(figsize=(6.5, (0.42 * rows + 1.0) * len(tags)), layout="constrained")
    axes = fig.subplots(len(tags), 1, squeeze=False, sharex=True)[:, 0]
    for ax, tag in zip(axes, tags, strict=True):
        draw_improvement(ax, [t for t in pairs if t.legs == tag], Scenario.from_tag(tag).title)
    fig.suptitle(
        "Probability of improvement P(X > Y) (A12) with 95 % bootstrap intervals;\n"
        "p: two-sided Mann-Whitney U, Holm-adjusted over the study",
        fontsize=10,
    )
    return fig


def fig_improvement(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(improvement_figure(study), fig_path(out, "fig_improvement", fmt))
