"""One run's figure (``plot_run``), drawn from its per-iteration CSV log, and the gait
diagram every figure of gaits uses.

The figure shows the adaptation: swing starts and swing duration over MCs, the gait diagram
of the final MC, and the top-view path.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.figures.common import DIAGRAM_ORDER, LEG_COLOURS, PHASE_TICKS, new_figure, save
from hexagait.model import (
    ITERATIONS_PER_MC,
    LEG_NAMES,
    N_LEGS,
    SHORT_NAMES,
    P,
    aligned,
    reference_leg,
)
from hexagait.sim import read_log


def gait_diagram(
    ax: Axes,
    s_sw: np.ndarray,
    phi_mc: np.ndarray,
    amputated: Collection[int] = (),
    title: str = "",
) -> None:
    """Swing bars per leg over one MC (x: MC phase), from swing indicators (n, 6)."""
    order = list(DIAGRAM_ORDER)
    for row, leg in enumerate(order):
        if leg in amputated:
            ax.text(P / 2, row, "amputated", ha="center", va="center", fontsize=7, color="grey")
            continue
        on = s_sw[:, leg].astype(bool)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            x0 = phi_mc[a]
            width = (b - a) * P / ITERATIONS_PER_MC
            ax.broken_barh([(x0, width)], (row - 0.35, 0.7), color=LEG_COLOURS[leg])
    ax.set_yticks(range(len(order)), [f"{leg} {SHORT_NAMES[leg]}" for leg in order])
    ax.set_ylim(len(order) - 0.5, -0.5)
    ax.set_xlim(0, P)
    ax.set_xticks(*PHASE_TICKS)
    ax.set_xlabel("MC phase (rad)")
    if title:
        ax.set_title(title)


def draw_swing_starts(
    ax: Axes, x_mc: np.ndarray, phases: Mapping[int, np.ndarray], ref: int
) -> None:
    """Each leg's swing start at the end of each MC (``phases[leg]``), relative to leg
    ``ref``; a line breaks where it wraps around 2π."""
    for leg in range(N_LEGS):
        phi = phases[leg]
        if np.all(np.isnan(phi)):
            continue
        y = phi.copy()
        jumps = np.flatnonzero(np.abs(np.diff(y)) > P / 2) + 1
        y = np.insert(y, jumps, np.nan)
        x = np.insert(x_mc, jumps, np.nan)
        ax.plot(x, y, color=LEG_COLOURS[leg], label=f"{leg} {LEG_NAMES[leg]}", lw=1.6)
    ax.set_ylim(0, P)
    ax.set_yticks(*PHASE_TICKS)
    ax.set_xlabel("MC")
    ax.set_ylabel(f"swing start φᵢ − φ{ref} (end of MC)")
    ax.legend(fontsize=7, ncols=2, loc="upper right")
    ax.set_title("swing starts")


def draw_swing_duration(ax: Axes, x_mc: np.ndarray, swing: np.ndarray) -> None:
    """The swing duration at the end of each MC, with the reference gaits' levels."""
    ax.plot(x_mc, swing, color="black", lw=1.8)
    for level, name in ((P / 2, "tripod π"), (P / 3, "ripple 2π/3"), (P / 6, "wave π/3")):
        ax.axhline(level, color="grey", ls=":", lw=0.8)
        ax.text(x_mc[-1], level, name, fontsize=7, va="bottom", ha="right", color="grey")
    ax.set_ylim(P / 6 - 0.1, P / 2 + 0.15)
    ax.set_xlabel("MC")
    ax.set_ylabel("swing duration Δφ")
    ax.set_title("swing duration")


def mark_leg_lost(ax: Axes, mc: float) -> None:
    """A red dashed line at the MC where the leg was lost."""
    ax.axvline(mc, color="red", ls="--", lw=1)
    ax.text(mc, ax.get_ylim()[0], " leg lost", color="red", fontsize=7, va="bottom")


def draw_run_path(ax: Axes, x: np.ndarray, y: np.ndarray, r_cum: np.ndarray | None = None) -> None:
    """The top-view path, the scored window (where ``r_cum`` is finite) in green."""
    ax.plot(x, y, color="0.6", lw=1)
    if r_cum is not None and np.isfinite(r_cum).any():
        w = np.isfinite(r_cum)
        ax.plot(x[w], y[w], color="tab:green", lw=2, label="scored window")
        ax.legend(fontsize=7)
    ax.plot(x[0], y[0], "ko", ms=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("path (top view)")


def run_figure(cols: Mapping[str, np.ndarray], name: str) -> Figure:
    """The adaptation figure of one run's log columns; ``name`` heads its title."""
    amputated = [leg for leg in range(N_LEGS) if cols.get(f"amp{leg}", np.zeros(1))[-1] > 0]
    mc = cols["mc"].astype(int)
    n_mc = int(mc.max()) + 1
    last_of_mc = np.array([np.flatnonzero(mc == m)[-1] for m in range(n_mc)])
    adapting = cols.get("adapting")
    start_mc = None
    if adapting is not None and adapting.any():
        start_mc = float(np.argmax(adapting > 0)) / ITERATIONS_PER_MC

    fig = new_figure(figsize=(11, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=[1.3, 1])
    ax_phi = fig.add_subplot(grid[0, 0])
    ax_sw = fig.add_subplot(grid[0, 1])
    ax_gait = fig.add_subplot(grid[1, 0])
    ax_path = fig.add_subplot(grid[1, 1])

    x_mc = np.arange(n_mc) + 1.0
    ref = reference_leg(amputated)
    # the whole pattern may drift; relative to the reference leg the re-arrangement shows
    raw = np.stack([cols[f"phi{leg}"][last_of_mc] for leg in range(N_LEGS)], axis=-1)
    relative = aligned(raw, amputated)
    phases = {leg: relative[:, leg] for leg in range(N_LEGS)}
    draw_swing_starts(ax_phi, x_mc, phases, ref)
    draw_swing_duration(ax_sw, x_mc, cols["swing"][last_of_mc])
    if start_mc is not None:
        for ax in (ax_phi, ax_sw):
            mark_leg_lost(ax, start_mc + 1)

    last = slice(len(mc) - ITERATIONS_PER_MC, len(mc))
    s_sw = np.stack([cols[f"sw{leg}"][last] for leg in range(N_LEGS)], axis=1)
    gait_diagram(ax_gait, s_sw, cols["phi_mc"][last], amputated, "gait diagram, final MC")
    draw_run_path(ax_path, cols["x"], cols["y"], cols.get("r_cum"))
    lost = ", ".join(f"{leg} {LEG_NAMES[leg]}" for leg in amputated) or "none"
    fig.suptitle(f"{name}: amputated {lost}")
    return fig


def plot_run(path: Path, out: Path | None = None, fmt: str = "png") -> list[Path]:
    """Figure of one run's log: swing starts and swing duration per MC, final gait diagram,
    path; written as ``<out>/<log stem>-adaptation.<fmt>`` (``out``: beside the log)."""
    path = Path(path)
    cols = read_log(path)
    out = Path(out) if out is not None else path.parent
    fig = run_figure(cols, path.parent.name)
    return [save(fig, out / f"{path.stem}-adaptation.{fmt}")]
