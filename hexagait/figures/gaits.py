"""Gait diagrams: the reference gaits from their definitions (Fig. 2) and each method's
worst, median and best run after adaptation (Figs. 17-19)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from hexagait.analysis import final_cycle, worst_median_best
from hexagait.figures.common import (
    SCENARIO_FIGURES,
    fig_path,
    figure_name,
    method_label,
    new_figure,
    rad,
    save,
)
from hexagait.figures.run import gait_diagram
from hexagait.model import ITERATIONS_PER_MC, REFERENCE_GAITS, P, Scenario, leg_phase
from hexagait.study import GAITS, LoadedStudy, NoData, Run, drawn_in


# -- Fig. 2: reference gaits -----------------------------------------------------------------
def reference_gaits_figure() -> Figure:
    """Gait diagrams of the tripod, ripple and wave gaits, drawn from their definitions.

    A bar starts at the leg's swing start phi_i and lasts the swing duration (thesis Fig. 2).
    """
    phi_mc = np.arange(ITERATIONS_PER_MC) * P / ITERATIONS_PER_MC
    fig = new_figure(figsize=(12, 3.2), layout="constrained")
    axes = fig.subplots(1, 3, sharey=True)
    for ax, (name, gait) in zip(axes, REFERENCE_GAITS.items(), strict=True):
        # the tolerance keeps a swing that ends exactly at an iteration from leaking into it
        s_sw = leg_phase(phi_mc[:, None], gait.array[None, :]) < gait.swing - 1e-9
        gait_diagram(ax, s_sw, phi_mc, (), f"{name} (Δφ = {rad(gait.swing)})")
    fig.suptitle("Fig. 2 — reference gait patterns of the intact robot (φ₃ = 0)")
    return fig


def fig02_reference_gaits(study: LoadedStudy | None, out: Path, fmt: str = "png") -> Path:
    """Fig. 2 (needs nothing of the study)."""
    return save(reference_gaits_figure(), fig_path(out, "fig02_reference_gaits", fmt))


# -- Figs. 17-19: gait diagrams of the worst, median and best runs ---------------------------
def pick_runs(runs: list[Run]) -> list[tuple[str, Run]]:
    """The worst, median and best scored runs (median: the lower middle when n is even)."""
    ok = [r for r in runs if r.ok]
    return [(which, ok[i]) for which, i in worst_median_best([r.r_gp for r in ok])]


def gaits_figure(study: LoadedStudy, legs: tuple[int, ...]) -> Figure:
    """Figs. 17-19: gait diagrams (final MC) of each method's worst, median and best run.

    Rows: proposed, Miguel, evolution (its 30 best); the x axis is the MC phase from the
    reference leg's lift-off.
    """
    scenario = Scenario(legs)
    methods = [m for m in study.methods(legs, drawn_in(GAITS)) if study.select(legs, m, True)]
    methods = [m for m in methods if any(r.path for r in study.select(legs, m, True))]
    if not methods:
        raise NoData(f"{scenario.title}: no scored run with a path file")
    fig = new_figure(figsize=(13, 2.9 * len(methods)), layout="constrained")
    axes = fig.subplots(len(methods), 3, squeeze=False)
    for ax_row, m in zip(axes, methods, strict=True):
        picks = pick_runs([r for r in study.select(legs, m) if r.path is not None])
        for ax, (which, run) in zip(ax_row, picks, strict=True):
            s_sw, phase = final_cycle(study.path_of(run), legs)
            gait_diagram(
                ax,
                s_sw,
                phase,
                legs,
                f"{method_label(m)} · {which}: r_GP = {run.r_gp:.1f} (run {run.run})",
            )
            ax.title.set_fontsize(9)
            ax.set_xlabel(f"MC phase from leg {scenario.reference_leg}'s lift-off (rad)")
    number = SCENARIO_FIGURES.get(legs, (None, None, None))[2]
    prefix = f"Fig. {number} — " if number else ""
    fig.suptitle(f"{prefix}gait patterns after adaptation, {scenario.title}")
    return fig


def fig_gaits(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    """Figs. 17-19 (``gaits_figure``) for one scenario."""
    fig = gaits_figure(study, legs)
    return save(fig, fig_path(out, figure_name("gaits", legs), fmt))
