"""What every figure shares: colours, labels, the phase axis, file names and ``save``.

Figures are ``matplotlib.figure.Figure`` objects made by ``new_figure``: no pyplot, no global
backend, nothing to close; ``save`` writes one atomically.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.layout_engine
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hexagait.infra import atomic_open
from hexagait.model import P, Scenario
from hexagait.study import METHODS, REPLICATE_BESTS, LoadedStudy, NoData

#: One colour per leg, used in every figure.
LEG_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
#: Legs from top to bottom in gait diagrams: left side front to hind, then right side.
DIAGRAM_ORDER = (0, 4, 2, 1, 5, 3)

#: Methods' labels and colours in every figure come from their registry entries
#: (``study.methods.METHODS``: the thesis's colours, Miguel orange, the proposed method green,
#: the evolution blue); the evolutions' bests row is the evolution's, lighter; others grey.
REPLICATE_LABEL, REPLICATE_COLOUR = "evolutions' bests", "#6baed6"
OTHER_COLOUR = "0.4"

#: The thesis's figure numbers of each scenario's (measured map, expected map, gaits).
SCENARIO_FIGURES: dict[tuple[int, ...], tuple[int, int, int]] = {
    (0,): (11, 12, 17),
    (4,): (13, 14, 18),
    (2,): (15, 16, 19),
}
_KIND_INDEX = {"measured": 0, "expected": 1, "gaits": 2}

FORMATS = ("png", "svg", "pdf")
PHASE_TICKS = ([0, P / 3, 2 * P / 3, P], ["0", "2π/3", "4π/3", "2π"])


def method_label(method: str) -> str:
    if method == REPLICATE_BESTS:
        return REPLICATE_LABEL
    return METHODS[method].label if method in METHODS else method


def method_colour(method: str) -> str:
    if method == REPLICATE_BESTS:
        return REPLICATE_COLOUR
    return METHODS[method].colour if method in METHODS else OTHER_COLOUR


def check_format(fmt: str) -> str:
    """The figure format, if it is one of ``FORMATS``; ValueError otherwise."""
    if fmt not in FORMATS:
        raise ValueError(f"unknown figure format {fmt!r}; use one of {', '.join(FORMATS)}")
    return fmt


def new_figure(**kwargs: Any) -> Figure:
    """A figure of its own (``matplotlib.figure.Figure``): no pyplot state, no backend."""
    return Figure(**kwargs)


def save(fig: Figure, path: Path, tight: bool | None = None) -> Path:
    """Write a figure atomically (format from the suffix).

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
    return path


def fig_path(out: Path, name: str, fmt: str) -> Path:
    return Path(out) / f"{name}.{fmt}"


def figure_name(kind: str, legs: tuple[int, ...]) -> str:
    """A scenario's figure file stem: 'fig11_measured_leg0', or 'measured_leg1' for a
    scenario (or a kind) the thesis does not number."""
    numbers = SCENARIO_FIGURES.get(legs)
    index = _KIND_INDEX.get(kind)
    prefix = f"fig{numbers[index]}_" if numbers and index is not None else ""
    return f"{prefix}{kind}_{Scenario(legs).file_tag}"


def phase_axis(ax: Axes, axis: str = "x") -> None:
    """Ticks at multiples of 2π/3 and limits [0, 2π] on the x or y axis."""
    getattr(ax, f"set_{axis}ticks")(*PHASE_TICKS)
    getattr(ax, f"set_{axis}lim")(0, P)


def rad(x: float) -> str:
    """A phase as a multiple of π when it is one of the usual fractions."""
    for num, den, text in ((1, 1, "π"), (2, 3, "2π/3"), (1, 3, "π/3"), (4, 3, "4π/3")):
        if abs(x - num * math.pi / den) < 1e-6:
            return text
    return f"{x:.2f} rad"


def scenario_rows(
    study: LoadedStudy, need: Callable[[tuple[int, ...]], bool]
) -> list[tuple[int, ...]]:
    """The study's scenarios that have what a figure ``need``s; NoData when none has."""
    rows = [s for s in study.scenarios() if need(s)]
    if not rows:
        raise NoData("no scenario has the data")
    return rows
