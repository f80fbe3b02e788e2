"""Figures drawn from the files a run or a study writes (never from in-memory state).

``plot_run`` turns one run's per-iteration CSV into a figure of the adaptation: swing starts
and swing duration over MCs, the gait diagram of the final MC, and the top-view path.

``plot_study`` turns a study directory written by ``hexagait experiment`` into the figures
and Table 1 of the thesis (ch. 6):

    <study>/results.csv                   one row per run (``RESULTS_COLUMNS``)
    <study>/paths/<file>.csv              each run's scored window (x, y, yaw, sw0..sw5, ...)
    <study>/evolve/leg<L>/individuals.csv every individual an evolution evaluated
    <study>/reference/<gait>.csv          full logs of the intact tripod, ripple and wave

Everything is read and checked before anything is drawn; a figure whose data are absent is
skipped with a notice. Each ``fig*`` function takes the loaded data and returns the path it
saved.
"""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: never opens a window

import matplotlib.cm  # noqa: E402
import matplotlib.colors  # noqa: E402
import matplotlib.layout_engine  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

from hexagait.analysis import expected  # noqa: E402
from hexagait.infra.logs import (  # noqa: E402
    atomic_open,
    ensure_dir,
    write_text,
)
from hexagait.model.legs import LEG_NAMES, N_LEGS, SHORT_NAMES  # noqa: E402
from hexagait.model.rhythm import (  # noqa: E402
    ITERATIONS_PER_MC,
    REFERENCE_GAITS,
    P,
    leg_phase,
    reference_leg,
)
from hexagait.model.scenario import Scenario  # noqa: E402
from hexagait.sim.episode import read_log  # noqa: E402
from hexagait.sim.reward import TERM_NAMES  # noqa: E402
from hexagait.study.files import (  # noqa: E402
    LoadedStudy,
    NoData,
    Run,
    load_study,
)

#: One colour per leg, used in every figure.
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
#: Legs from top to bottom in gait diagrams: left side front to hind, then right side.
DIAGRAM_ORDER = (0, 4, 2, 1, 5, 3)


def save(fig: plt.Figure, path: Path, tight: bool | None = None) -> Path:
    """Write a figure atomically (format from the suffix) and close it.

    ``tight`` crops to the drawn content; by default only figures without a constrained
    layout are cropped (that layout already fits everything in, and cropping draws twice).
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    if tight is None:
        engine = fig.get_layout_engine()
        tight = not isinstance(engine, matplotlib.layout_engine.ConstrainedLayoutEngine)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format=fmt, dpi=120, bbox_inches="tight" if tight else None)
    plt.close(fig)
    return path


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
    ax.set_xlabel("MC phase (rad)")
    if title:
        ax.set_title(title)


def plot_run(path: Path, out: Path | None = None, fmt: str = "png") -> list[Path]:
    """Figure of one run: swing starts and swing duration per MC, final gait diagram, path."""
    path = Path(path)
    cols = read_log(path)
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


# == the study's figures ======================================================================
#
# Everything below reads a study directory written by ``hexagait experiment`` (the layout is
# in the module docstring) and never simulates anything.

#: Methods in the order of Table 1 and Figs. 7-10; their labels and colours in every figure
#: (the thesis's colours: Miguel orange, the proposed method green, the evolution blue).
METHOD_LABELS = {
    "adapt": "proposed (rules)",
    "miguel": "Miguel",
    "evolve": "evolution",
    "ite": "IT&E",
}
METHOD_COLOURS = {"miguel": "#ff7f0e", "adapt": "#2ca02c", "evolve": "#1f77b4", "ite": "#9467bd"}
OTHER_COLOUR = "0.4"
#: Column order of the pair maps (Figs. 11-16) and row order of the gait figures (17-19),
#: as the thesis's captions give them.
PAIR_MAP_METHODS = ("evolve", "miguel", "adapt")
GAIT_METHODS = ("adapt", "miguel", "evolve")

SCENARIO_FIGURES: dict[tuple[int, ...], tuple[int, int, int]] = {
    (0,): (11, 12, 17),
    (4,): (13, 14, 18),
    (2,): (15, 16, 19),
}
FORMATS = ("png", "svg", "pdf")


#: Measured pair maps: a grid of MAP_CELLS x MAP_CELLS over [0, P)^2 and a Gaussian kernel of
#: MAP_BANDWIDTH radians; cells with no sample within MAP_SUPPORT bandwidths stay blank.
MAP_CELLS = 72
MAP_BANDWIDTH = P / 24
MAP_SUPPORT = 3.0
#: Paths are drawn with at most this many points each (keeps SVG and PDF files small).
PATH_POINTS = 300

_TICKS = ([0, P / 3, 2 * P / 3, P], ["0", "2π/3", "4π/3", "2π"])


def method_label(method: str) -> str:
    return METHOD_LABELS.get(method, method)


def method_colour(method: str) -> str:
    return METHOD_COLOURS.get(method, OTHER_COLOUR)


def _fig_path(out: Path, name: str, fmt: str) -> Path:
    return Path(out) / f"{name}.{fmt}"


def _phase_axis(ax: plt.Axes, axis: str = "x") -> None:
    getattr(ax, f"set_{axis}ticks")(*_TICKS)
    getattr(ax, f"set_{axis}lim")(0, P)


def _scenario_rows(study: LoadedStudy, need) -> list[tuple[int, ...]]:
    rows = [s for s in study.scenarios() if need(s)]
    if not rows:
        raise NoData("no scenario has the data")
    return rows


# -- Fig. 2: reference gaits -----------------------------------------------------------------
def fig02_reference_gaits(out: Path, fmt: str = "png") -> Path:
    """Gait diagrams of the tripod, ripple and wave gaits, drawn from their definitions.

    A bar starts at the leg's swing start phi_i and lasts the swing duration (thesis Fig. 2).
    """
    phi_mc = np.arange(ITERATIONS_PER_MC) * P / ITERATIONS_PER_MC
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2), layout="constrained", sharey=True)
    for ax, (name, gait) in zip(axes, REFERENCE_GAITS.items(), strict=True):
        # the tolerance keeps a swing that ends exactly at an iteration from leaking into it
        s_sw = leg_phase(phi_mc[:, None], gait.array[None, :]) < gait.swing - 1e-9
        gait_diagram(ax, s_sw, phi_mc, (), f"{name} (Δφ = {_rad(gait.swing)})")
    fig.suptitle("Fig. 2 — reference gait patterns of the intact robot (φ₃ = 0)")
    return save(fig, _fig_path(out, "fig02_reference_gaits", fmt))


def _rad(x: float) -> str:
    """A phase as a multiple of π when it is one of the usual fractions."""
    for num, den, text in ((1, 1, "π"), (2, 3, "2π/3"), (1, 3, "π/3"), (4, 3, "4π/3")):
        if abs(x - num * math.pi / den) < 1e-6:
            return text
    return f"{x:.2f} rad"


# -- Fig. 6: reward of the reference gaits ---------------------------------------------------
def fig06_reference_reward(
    references: dict[str, dict[str, np.ndarray]], out: Path, fmt: str = "png"
) -> Path:
    """Reward within the 5th MC (top) and its cumulative sum over the 5 scored MCs (bottom).

    r_GP, the mean of the cumulative sum over the 5th MC, is marked by a dot at the end of the
    window and a dashed line over the 5th MC.
    """
    if not references:
        raise NoData("no reference gait logs (reference/*.csv)")
    gait_colours = dict(zip(REFERENCE_GAITS, ("#1f77b4", "#ff7f0e", "#2ca02c"), strict=True))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), layout="constrained")
    n5 = 5 * ITERATIONS_PER_MC
    for name, cols in references.items():
        colour = gait_colours.get(name, OTHER_COLOUR)
        window = np.flatnonzero(np.isfinite(cols["r_cum"]))[-n5:]
        last = window[-ITERATIONS_PER_MC:]
        top.plot(cols["phi_mc"][last], cols["r"][last], color=colour, lw=1.4, label=name)
        x = (np.arange(len(window)) + 1) * P / ITERATIONS_PER_MC
        r_cum = cols["r_cum"][window]
        r_gp = float(np.mean(r_cum[-ITERATIONS_PER_MC:]))
        bottom.plot(x, r_cum, color=colour, lw=1.4, label=f"{name}: r_GP = {r_gp:.1f}")
        bottom.hlines(r_gp, x[-ITERATIONS_PER_MC], x[-1], color=colour, ls="--", lw=1)
        bottom.plot(x[-1], r_gp, "o", color=colour, ms=6)
    top.set_xlabel("MC phase φ_MC (rad), 5th MC")
    top.set_ylabel("reward r per iteration")
    _phase_axis(top)
    top.legend(fontsize=8)
    top.set_title("reward within one MC")
    fifth = 4 * P
    bottom.axvline(fifth, color="red", ls="--", lw=1, label="start of the 5th MC")
    bottom.set_xlim(0, 5 * P)
    bottom.set_xticks([k * P for k in range(6)], ["0", "2π", "4π", "6π", "8π", "10π"])
    bottom.set_xlabel("MC phase over the 5 scored MCs (rad)")
    bottom.set_ylabel("cumulative reward r_c")
    bottom.legend(fontsize=8)
    bottom.set_title("cumulative reward; r_GP is its mean over the 5th MC")
    fig.suptitle("Fig. 6 — reward of the reference gaits (intact robot)")
    return save(fig, _fig_path(out, "fig06_reference_reward", fmt))


# -- Fig. 7: sorted runs and box plots -------------------------------------------------------
def fig07_rewards(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """Per scenario: each method's runs sorted from worst to best (left), box plots (right)."""
    rows = _scenario_rows(study, lambda s: any(r.ok for r in study.runs if r.legs == s))
    fig, axes = plt.subplots(
        len(rows),
        2,
        figsize=(12, 3.4 * len(rows)),
        layout="constrained",
        squeeze=False,
        gridspec_kw={"width_ratios": [2, 1]},
    )
    for (left, right), legs in zip(axes, rows, strict=True):
        data, labels, colours = [], [], []
        for m in study.methods(legs):
            runs = study.select(legs, m)
            r = np.sort([x.r_gp for x in runs if x.ok])
            if len(r) == 0:
                continue
            failed = len(runs) - len(r)
            note = f", {failed} failed" if failed else ""
            left.plot(
                np.arange(1, len(r) + 1),
                r,
                "o-",
                ms=3.5,
                lw=1.2,
                color=method_colour(m),
                label=f"{method_label(m)} (n = {len(r)}{note})",
            )
            data.append(r)
            labels.append(method_label(m))
            colours.append(method_colour(m))
        left.set_xlabel("run, sorted from worst to best")
        left.set_ylabel("r_GP")
        left.set_title(f"{Scenario(legs).title}: runs sorted by reward")
        left.legend(fontsize=8)
        box = right.boxplot(data, patch_artist=True, widths=0.6)
        for patch, c in zip(box["boxes"], colours, strict=True):
            patch.set_facecolor(c)
            patch.set_alpha(0.6)
        right.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
        right.set_ylabel("r_GP")
        right.set_title(f"{Scenario(legs).title}: distribution")
    fig.suptitle("Fig. 7 — reward r_GP achieved by each method")
    return save(fig, _fig_path(out, "fig07_rewards", fmt))


# -- Fig. 8: histograms with fitted normals --------------------------------------------------
def normal_pdf(x: np.ndarray, mean: float, std: float) -> np.ndarray:
    """Density of N(mean, std^2) (the fit of Fig. 8; std = population std of the runs)."""
    if std <= 0:
        return np.zeros_like(np.asarray(x, float))
    z = (np.asarray(x, float) - mean) / std
    return np.exp(-0.5 * z * z) / (std * math.sqrt(2 * math.pi))


def fig08_histograms(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """Per scenario: histogram of every method (left); Miguel and proposed with normal fits."""
    rows = _scenario_rows(study, lambda s: any(r.ok for r in study.runs if r.legs == s))
    fig, axes = plt.subplots(
        len(rows), 2, figsize=(12, 3.4 * len(rows)), layout="constrained", squeeze=False
    )
    for (left, right), legs in zip(axes, rows, strict=True):
        values = {
            m: np.array([x.r_gp for x in study.select(legs, m, True)]) for m in study.methods(legs)
        }
        values = {m: v for m, v in values.items() if len(v)}
        every = np.concatenate(list(values.values()))
        edges = np.histogram_bin_edges(every, bins=min(30, max(5, len(every) // 3)))
        for m, v in values.items():
            c = method_colour(m)
            left.hist(v, bins=edges, color=c, alpha=0.35)
            left.hist(v, bins=edges, color=c, histtype="step", lw=1.5, label=method_label(m))
        left.set_xlabel("r_GP")
        left.set_ylabel("runs")
        left.set_title(f"{Scenario(legs).title}: all methods")
        left.legend(fontsize=8)
        online = {m: v for m, v in values.items() if m in ("miguel", "adapt")}
        if not online:
            right.text(
                0.5,
                0.5,
                "no Miguel or proposed runs",
                ha="center",
                transform=right.transAxes,
                color="grey",
            )
        else:
            both = np.concatenate(list(online.values()))
            detail = np.histogram_bin_edges(both, bins=min(20, max(5, len(both) // 3)))
            width = detail[1] - detail[0] if len(detail) > 1 else 1.0
            lo, hi = detail[0], detail[-1]
            span = hi - lo if hi > lo else 1.0
            xs = np.linspace(lo - 0.25 * span, hi + 0.25 * span, 400)
            tallest = 0
            for m, v in online.items():
                mean, std = float(np.mean(v)), float(np.std(v))
                right.hist(
                    v,
                    bins=detail,
                    color=method_colour(m),
                    alpha=0.5,
                    label=f"{method_label(m)}: mean {mean:.1f}, std {std:.1f}",
                )
                tallest = max(tallest, int(np.histogram(v, detail)[0].max()))
                # the normal scaled to counts: n runs spread over bins of this width
                right.plot(
                    xs, len(v) * width * normal_pdf(xs, mean, std), color=method_colour(m), lw=1.8
                )
            # a narrow fit peaks far above its bars; keep the bars readable, clip the peak
            right.set_ylim(0, 1.4 * tallest)
            right.legend(fontsize=8)
        right.set_xlabel("r_GP")
        right.set_ylabel("runs")
        right.set_title(f"{Scenario(legs).title}: Miguel and proposed, normal fits")
    fig.suptitle("Fig. 8 — histograms of r_GP (fits: mean and population std of the runs)")
    return save(fig, _fig_path(out, "fig08_histograms", fmt))


# -- Fig. 9: top-view paths ------------------------------------------------------------------
def forward_path(cols: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The path moved to start at the origin and turned so the initial heading is +y."""
    x = cols["x"] - cols["x"][0]
    y = cols["y"] - cols["y"][0]
    turn = math.pi / 2 - float(cols["yaw"][0])
    c, s = math.cos(turn), math.sin(turn)
    return c * x - s * y, s * x + c * y


def _thin(n: int) -> np.ndarray:
    """At most about PATH_POINTS indices of n, evenly spaced, the last one included."""
    step = max(1, math.ceil(n / PATH_POINTS))
    return np.unique(np.append(np.arange(0, n, step), n - 1))


def fig09_paths(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """Top view of every run's scored path, per scenario (rows) and method (columns).

    Colours follow r_GP normalised per panel (viridis: brightest = best); failed runs are
    dashed grey. Paths start at the origin heading along +y.
    """
    rows = _scenario_rows(study, lambda s: any(r.path for r in study.runs if r.legs == s))
    methods = study.methods()
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(
        len(rows),
        len(methods),
        figsize=(4.2 * len(methods), 4.2 * len(rows)),
        layout="constrained",
        squeeze=False,
    )
    for ax_row, legs in zip(axes, rows, strict=True):
        for ax, m in zip(ax_row, methods, strict=True):
            runs = [r for r in study.select(legs, m) if r.path is not None]
            ax.set_title(f"{Scenario(legs).title}\n{method_label(m)}", fontsize=9)
            ax.set_xlabel("sideways (m)")
            ax.set_ylabel("forward (m)")
            if not runs:
                ax.text(0.5, 0.5, "no runs", ha="center", transform=ax.transAxes, color="grey")
                continue
            good = [r.r_gp for r in runs if r.ok]
            lo, hi = (min(good), max(good)) if good else (0.0, 1.0)
            norm = matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)
            for r in sorted(runs, key=lambda r: r.r_gp if r.ok else -math.inf):
                x, y = forward_path(study.path_of(r))
                k = _thin(len(x))
                if r.ok:
                    ax.plot(x[k], y[k], color=cmap(norm(r.r_gp)), lw=1.2)
                else:
                    ax.plot(x[k], y[k], color="0.6", lw=0.8, ls="--")
            ax.plot(0, 0, "k^", ms=5)
            ax.set_aspect("equal", adjustable="datalim")
            fig.colorbar(matplotlib.cm.ScalarMappable(norm, cmap), ax=ax, label="r_GP", shrink=0.8)
    fig.suptitle("Fig. 9 — paths of the scored window (top view, initial heading up)")
    return save(fig, _fig_path(out, "fig09_paths", fmt))


# -- Fig. 10: the proposed method's adaptation -----------------------------------------------
def correlation(a, b) -> float:
    """Pearson's correlation coefficient of the finite pairs; nan when undefined."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    if len(a) < 3 or np.std(a) == 0 or np.std(b) == 0:
        return math.nan
    return float(np.corrcoef(a, b)[0, 1])


def fig10_adaptation(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """The proposed method: r_GP vs amputation phase and adaptation length, and adaptation
    length vs amputation phase, per scenario; Pearson's r in each panel."""
    rows = _scenario_rows(study, lambda s: bool(study.select(s, "adapt")))
    fig, axes = plt.subplots(
        len(rows), 3, figsize=(13, 3.4 * len(rows)), layout="constrained", squeeze=False
    )
    colour = method_colour("adapt")
    for ax_row, legs in zip(axes, rows, strict=True):
        runs = study.select(legs, "adapt")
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
            if xlabel.startswith("amputation"):
                _phase_axis(ax)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.set_title(f"{Scenario(legs).title}: Pearson {text} (n = {n})", fontsize=9)
        ax_row[0].legend(fontsize=7)
    fig.suptitle("Fig. 10 — proposed (rules): reward and adaptation length vs amputation phase")
    return save(fig, _fig_path(out, "fig10_adaptation", fmt))


# -- Figs. 11-16: reward over pairs of swing starts ------------------------------------------


def measured_samples(study: LoadedStudy, legs: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Every scored rhythm of a scenario: (phases (n, 6) aligned, r_GP (n,)).

    The evolution's simulated individuals (elite copies count once; failed ones have no
    reward) and the online methods' runs (adapt, miguel; not IT&E's). The evolution's rows
    of results.csv are its individuals walked again, so they are left out when the
    individuals are there.
    """
    phases, rewards = [], []
    ind = study.individuals.get(legs)
    if ind is not None:
        keep = (ind["elite"] == 0) & np.isfinite(ind["r_gp"]) & (ind["failed"] == 0)
        raw = np.stack([ind[f"phi{leg}"][keep] for leg in range(N_LEGS)], axis=1)
        ref = reference_leg(legs)
        phases.append(np.mod(raw - raw[:, [ref]], P))
        rewards.append(ind["r_gp"][keep])
    # the thesis's methods only: IT&E's runs of one map would add one gait many times over
    runs = [r for r in study.runs if r.legs == legs and r.ok and r.method in PAIR_MAP_METHODS]
    if ind is not None:
        runs = [r for r in runs if r.method != "evolve"]
    if runs:
        phases.append(np.stack([r.phases for r in runs]))
        rewards.append(np.array([r.r_gp for r in runs]))
    if not phases:
        return np.zeros((0, N_LEGS)), np.zeros(0)
    return np.concatenate(phases), np.concatenate(rewards)


def smoothed_map(
    phi_i: np.ndarray,
    phi_k: np.ndarray,
    values: np.ndarray,
    cells: int = MAP_CELLS,
    bandwidth: float = MAP_BANDWIDTH,
    support: float = MAP_SUPPORT,
) -> tuple[np.ndarray, np.ndarray]:
    """Kernel-weighted mean of scattered values on the torus [0, P)^2.

    A Nadaraya-Watson estimate with a periodic Gaussian kernel: the samples are binned into
    ``cells`` x ``cells`` cells (sums and counts), both are convolved with the kernel by FFT
    (so the map wraps around at 2π as phases do), and their ratio is the map. Cells with no
    sample within ``support`` bandwidths are nan. Returns (cell centres, map[k, i]).
    """
    cell = P / cells
    centres = (np.arange(cells) + 0.5) * cell
    ok = np.isfinite(phi_i) & np.isfinite(phi_k) & np.isfinite(values)
    ii = np.floor(np.mod(phi_i[ok], P) / cell).astype(int) % cells
    kk = np.floor(np.mod(phi_k[ok], P) / cell).astype(int) % cells
    sums = np.zeros((cells, cells))
    counts = np.zeros((cells, cells))
    np.add.at(sums, (kk, ii), values[ok])
    np.add.at(counts, (kk, ii), 1.0)
    offsets = (np.arange(cells) - cells * (np.arange(cells) > cells // 2)) * cell
    g = np.exp(-0.5 * (offsets / bandwidth) ** 2)
    kernel = np.fft.rfft2(np.outer(g, g))
    shape = (cells, cells)
    weight = np.fft.irfft2(np.fft.rfft2(counts) * kernel, s=shape)
    total = np.fft.irfft2(np.fft.rfft2(sums) * kernel, s=shape)
    # one sample exactly `support` bandwidths away weighs exp(-support^2 / 2)
    covered = weight > math.exp(-0.5 * support**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(covered, total / np.where(covered, weight, 1.0), np.nan)
    return centres, out


def _pair_points(runs: list[Run], a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    x = np.mod([r.phases[a] for r in runs if r.ok], P)
    y = np.mod([r.phases[b] for r in runs if r.ok], P)
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def _pair_figure(
    study: LoadedStudy,
    legs: tuple[int, ...],
    backgrounds: Sequence[np.ndarray | None],
    norm_for,
    colour_label: str,
    title: str,
    footnote: str,
) -> plt.Figure:
    pairs = Scenario(legs).leg_pairs
    methods = [m for m in PAIR_MAP_METHODS if study.select(legs, m, True)] or list(PAIR_MAP_METHODS)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.92")
    # A fixed grid instead of a layout engine: these figures have 18 panels, and the
    # constrained layout's solver costs as much as drawing them.
    width, height = 2.75 * len(methods) + 1.7, 2.6 * len(pairs) + 1.3
    fig = plt.figure(figsize=(width, height))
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
    for row, (ax_row, (a, b), bg) in enumerate(zip(axes, pairs, backgrounds, strict=True)):
        norm = norm_for(bg)
        image = None
        for ax, m in zip(ax_row, methods, strict=True):
            if bg is not None:
                image = ax.imshow(
                    np.ma.masked_invalid(bg),
                    origin="lower",
                    extent=(0, P, 0, P),
                    cmap=cmap,
                    norm=norm,
                    interpolation="nearest",
                    aspect="auto",
                )
            else:
                ax.text(P / 2, P / 2, "no samples", ha="center", color="grey", fontsize=8)
            x, y = _pair_points(study.select(legs, m), a, b)
            ax.plot(x, y, "x", color="red", ms=5, mew=1.2)
            _phase_axis(ax, "x")
            _phase_axis(ax, "y")
            ax.set_xlabel(f"φ{a} {SHORT_NAMES[a]} (rad)", fontsize=8)
            ax.set_ylabel(f"φ{b} {SHORT_NAMES[b]} (rad)", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_title(f"{method_label(m)}: legs {a} & {b} (n = {len(x)})", fontsize=8)
        if image is not None:
            cax = fig.add_subplot(grid[row, -1])
            fig.colorbar(image, cax=cax)
            cax.set_ylabel(colour_label, fontsize=8)
            cax.tick_params(labelsize=7)
    ref = reference_leg(legs)
    fig.suptitle(f"{title}, {Scenario(legs).title} (φ{ref} = 0)", y=1 - 0.15 / height)
    fig.text(0.5, 0.15 / height, footnote, ha="center", va="bottom", fontsize=8, color="0.3")
    return fig


def _figure_name(kind: str, legs: tuple[int, ...]) -> str:
    numbers = SCENARIO_FIGURES.get(legs)
    index = {"measured": 0, "expected": 1, "gaits": 2}[kind]
    prefix = f"fig{numbers[index]}_" if numbers else ""
    return f"{prefix}{kind}_{Scenario(legs).file_tag}"


def fig_measured(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    """Figs. 11, 13, 15: measured r_GP over each pair of free legs' swing starts.

    Background: ``smoothed_map`` of every scored rhythm of the scenario (``measured_samples``)
    — the mean reward of rhythms near (phi_i, phi_k), whatever the other legs do. Colours are
    normalised per row (brightest = best). Red crosses: the column's method's runs.
    """
    if len(Scenario(legs).free_legs) < 2:
        raise NoData(f"{Scenario(legs).title}: fewer than two free legs")
    phases, rewards = measured_samples(study, legs)
    if len(rewards) == 0:
        raise NoData(f"{Scenario(legs).title}: no scored rhythm")
    backgrounds = []
    for a, b in Scenario(legs).leg_pairs:
        _, bg = smoothed_map(phases[:, a], phases[:, b], rewards)
        backgrounds.append(bg if np.isfinite(bg).any() else None)

    def norm_for(bg):
        if bg is None:
            return None
        lo, hi = float(np.nanmin(bg)), float(np.nanmax(bg))
        return matplotlib.colors.Normalize(lo, hi if hi > lo else lo + 1.0)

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
    fig = _pair_figure(study, legs, backgrounds, norm_for, "r_GP (kernel mean)", title, footnote)
    return save(fig, _fig_path(out, _figure_name("measured", legs), fmt), tight=False)


def fig_expected(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    """Figs. 12, 14, 16: the reward the coordination rules expect (``expected``, Appendix B),
    with the same crosses as the measured figure. Colour scale fixed to [0, 1]."""
    if not expected.has_expected(legs):
        raise NoData(f"{Scenario(legs).title}: Appendix B has no corollaries for it")
    lost = legs[0]
    # evaluated at the centres of the image's pixels
    centres = (np.arange(2 * MAP_CELLS) + 0.5) * P / (2 * MAP_CELLS)
    backgrounds = [
        expected.expected_value(lost, pair, centres[None, :], centres[:, None])
        for pair in Scenario(legs).leg_pairs
    ]
    number = SCENARIO_FIGURES[legs][1]
    fig = _pair_figure(
        study,
        legs,
        backgrounds,
        lambda _: matplotlib.colors.Normalize(0.0, 1.0),
        "expected value (0-1)",
        f"Fig. {number} — rule-expected reward over pairs of swing starts",
        "background: mean over the pair's corollaries (thesis Appendix B) of "
        "1 − | |φa ⊖ φb| − target | / π",
    )
    return save(fig, _fig_path(out, _figure_name("expected", legs), fmt), tight=False)


# -- Figs. 17-19: gait diagrams of the worst, median and best runs ---------------------------
def final_cycle(
    cols: dict[str, np.ndarray], legs: tuple[int, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """One MC of swing indicators from the end of a path, starting where the reference leg
    last lifts off with a whole MC still to come (so φ_ref reads 0, as in the thesis).

    Returns (s_sw (n, 6), phase of each row from 0). Falls back to the last MC as it is
    when the reference leg never lifts off in the window.
    """
    s_sw = np.stack([cols[f"sw{leg}"] for leg in range(N_LEGS)], axis=1) > 0.5
    n = len(s_sw)
    span = min(n, ITERATIONS_PER_MC)
    ref = s_sw[:, reference_leg(legs)].astype(int)
    rises = np.flatnonzero(np.diff(ref) > 0) + 1
    rises = rises[rises <= n - span]
    start = int(rises[-1]) if len(rises) else n - span
    return s_sw[start : start + span], np.arange(span) * P / ITERATIONS_PER_MC


def pick_runs(runs: list[Run]) -> list[tuple[str, Run]]:
    """The worst, median and best scored runs (median: the lower middle when n is even)."""
    ok = sorted((r for r in runs if r.ok), key=lambda r: r.r_gp)
    if not ok:
        return []
    return [("worst", ok[0]), ("median", ok[(len(ok) - 1) // 2]), ("best", ok[-1])]


def fig_gaits(study: LoadedStudy, legs: tuple[int, ...], out: Path, fmt: str = "png") -> Path:
    """Figs. 17-19: gait diagrams (final MC) of each method's worst, median and best run.

    Rows: proposed, Miguel, evolution (its 30 best); the x axis is the MC phase from the
    reference leg's lift-off.
    """
    methods = [m for m in study.methods(legs, GAIT_METHODS) if study.select(legs, m, True)]
    methods = [m for m in methods if any(r.path for r in study.select(legs, m, True))]
    if not methods:
        raise NoData(f"{Scenario(legs).title}: no scored run with a path file")
    fig, axes = plt.subplots(
        len(methods), 3, figsize=(13, 2.9 * len(methods)), layout="constrained", squeeze=False
    )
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
            ax.set_xlabel(f"MC phase from leg {reference_leg(legs)}'s lift-off (rad)")
    number = SCENARIO_FIGURES.get(legs, (None, None, None))[2]
    prefix = f"Fig. {number} — " if number else ""
    fig.suptitle(f"{prefix}gait patterns after adaptation, {Scenario(legs).title}")
    return save(fig, _fig_path(out, _figure_name("gaits", legs), fmt))


# -- Figs. 20-21: the evolution's progress ---------------------------------------------------
def generation_stats(ind: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per generation: generation, max, mean, min of the finite r_GP (failed runs left out)."""
    gen = ind["generation"].astype(int)
    out: dict[str, list[float]] = {"generation": [], "max": [], "mean": [], "min": []}
    for g in np.unique(gen):
        r = ind["r_gp"][gen == g]
        r = r[np.isfinite(r)]
        if len(r) == 0:
            continue
        out["generation"].append(g)
        out["max"].append(r.max())
        out["mean"].append(r.mean())
        out["min"].append(r.min())
    return {k: np.asarray(v) for k, v in out.items()}


def _evolution_axes(study: LoadedStudy, figsize_per: float):
    scenarios = [s for s in study.scenarios() if s in study.individuals]
    if not scenarios:
        raise NoData("no evolution's individuals.csv (evolve/leg*/individuals.csv)")
    fig, axes = plt.subplots(
        1,
        len(scenarios),
        figsize=(figsize_per * len(scenarios), 4),
        layout="constrained",
        squeeze=False,
    )
    return fig, list(zip(axes[0], scenarios, strict=True))


def fig20_evolution(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """Every individual of every generation (dots) with the max, mean and min per generation."""
    fig, panels = _evolution_axes(study, 5)
    for ax, legs in panels:
        ind = study.individuals[legs]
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
        ax.set_title(
            Scenario(legs).title + (f" ({failed} failed, not shown)" if failed else ""), fontsize=9
        )
        ax.set_xlabel("generation")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        ax.set_ylabel("r_GP")
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Fig. 20 — evolution: every individual per generation")
    return save(fig, _fig_path(out, "fig20_evolution", fmt))


def fig21_evolution_best(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """The best r_GP per generation; the online methods' best runs as dashed lines."""
    fig, panels = _evolution_axes(study, 5)
    for ax, legs in panels:
        st = generation_stats(study.individuals[legs])
        ax.plot(
            st["generation"],
            st["max"],
            "o-",
            ms=3,
            color=method_colour("evolve"),
            lw=1.6,
            label="evolution, best of generation",
        )
        for m in ("adapt", "miguel"):
            good = study.select(legs, m, True)
            if good:
                best = max(r.r_gp for r in good)
                ax.axhline(
                    best,
                    color=method_colour(m),
                    ls="--",
                    lw=1,
                    label=f"best {method_label(m)} run ({best:.1f})",
                )
        ax.set_title(Scenario(legs).title, fontsize=9)
        ax.set_xlabel("generation")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        ax.set_ylabel("best r_GP")
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle("Fig. 21 — evolution: best individual per generation")
    return save(fig, _fig_path(out, "fig21_evolution_best", fmt))


# -- Table 1 ---------------------------------------------------------------------------------
TABLE_COLUMNS = (
    "legs",
    "method",
    "n",
    "failed",
    "min",
    "max",
    "median",
    "mean",
    "std_ddof0",
    "trials_median",
)


def table1_rows(study: LoadedStudy) -> list[dict[str, object]]:
    """Per scenario (0, 4, 2, then others) and method (Miguel, proposed, evolution): the
    statistics of r_GP over the scored runs; failed runs are only counted."""
    out = []
    for legs in study.scenarios():
        for m in study.methods(legs):
            runs = study.select(legs, m)
            if not runs:
                continue
            v = np.array([r.r_gp for r in runs if r.ok])
            row: dict[str, object] = {
                "legs": Scenario(legs).tag,
                "method": m,
                "n": len(v),
                "failed": len(runs) - len(v),
            }
            stats = (
                (v.min(), v.max(), np.median(v), v.mean(), v.std())  # std: ddof = 0
                if len(v)
                else (None,) * 5
            )
            for key, value in zip(TABLE_COLUMNS[4:9], stats, strict=True):
                row[key] = None if value is None else float(value)
            trials = [r.trials for r in runs if np.isfinite(r.trials)]  # nan: not recorded
            row["trials_median"] = float(np.median(trials)) if trials else None
            out.append(row)
    if not out:
        raise NoData("results.csv has no runs")
    return out


def write_table1(study: LoadedStudy, out: Path) -> list[Path]:
    """Table 1 as table1.md (Markdown) and table1.csv."""
    rows = table1_rows(study)
    lines = [
        "# Table 1: r_GP per amputated leg and method",
        "",
        "n: scored runs; failed: runs that tipped over or blew up (not in the statistics);",
        "std: population standard deviation (NumPy's default, ddof = 0); trials: median over",
        "the runs of the trials spent on the damaged robot (candidate gaits walked there: 0 for",
        "the proposed method and Miguel, the evaluations of the evolution, IT&E's trials).",
        "",
        "| amputated leg | method | n | failed | min | max | median | mean | std (ddof=0) "
        "| trials on the damaged robot |",
        "| :--- | :--- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    previous = None
    for row in rows:
        scenario = Scenario.from_tag(str(row["legs"])).table_label
        cells = [scenario if row["legs"] != previous else "", method_label(str(row["method"]))]
        previous = row["legs"]
        cells += [str(row["n"]), str(row["failed"])]
        cells += ["–" if row[k] is None else f"{row[k]:.1f}" for k in TABLE_COLUMNS[4:9]]
        cells.append("–" if row["trials_median"] is None else f"{row['trials_median']:g}")
        lines.append("| " + " | ".join(cells) + " |")
    md = write_text(Path(out) / "table1.md", "\n".join(lines) + "\n")
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(TABLE_COLUMNS)
    for row in rows:
        writer.writerow(
            [
                "" if row[k] is None else (repr(row[k]) if isinstance(row[k], float) else row[k])
                for k in TABLE_COLUMNS
            ]
        )
    table = write_text(Path(out) / "table1.csv", buf.getvalue())
    return [md, table]


def write_table1_terms(study: LoadedStudy, out: Path) -> Path:
    """Table 1 by reward term as table1_terms.md: per scenario and method, the median over the
    scored runs of each term's contribution to r_GP (the terms add up to r_GP run by run, so
    the medians need not add up to the median r_GP)."""
    head = " | ".join(f"{n} (r{j + 1})" for j, n in enumerate(TERM_NAMES))
    lines = [
        "# Table 1 by reward term: median contribution to r_GP",
        "",
        "Each term's contribution is r_GP of that weighted term alone (thesis eq. 33 split into",
        "its five terms); per run they add up to r_GP. n: scored runs with recorded terms.",
        "",
        f"| amputated leg | method | n | median r_GP | {head} |",
        "| :--- | :--- | ---: | ---: |" + " ---: |" * len(TERM_NAMES),
    ]
    previous = None
    count = 0
    for legs in study.scenarios():
        for m in study.methods(legs):
            runs = [r for r in study.select(legs, m) if r.ok and np.all(np.isfinite(r.terms))]
            if not runs:
                continue
            count += 1
            terms = np.array([r.terms for r in runs])
            tag = Scenario(legs).tag
            scenario = Scenario(legs).table_label
            cells = [scenario if tag != previous else "", method_label(m), str(len(runs))]
            previous = tag
            cells.append(f"{np.median([r.r_gp for r in runs]):.1f}")
            cells += [f"{v:.1f}" for v in np.median(terms, axis=0)]
            lines.append("| " + " | ".join(cells) + " |")
    if not count:
        raise NoData("results.csv has no reward terms (written before they were recorded)")
    return write_text(Path(out) / "table1_terms.md", "\n".join(lines) + "\n")


# -- everything ------------------------------------------------------------------------------
def _stderr_notice(message: str) -> None:
    print(f"hexagait: notice: {message}", file=sys.stderr)


def check_format(fmt: str) -> str:
    if fmt not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; use one of {', '.join(FORMATS)}")
    return fmt


def fig_trials(study: LoadedStudy, out: Path, fmt: str = "png") -> Path:
    """Reward reached against trials on the damaged robot (``figures.trials``)."""
    from hexagait.figures.trials import trials_figure

    return save(trials_figure(study), _fig_path(out, "fig_trials", fmt))


def plot_study(
    study_dir: Path,
    out_dir: Path | None = None,
    fmt: str = "png",
    notice: Callable[[str], None] | None = _stderr_notice,
    study: LoadedStudy | None = None,
) -> list[Path]:
    """Every figure and Table 1 of a study; returns the written files.

    ``study_dir`` is the study directory or its results.csv; ``out_dir`` defaults to
    ``<study>/figures``. A figure whose data the study lacks is skipped with a ``notice``;
    a malformed or missing file the study names is a ValueError, raised before anything
    is written. ``study`` may pass the already loaded study.
    """
    check_format(fmt)
    study = study if study is not None else load_study(Path(study_dir))
    out = ensure_dir(Path(out_dir) if out_dir is not None else study.root / "figures")
    say = notice or (lambda _m: None)
    jobs: list[tuple[str, Callable[[], Path | list[Path]]]] = [
        ("Table 1", lambda: write_table1(study, out)),
        ("Table 1 by term", lambda: write_table1_terms(study, out)),
        ("Fig. 2", lambda: fig02_reference_gaits(out, fmt)),
        ("Fig. 6", lambda: fig06_reference_reward(study.references, out, fmt)),
        ("Fig. 7", lambda: fig07_rewards(study, out, fmt)),
        ("Fig. 8", lambda: fig08_histograms(study, out, fmt)),
        ("Fig. 9", lambda: fig09_paths(study, out, fmt)),
        ("Fig. 10", lambda: fig10_adaptation(study, out, fmt)),
    ]
    for legs in study.scenarios():
        for kind, fn in (("measured", fig_measured), ("expected", fig_expected)):
            jobs.append((_figure_name(kind, legs), partial(fn, study, legs, out, fmt)))
    for legs in study.scenarios():
        jobs.append((_figure_name("gaits", legs), partial(fig_gaits, study, legs, out, fmt)))
    jobs += [
        ("Fig. 20", lambda: fig20_evolution(study, out, fmt)),
        ("Fig. 21", lambda: fig21_evolution_best(study, out, fmt)),
        ("Reward against trials", lambda: fig_trials(study, out, fmt)),
    ]
    written: list[Path] = []
    for name, job in jobs:
        try:
            result = job()
        except NoData as e:
            say(f"{name} skipped: {e}")
            continue
        written += result if isinstance(result, list) else [result]
    return written
