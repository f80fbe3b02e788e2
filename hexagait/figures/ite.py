"""The behaviour map of IT&E (Cully et al. 2015, Fig. 3 layout): ``hexagait map``'s map.png."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import AxesImage

from hexagait.infra import atomic_open
from hexagait.methods.ite import BINS, DUTY_RANGE, BehaviourMap
from hexagait.model import N_LEGS


def draw_map(ax: Axes, bmap: BehaviourMap) -> AxesImage:
    """r_GP over the 6-D grid nested into 2-D (Cully et al.'s Fig. 3 layout): the column is
    the bins of legs 0, 1, 2 (leg 0 slowest-varying), the row those of legs 3, 4, 5; empty
    cells are blank. Returns the image for a colour bar."""
    grid = np.full((BINS**3, BINS**3), np.nan)
    archive = bmap.config.get("map", {}).get("archive", "grid")
    if archive == "grid":
        idx = np.array(np.unravel_index(bmap.cell, (BINS,) * N_LEGS)).T  # (N, 6) bin per leg
    else:  # a cvt map's elites binned as the grid's; the best of a bin is shown
        low, high = DUTY_RANGE
        idx = np.clip(np.floor((bmap.duty - low) / (high - low) * BINS).astype(int), 0, BINS - 1)
    col = idx[:, 0] * BINS**2 + idx[:, 1] * BINS + idx[:, 2]
    row = idx[:, 3] * BINS**2 + idx[:, 4] * BINS + idx[:, 5]
    for r, c, v in sorted(zip(row, col, bmap.r_gp, strict=True), key=lambda t: t[2]):
        grid[r, c] = v  # ascending r_GP: the best of a bin is written last
    im = ax.imshow(grid, origin="lower", interpolation="nearest", cmap="viridis", aspect="equal")
    ticks = np.arange(BINS) * BINS**2 + (BINS**2 - 1) / 2
    labels = [f"{v:.2g}" for v in np.linspace(0, 1, BINS)]
    ax.set_xticks(ticks, labels)
    ax.set_yticks(ticks, labels)
    for k in range(1, BINS):
        ax.axvline(k * BINS**2 - 0.5, color="0.8", lw=0.5)
        ax.axhline(k * BINS**2 - 0.5, color="0.8", lw=0.5)
    ax.set_xlabel("duty factor: leg 0 (outer), 1, 2 (inner)")
    ax.set_ylabel("duty factor: leg 3 (outer), 4, 5 (inner)")
    shown = int(np.isfinite(grid).sum())
    where = f"{BINS**N_LEGS} cells" if archive == "grid" else f"a cvt archive, {shown} bins shown"
    ax.set_title(f"{len(bmap)} elites of {where}, r_GP")
    return im


def map_figure(bmap: BehaviourMap) -> Figure:
    """The map with its colour bar."""
    fig = Figure(figsize=(7, 6))  # no pyplot: no global backend, nothing to close
    ax = fig.subplots()
    im = draw_map(ax, bmap)
    fig.colorbar(im, ax=ax, label="r_GP")
    fig.tight_layout()
    return fig


def save_map(bmap: BehaviourMap, path: Path) -> Path:
    """Write ``map_figure`` as PNG atomically (no Software tag: same map, same bytes)."""
    with atomic_open(Path(path), "wb") as f:
        map_figure(bmap).savefig(f, format="png", dpi=120, metadata={"Software": None})
    return Path(path)
