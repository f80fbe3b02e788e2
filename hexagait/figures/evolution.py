"""The evolution's progress: every individual per generation (Fig. 20) and the best per
generation against the online methods' best runs (Fig. 21)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib.ticker
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.analysis import generation_stats
from hexagait.figures.common import fig_path, method_colour, method_label, new_figure, save
from hexagait.model import Scenario
from hexagait.study import BEST_PER_GENERATION, UPPER_BOUND, LoadedStudy, NoData, by_role, drawn_in


def draw_individuals(ax: Axes, ind: Mapping[str, np.ndarray], title: str) -> None:
    """Every individual's r_GP per generation (dots) with the max, mean and min per
    generation; failed individuals are counted in the title."""
    finite = np.isfinite(ind["r_gp"])
    ax.scatter(
        ind["generation"][finite],
        ind["r_gp"][finite],
        s=7,
        color="black",
        alpha=0.6,
        lw=0,
        rasterized=True,
        label="individual",
    )
    st = generation_stats(ind)
    for key, colour in (("max", "#2ca02c"), ("mean", "#ff7f0e"), ("min", "#1f77b4")):
        ax.plot(st["generation"], st[key], color=colour, lw=1.6, label=key)
    failed = int(np.sum(~finite))
    ax.set_title(title + (f" ({failed} failed, not shown)" if failed else ""), fontsize=9)
    ax.set_xlabel("generation")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylabel("r_GP")
    ax.legend(fontsize=7, loc="lower right")


def draw_best_per_generation(
    ax: Axes, ind: Mapping[str, np.ndarray], others: Mapping[str, float], title: str
) -> None:
    """The best r_GP per generation; ``others``' best runs (method -> r_GP) as dashed lines."""
    st = generation_stats(ind)
    ax.plot(
        st["generation"],
        st["max"],
        "o-",
        ms=3,
        color=method_colour(by_role(UPPER_BOUND)),
        lw=1.6,
        label="evolution, best of generation",
    )
    for m, best in others.items():
        ax.axhline(
            best,
            color=method_colour(m),
            ls="--",
            lw=1,
            label=f"best {method_label(m)} run ({best:.1f})",
        )
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("generation")
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_ylabel("best r_GP")
    ax.legend(fontsize=7, loc="lower right")


def _panels(study: LoadedStudy, width_per: float) -> tuple[Figure, list[tuple[Axes, tuple]]]:
    scenarios = [s for s in study.scenarios() if s in study.individuals]
    if not scenarios:
        raise NoData("no evolution's individuals.csv (evolve/leg*/individuals.csv)")
    fig = new_figure(figsize=(width_per * len(scenarios), 4), layout="constrained")
    axes = fig.subplots(1, len(scenarios), squeeze=False)
    return fig, list(zip(axes[0], scenarios, strict=True))


def evolution_figure(study: LoadedStudy) -> Figure:
    """Fig. 20: one panel per scenario with an evolution (``draw_individuals``)."""
    fig, panels = _panels(study, 5)
    for ax, legs in panels:
        draw_individuals(ax, study.individuals[legs], Scenario(legs).title)
    fig.suptitle("Fig. 20 — evolution: every individual per generation")
    return fig


def evolution_best_figure(study: LoadedStudy) -> Figure:
    """Fig. 21: one panel per scenario with an evolution (``draw_best_per_generation``)."""
    fig, panels = _panels(study, 5)
    for ax, legs in panels:
        others = {}
        for m in drawn_in(BEST_PER_GENERATION):
            good = study.select(legs, m, True)
            if good:
                others[m] = max(r.r_gp for r in good)
        draw_best_per_generation(ax, study.individuals[legs], others, Scenario(legs).title)
    fig.suptitle("Fig. 21 — evolution: best individual per generation")
    return fig


def fig20_evolution(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(evolution_figure(study), fig_path(out, "fig20_evolution", fmt))


def fig21_evolution_best(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(evolution_best_figure(study), fig_path(out, "fig21_evolution_best", fmt))
