"""Top view of every run's scored path, per scenario and method (Fig. 9)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import matplotlib.cm
import matplotlib.colors
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.analysis import forward_path, thinning
from hexagait.figures.common import fig_path, method_label, new_figure, save, scenario_rows
from hexagait.model import Scenario
from hexagait.study import LoadedStudy

#: A path to draw: (x, y) turned to start at the origin heading +y, and its r_GP (nan: the
#: run failed).
Path2D = tuple[np.ndarray, np.ndarray, float]


def draw_paths(ax: Axes, paths: Sequence[Path2D], title: str) -> None:
    """Paths coloured by r_GP normalised over the panel (viridis: brightest = best), with a
    colour bar; failed runs dashed grey. Drawn worst first, so the best lie on top."""
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("sideways (m)")
    ax.set_ylabel("forward (m)")
    if not paths:
        ax.text(0.5, 0.5, "no runs", ha="center", transform=ax.transAxes, color="grey")
        return
    cmap = matplotlib.colormaps["viridis"]
    good = [r for _, _, r in paths if math.isfinite(r)]
    lo, hi = (min(good), max(good)) if good else (0.0, 1.0)
    norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    for x, y, r in sorted(paths, key=lambda p: p[2] if math.isfinite(p[2]) else -math.inf):
        k = thinning(len(x))
        if math.isfinite(r):
            ax.plot(x[k], y[k], color=cmap(norm(r)), lw=1.2)
        else:
            ax.plot(x[k], y[k], color="0.6", lw=0.8, ls="--")
    ax.plot(0, 0, "k^", ms=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.figure.colorbar(matplotlib.cm.ScalarMappable(norm, cmap), ax=ax, label="r_GP", shrink=0.8)


def paths_figure(study: LoadedStudy) -> Figure:
    """Fig. 9: the scored paths of every run, per scenario (rows) and method (columns)."""
    rows = scenario_rows(study, lambda s: any(r.path for r in study.runs if r.legs == s))
    methods = study.methods()
    fig = new_figure(figsize=(4.2 * len(methods), 4.2 * len(rows)), layout="constrained")
    axes = fig.subplots(len(rows), len(methods), squeeze=False)
    for ax_row, legs in zip(axes, rows, strict=True):
        for ax, m in zip(ax_row, methods, strict=True):
            paths = [
                (*forward_path(study.path_of(r)), r.r_gp if r.ok else math.nan)
                for r in study.select(legs, m)
                if r.path is not None
            ]
            draw_paths(ax, paths, f"{Scenario(legs).title}\n{method_label(m)}")
    fig.suptitle("Fig. 9 — paths of the scored window (top view, initial heading up)")
    return fig


def fig09_paths(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    return save(paths_figure(study), fig_path(out, "fig09_paths", fmt))
