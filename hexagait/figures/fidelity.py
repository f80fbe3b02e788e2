"""The convergence study of the physics settings (``hexagait fidelity``'s fidelity.png): the
deviations from the finest setting and every panel walk's r_GP along the ladder, drawn from
the data ``hexagait.checks.fidelity.run_fidelity`` returns."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.infra import atomic_open


def draw_deviations(ax: Axes, data: dict[str, Any]) -> None:
    """Median and worst |r_GP - finest| / finest per setting, and the mirror differences."""
    names = [s["name"] for s in data["settings"]]
    x = np.arange(len(names))
    for key, colour in (("r_gp", "C0"), ("speed", "C1")):
        med = [100 * s["deviation"][key]["median"] for s in data["settings"]]
        worst = [100 * s["deviation"][key]["worst"] for s in data["settings"]]
        ax.plot(x, med, "o-", color=colour, label=f"{key} median")
        ax.plot(x, worst, "v--", color=colour, label=f"{key} worst")
    mirror = [100 * s["mirror"]["worst"] if s["mirror"] else np.nan for s in data["settings"]]
    ax.plot(x, mirror, "s:", color="C2", label="mirror pairs, worst")
    ax.axhline(100 * data["tolerance"]["median"], color="0.5", lw=0.8)
    ax.axhline(100 * data["tolerance"]["worst"], color="0.5", lw=0.8, ls="--")
    ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylabel("difference, %")
    ax.set_title("difference from the finest setting (panel of walks)")
    ax.legend(fontsize=7)


def draw_rewards(ax: Axes, data: dict[str, Any]) -> None:
    """r_GP of every panel walk along the ladder."""
    names = [s["name"] for s in data["settings"]]
    x = np.arange(len(names))
    for walk in data["panel"]:
        r = [s["walks"][walk["name"]]["r_gp"] for s in data["settings"]]
        r = [np.nan if v is None else v for v in r]
        ax.plot(x, r, ".-" if walk["mirror_of"] is None else ".:", lw=0.8)
    ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("r_GP")
    ax.set_title("r_GP of each panel walk (dotted: mirror images)")


def fidelity_figure(data: dict[str, Any]) -> Figure:
    """Both panels side by side."""
    fig = Figure(figsize=(12, 4.5))  # no pyplot: no global backend, nothing to close
    axes = fig.subplots(1, 2)
    draw_deviations(axes[0], data)
    draw_rewards(axes[1], data)
    fig.tight_layout()
    return fig


def save_fidelity(data: dict[str, Any], path: Path) -> Path:
    """Write ``fidelity_figure`` as PNG atomically."""
    with atomic_open(Path(path), "wb") as f:
        fidelity_figure(data).savefig(f, format="png", dpi=110)
    return Path(path)
