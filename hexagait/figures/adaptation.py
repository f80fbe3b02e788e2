"""The proposed method's adaptation: reward and adaptation length against the amputation
phase, with Pearson's r (Fig. 10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.analysis import correlation
from hexagait.figures.common import (
    fig_path,
    method_colour,
    new_figure,
    phase_axis,
    save,
    scenario_rows,
)
from hexagait.model import Scenario
from hexagait.study import ADAPTATION, LoadedStudy, drawn_in


def draw_scatter(
    ax: Axes,
    x: np.ndarray,
    y: np.ndarray,
    settled: np.ndarray,
    xlabel: str,
    ylabel: str,
    title: str,
    colour: str,
    phase_x: bool = False,
) -> None:
    """Runs as dots (settled filled, not settled hollow), Pearson's r of the finite pairs
    after ``title``; ``phase_x`` puts a phase axis on x."""
    if settled.any():
        ax.scatter(x[settled], y[settled], s=18, color=colour, label="settled")
    if (~settled).any():
        ax.scatter(
            x[~settled],
            y[~settled],
            s=18,
            facecolors="none",
            edgecolors=colour,
            label="not settled (MC limit)",
        )
    rho = correlation(x, y)
    text = "r = n/a" if math.isnan(rho) else f"r = {rho:+.2f}"
    n = int(np.sum(np.isfinite(x) & np.isfinite(y)))
    if phase_x:
        phase_axis(ax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title}: Pearson {text} (n = {n})", fontsize=9)


def adaptation_figure(study: LoadedStudy) -> Figure:
    """Fig. 10: per scenario, r_GP vs amputation phase and adaptation length, and adaptation
    length vs amputation phase."""
    (rules,) = drawn_in(ADAPTATION)  # the method that adapts over an adaptation length
    rows = scenario_rows(study, lambda s: bool(study.select(s, rules)))
    fig = new_figure(figsize=(13, 3.4 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), 3, squeeze=False)
    colour = method_colour(rules)
    for ax_row, legs in zip(axes, rows, strict=True):
        runs = study.select(legs, rules)
        phase = np.array([r.amputation_phase for r in runs])
        length = np.array([r.adaptation_cycles for r in runs])
        reward = np.array([r.r_gp if r.ok else math.nan for r in runs])
        settled = np.array([r.settled == 1 for r in runs])
        panels = (
            (phase, reward, "amputation phase (rad)", "r_GP"),
            (length, reward, "adaptation length (MCs)", "r_GP"),
            (phase, length, "amputation phase (rad)", "adaptation length (MCs)"),
        )
        for ax, (x, y, xlabel, ylabel) in zip(ax_row, panels, strict=True):
            phase_x = xlabel.startswith("amputation")
            title = Scenario(legs).title
            draw_scatter(ax, x, y, settled, xlabel, ylabel, title, colour, phase_x)
        ax_row[0].legend(fontsize=7)
    fig.suptitle("Fig. 10 — proposed (rules): reward and adaptation length vs amputation phase")
    return fig


def fig10_adaptation(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(adaptation_figure(study), fig_path(out, "fig10_adaptation", fmt))
