"""Figures drawn from the files a run writes (never from in-memory state).

``plot_run`` turns one run's per-iteration CSV into a figure of the adaptation: swing starts
and swing duration over MCs, the gait diagram of the final MC, and the top-view path.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: never opens a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .legs import LEG_NAMES, N_LEGS, SHORT_NAMES  # noqa: E402
from .logs import atomic_open, read_columns  # noqa: E402
from .rhythm import ITERATIONS_PER_MC, P, reference_leg  # noqa: E402

#: One colour per leg, used in every figure.
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
#: Legs from top to bottom in gait diagrams: left side front to hind, then right side.
DIAGRAM_ORDER = (0, 4, 2, 1, 5, 3)

RUN_COLUMNS = ("iteration", "mc", "phi_mc", "swing", "x", "y")


def save(fig: plt.Figure, path: Path) -> Path:
    """Write a figure atomically (format from the suffix) and close it."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format=fmt, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def read_run(path: Path) -> dict[str, np.ndarray]:
    """A run's CSV log, checked for the columns the run figures need."""
    cols = read_columns(path)
    missing = [c for c in RUN_COLUMNS + tuple(f"phi{i}" for i in range(6)) if c not in cols]
    missing += [f"sw{i}" for i in range(N_LEGS) if f"sw{i}" not in cols]
    if missing:
        raise ValueError(f"{path}: not a hexagait run log (missing columns {', '.join(missing)})")
    if len(cols["iteration"]) == 0:
        raise ValueError(f"{path}: the log has no iterations")
    return cols


def gait_diagram(
    ax: plt.Axes, s_sw: np.ndarray, phi_mc: np.ndarray, amputated=(), title: str = ""
) -> None:
    """Swing bars per leg over one MC (x: MC phase), from swing indicators."""
    order = [leg for leg in DIAGRAM_ORDER]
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
    ax.set_xticks([0, P / 3, 2 * P / 3, P], ["0", "2π/3", "4π/3", "2π"])
    ax.set_xlabel("MC phase")
    if title:
        ax.set_title(title)


def plot_run(path: Path, out: Path | None = None, fmt: str = "png") -> list[Path]:
    """Figure of one run: swing starts and swing duration per MC, final gait diagram, path."""
    path = Path(path)
    cols = read_run(path)
    out = Path(out) if out is not None else path.parent
    amputated = [leg for leg in range(N_LEGS) if cols.get(f"amp{leg}", np.zeros(1))[-1] > 0]
    mc = cols["mc"].astype(int)
    n_mc = int(mc.max()) + 1
    last_of_mc = np.array([np.flatnonzero(mc == m)[-1] for m in range(n_mc)])
    adapting = cols.get("adapting")
    start_mc = None
    if adapting is not None and adapting.any():
        start_mc = float(np.argmax(adapting > 0)) / ITERATIONS_PER_MC

    fig = plt.figure(figsize=(11, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 2, height_ratios=[1.3, 1])
    ax_phi = fig.add_subplot(grid[0, 0])
    ax_sw = fig.add_subplot(grid[0, 1])
    ax_gait = fig.add_subplot(grid[1, 0])
    ax_path = fig.add_subplot(grid[1, 1])

    x_mc = np.arange(n_mc) + 1.0
    ref = reference_leg(amputated)
    # the whole pattern may drift; relative to the reference leg the re-arrangement shows
    ref_phi = cols[f"phi{ref}"][last_of_mc]
    for leg in range(N_LEGS):
        phi = np.mod(cols[f"phi{leg}"][last_of_mc] - ref_phi, P)
        if np.all(np.isnan(phi)):
            continue
        # break the line where a swing start wraps around 2π
        y = phi.copy()
        jumps = np.flatnonzero(np.abs(np.diff(y)) > P / 2) + 1
        y = np.insert(y, jumps, np.nan)
        x = np.insert(x_mc, jumps, np.nan)
        ax_phi.plot(x, y, color=LEG_COLOURS[leg], label=f"{leg} {LEG_NAMES[leg]}", lw=1.6)
    ax_phi.set_ylim(0, P)
    ax_phi.set_yticks([0, P / 3, 2 * P / 3, P], ["0", "2π/3", "4π/3", "2π"])
    ax_phi.set_xlabel("MC")
    ax_phi.set_ylabel(f"swing start φᵢ − φ{ref} (end of MC)")
    ax_phi.legend(fontsize=7, ncols=2, loc="upper right")
    ax_phi.set_title("swing starts")

    ax_sw.plot(x_mc, cols["swing"][last_of_mc], color="black", lw=1.8)
    for level, name in ((P / 2, "tripod π"), (P / 3, "ripple 2π/3"), (P / 6, "wave π/3")):
        ax_sw.axhline(level, color="grey", ls=":", lw=0.8)
        ax_sw.text(x_mc[-1], level, name, fontsize=7, va="bottom", ha="right", color="grey")
    ax_sw.set_ylim(P / 6 - 0.1, P / 2 + 0.15)
    ax_sw.set_xlabel("MC")
    ax_sw.set_ylabel("swing duration Δφ")
    ax_sw.set_title("swing duration")
    for ax in (ax_phi, ax_sw):
        if start_mc is not None:
            ax.axvline(start_mc + 1, color="red", ls="--", lw=1)
            ax.text(
                start_mc + 1, ax.get_ylim()[0], " leg lost", color="red", fontsize=7, va="bottom"
            )

    last = slice(len(mc) - ITERATIONS_PER_MC, len(mc))
    s_sw = np.stack([cols[f"sw{leg}"][last] for leg in range(N_LEGS)], axis=1)
    gait_diagram(ax_gait, s_sw, cols["phi_mc"][last], amputated, "gait diagram, final MC")

    x, y = cols["x"], cols["y"]
    ax_path.plot(x, y, color="0.6", lw=1)
    if "r_cum" in cols and np.isfinite(cols["r_cum"]).any():
        w = np.isfinite(cols["r_cum"])
        ax_path.plot(x[w], y[w], color="tab:green", lw=2, label="scored window")
        ax_path.legend(fontsize=7)
    ax_path.plot(x[0], y[0], "ko", ms=4)
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_xlabel("x (m)")
    ax_path.set_ylabel("y (m)")
    ax_path.set_title("path (top view)")
    lost = ", ".join(f"{leg} {LEG_NAMES[leg]}" for leg in amputated) or "none"
    fig.suptitle(f"{path.parent.name}: amputated {lost}")
    return [save(fig, out / f"{path.stem}-adaptation.{fmt}")]
