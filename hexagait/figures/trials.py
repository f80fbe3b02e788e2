"""Reward reached against trials on the damaged robot: all four methods.

Per scenario, one panel: r_GP against the trials spent on the damaged robot (results.csv's
``trials``). adapt and miguel try no candidate gait (0 trials): a point each, the median with
the interquartile range (thick) and the range (thin). The evolution: its best-so-far r_GP over
its evaluations, in the order it made them (evolve/<scenario>/individuals.csv, elite copies
left out: they were not walked again). IT&E: the median over its runs of the best-so-far r_GP
after each trial, with the interquartile band (each run's trials from its record's
``summary.history``); a run that has stopped keeps its best. The rules + IT&E hybrid, the
same from trial 0 (its rule gait, observed at zero trials). A dotted line marks 90 % of the
evolution's median r_GP (IT&E's target, docs/ite.md). The x axis is symmetric-log (linear below one
trial), so that 0 trials has a place.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.ticker
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.analysis import column_quantiles, evolution_curve, trial_curves
from hexagait.figures.common import fig_path, method_colour, method_label, new_figure, save
from hexagait.model import Scenario
from hexagait.study import METHODS, TRIALS, LoadedStudy, NoData, drawn_in, table_order


def zero_trial_methods() -> dict[str, float]:
    """The methods that try nothing on the damaged robot (the registry's online ones, in
    Table 1's order) and their x offsets at 0 trials, spread over ±0.12."""
    online = [m for m in table_order() if METHODS[m].online]
    if len(online) < 2:
        return dict.fromkeys(online, 0.0)
    return {m: -0.12 + 0.24 * i / (len(online) - 1) for i, m in enumerate(online)}


#: The target: this fraction of the evolution's median r_GP.
TARGET_FRACTION = 0.9


def has_trials_data(study: LoadedStudy, legs: tuple[int, ...]) -> bool:
    return bool(
        legs in study.individuals
        or any(legs in study.histories.get(m, {}) for m in drawn_in(TRIALS))
        or any(study.select(legs, m, True) for m in zero_trial_methods())
    )


def draw_trials(ax: Axes, study: LoadedStudy, legs: tuple[int, ...]) -> None:
    """One scenario's panel onto ``ax``: the methods that try nothing at 0 trials, then the
    registry's methods of this figure (``drawn_in(TRIALS)``) in its order: an evolution's best
    so far over its evaluations and the target under its median, a method's that adapts by
    trials median best so far (a hybrid's from trial 0: its rule gait observed while the robot
    walked it)."""
    for m, dx in zero_trial_methods().items():
        v = np.array([r.r_gp for r in study.select(legs, m, True)])
        if not len(v):
            continue
        q1, med, q3 = np.quantile(v, (0.25, 0.5, 0.75))
        c = method_colour(m)
        ax.vlines(dx, v.min(), v.max(), color=c, lw=1)
        ax.vlines(dx, q1, q3, color=c, lw=4)
        ax.plot(
            [dx], [med], "o", color=c, ms=6, mec="black", mew=0.6,
            label=f"{method_label(m)}, 0 trials ({med:.0f})",
        )  # fmt: skip
    for m in drawn_in(TRIALS):
        if METHODS[m].evolution:
            _draw_evolution(ax, study, legs, m)
        elif METHODS[m].by_trials:
            _draw_histories(ax, study.histories.get(m, {}).get(legs), m)
    _finish(ax, legs)


def _draw_evolution(ax: Axes, study: LoadedStudy, legs: tuple[int, ...], m: str) -> None:
    c = method_colour(m)
    if legs in study.individuals:
        x, best = evolution_curve(study.individuals[legs])
        ax.step(
            x, best, where="post", color=c, lw=1.5,
            label=f"{method_label(m)}, best so far ({len(x)} evaluations)",
        )  # fmt: skip
    evolve = [r.r_gp for r in study.select(legs, m, True)]
    if evolve:
        target = TARGET_FRACTION * float(np.median(evolve))
        ax.axhline(
            target, color=c, ls=":", lw=1,
            label=f"{TARGET_FRACTION:.0%} of the evolution's median ({target:.0f})",
        )  # fmt: skip


def _draw_histories(ax: Axes, histories: list[np.ndarray] | None, m: str) -> None:
    if not histories:
        return
    x, curves = trial_curves(histories)
    q1, med, q3 = column_quantiles(curves, (0.25, 0.5, 0.75))
    c = method_colour(m)
    if METHODS[m].combines:  # from trial 0: the rule gait observed while the robot walked it
        ax.fill_between(x - 1, q1, q3, step="post", color=c, alpha=0.2, lw=0)
        ax.step(
            x - 1, med, where="post", color=c, lw=2, marker="s", ms=3,
            label=f"{method_label(m)}, median best so far ({len(histories)} runs)",
        )  # fmt: skip
        return
    ax.fill_between(x, q1, q3, step="post", color=c, alpha=0.25, lw=0)
    trials = np.median([len(h) for h in histories])
    ax.step(
        x, med, where="post", color=c, lw=2, marker="o", ms=3,
        label=f"{method_label(m)}, median best so far "
        f"({len(histories)} runs, median {trials:g} trials)",
    )  # fmt: skip


def _finish(ax: Axes, legs: tuple[int, ...]) -> None:
    ax.set_xscale("symlog", linthresh=1.0, linscale=0.5)
    ax.set_xlim(-0.4, None)
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _p: f"{v:g}"))
    ax.set_xlabel("trials on the damaged robot")
    ax.set_ylabel("r_GP reached")
    ax.set_title(Scenario(legs).title, fontsize=9)
    ax.legend(fontsize=6.5, loc="lower right")


def trials_figure(study: LoadedStudy) -> Figure:
    """Every scenario with data, one panel each (``draw_trials``)."""
    scenarios = [s for s in study.scenarios() if has_trials_data(study, s)]
    if not scenarios:
        raise NoData("no run or evolution to draw against trials")
    fig = new_figure(figsize=(5 * len(scenarios), 4.2), layout="constrained")
    axes = fig.subplots(1, len(scenarios), squeeze=False)
    for ax, legs in zip(axes[0], scenarios, strict=True):
        draw_trials(ax, study, legs)
    fig.suptitle("Reward reached against trials on the damaged robot")
    return fig


def fig_trials(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """``fig_trials.<fmt>``: ``trials_figure`` saved."""
    return save(trials_figure(study), fig_path(out, "fig_trials", fmt))
