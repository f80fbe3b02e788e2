"""Reward over pairs of swing starts: measured (Figs. 11, 13, 15) and as the coordination
rules expect it (Figs. 12, 14, 16), one row per pair of free legs, one column per method."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib
import matplotlib.colors
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Colormap, Normalize
from matplotlib.figure import Figure
from matplotlib.image import AxesImage

from hexagait.analysis import (
    MAP_BANDWIDTH,
    MAP_CELLS,
    MAP_SUPPORT,
    expected,
    measured_samples,
    pair_points,
    smoothed_map,
)
from hexagait.figures.common import (
    SCENARIO_FIGURES,
    fig_path,
    figure_name,
    method_label,
    new_figure,
    phase_axis,
    save,
)
from hexagait.model import N_LEGS, SHORT_NAMES, P, Scenario
from hexagait.study import METHODS, PAIR_MAPS, LoadedStudy, NoData, Run, drawn_in


def study_samples(study: LoadedStudy, legs: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``measured_samples`` of a scenario of the study: the evolution's individuals and the
    scored runs of the thesis's methods (the evolution's runs only when its individuals are
    absent; not IT&E's, whose runs of one map would add one gait many times over)."""
    ind = study.individuals.get(legs)
    drawn = drawn_in(PAIR_MAPS)
    runs = [
        r
        for r in study.runs
        if r.legs == legs and r.ok and not r.damage and r.method in drawn and r.replicate == 0
    ]  # no damage point, no further replicate
    if ind is not None:
        runs = [r for r in runs if not METHODS[r.method].evolution]
    phases = np.stack([r.phases for r in runs]) if runs else np.zeros((0, N_LEGS))
    return measured_samples(legs, ind, phases, np.array([r.r_gp for r in runs]))


def _run_phases(runs: Sequence[Run]) -> np.ndarray:
    ok = [r.phases for r in runs if r.ok]
    return np.stack(ok) if ok else np.zeros((0, N_LEGS))


def draw_pair_map(
    ax: Axes,
    background: np.ndarray | None,
    norm: Normalize | None,
    cmap: Colormap,
    points: tuple[np.ndarray, np.ndarray],
    pair: tuple[int, int],
    title: str,
) -> AxesImage | None:
    """One panel: the background map over [0, P)^2 (or 'no samples'), the runs' swing starts
    of legs ``pair`` as red crosses. Returns the image for a colour bar."""
    a, b = pair
    image = None
    if background is not None:
        image = ax.imshow(
            np.ma.masked_invalid(background),
            origin="lower",
            extent=(0, P, 0, P),
            cmap=cmap,
            norm=norm,
            interpolation="nearest",
            aspect="auto",
        )
    else:
        ax.text(P / 2, P / 2, "no samples", ha="center", color="grey", fontsize=8)
    x, y = points
    ax.plot(x, y, "x", color="red", ms=5, mew=1.2)
    phase_axis(ax, "x")
    phase_axis(ax, "y")
    ax.set_xlabel(f"φ{a} {SHORT_NAMES[a]} (rad)", fontsize=8)
    ax.set_ylabel(f"φ{b} {SHORT_NAMES[b]} (rad)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(f"{title} (n = {len(x)})", fontsize=8)
    return image


def pair_figure(
    study: LoadedStudy,
    legs: tuple[int, ...],
    backgrounds: Sequence[np.ndarray | None],
    norm_for: Callable[[np.ndarray | None], Normalize | None],
    colour_label: str,
    title: str,
    footnote: str,
) -> Figure:
    """The pair maps of a scenario: one row per pair of free legs (its ``backgrounds`` entry,
    coloured by ``norm_for`` it), one column per method (its runs as crosses)."""
    scenario = Scenario(legs)
    pairs = scenario.leg_pairs
    # the columns, as the thesis's captions give them (the registry's places)
    methods = [m for m in drawn_in(PAIR_MAPS) if study.select(legs, m, True)]
    methods = methods or list(drawn_in(PAIR_MAPS))
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.92")
    # A fixed grid instead of a layout engine: these figures have 18 panels, and the
    # constrained layout's solver costs as much as drawing them.
    width, height = 2.75 * len(methods) + 1.7, 2.6 * len(pairs) + 1.3
    fig = new_figure(figsize=(width, height))
    grid = fig.add_gridspec(
        len(pairs),
        len(methods) + 1,
        width_ratios=[1.0] * len(methods) + [0.07],
        left=0.75 / width,
        right=1 - 0.75 / width,
        top=1 - 0.6 / height,
        bottom=0.95 / height,
        wspace=0.4,
        hspace=0.55,
    )
    axes = [[fig.add_subplot(grid[r, c]) for c in range(len(methods))] for r in range(len(pairs))]
    points = {m: _run_phases(study.select(legs, m)) for m in methods}
    for row, (ax_row, (a, b), bg) in enumerate(zip(axes, pairs, backgrounds, strict=True)):
        norm = norm_for(bg)
        image = None
        for ax, m in zip(ax_row, methods, strict=True):
            panel_title = f"{method_label(m)}: legs {a} & {b}"
            xy = pair_points(points[m], a, b)
            drawn = draw_pair_map(ax, bg, norm, cmap, xy, (a, b), panel_title)
            image = drawn if drawn is not None else image
        if image is not None:
            cax = fig.add_subplot(grid[row, -1])
            fig.colorbar(image, cax=cax)
            cax.set_ylabel(colour_label, fontsize=8)
            cax.tick_params(labelsize=7)
    ref = scenario.reference_leg
    fig.suptitle(f"{title}, {scenario.title} (φ{ref} = 0)", y=1 - 0.15 / height)
    fig.text(0.5, 0.15 / height, footnote, ha="center", va="bottom", fontsize=8, color="0.3")
    return fig


def _row_norm(bg: np.ndarray | None) -> Normalize | None:
    if bg is None:
        return None
    lo, hi = float(np.nanmin(bg)), float(np.nanmax(bg))
    return matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)


def measured_figure(study: LoadedStudy, legs: tuple[int, ...]) -> Figure:
    """Figs. 11, 13, 15: measured r_GP over each pair of free legs' swing starts.

    Background: ``smoothed_map`` of every scored rhythm of the scenario (``study_samples``)
    — the mean reward of rhythms near (phi_i, phi_k), whatever the other legs do. Colours are
    normalised per row (brightest = best). Red crosses: the column's method's runs.
    """
    scenario = Scenario(legs)
    if len(scenario.free_legs) < 2:
        raise NoData(f"{scenario.title}: fewer than two free legs")
    phases, rewards = study_samples(study, legs)
    if len(rewards) == 0:
        raise NoData(f"{scenario.title}: no scored rhythm")
    backgrounds = []
    for a, b in scenario.leg_pairs:
        _, bg = smoothed_map(phases[:, a], phases[:, b], rewards)
        backgrounds.append(bg if np.isfinite(bg).any() else None)
    source = (
        "the evolution's individuals and the online runs"
        if legs in study.individuals
        else "the runs of results.csv"
    )
    footnote = (
        f"background: Gaussian-kernel mean of r_GP over {len(rewards)} scored rhythms "
        f"({source}), bandwidth {math.degrees(MAP_BANDWIDTH):.0f}°, periodic; blank where no "
        f"rhythm lies within {math.degrees(MAP_SUPPORT * MAP_BANDWIDTH):.0f}°"
    )
    number = SCENARIO_FIGURES.get(legs, (None,))[0]
    title = (f"Fig. {number} — " if number else "") + "measured r_GP over pairs of swing starts"
    return pair_figure(study, legs, backgrounds, _row_norm, "r_GP (kernel mean)", title, footnote)


def expected_figure(study: LoadedStudy, legs: tuple[int, ...]) -> Figure:
    """Figs. 12, 14, 16: the reward the coordination rules expect (``expected``, Appendix B),
    with the same crosses as the measured figure. Colour scale fixed to [0, 1]."""
    scenario = Scenario(legs)
    if not expected.has_expected(legs):
        raise NoData(f"{scenario.title}: Appendix B has no corollaries for it")
    lost = legs[0]
    # evaluated at the centres of the image's pixels
    centres = (np.arange(2 * MAP_CELLS) + 0.5) * P / (2 * MAP_CELLS)
    backgrounds = [
        expected.expected_value(lost, pair, centres[None, :], centres[:, None])
        for pair in scenario.leg_pairs
    ]
    number = SCENARIO_FIGURES[legs][1]
    return pair_figure(
        study,
        legs,
        backgrounds,
        lambda _: matplotlib.colors.Normalize(0.0, 1.0),
        "expected value (0-1)",
        f"Fig. {number} — rule-expected reward over pairs of swing starts",
        "background: mean over the pair's corollaries (thesis Appendix B) of "
        "1 − | |φa ⊖ φb| − target | / π",
    )


def fig_measured(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    fig = measured_figure(study, legs)
    return save(fig, fig_path(out, figure_name("measured", legs), fmt), tight=False)


def fig_expected(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    fig = expected_figure(study, legs)
    return save(fig, fig_path(out, figure_name("expected", legs), fmt), tight=False)
