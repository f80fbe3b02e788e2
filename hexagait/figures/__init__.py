"""Figures drawn from the files a run or a study writes (never from in-memory state).

``plot_run`` turns one run's per-iteration CSV into a figure of its adaptation; ``plot_study``
turns a study directory (its layout: :mod:`hexagait.study.files`) into the figures and
Table 1 of the thesis (ch. 6). Everything is read and checked before anything is drawn; a
figure whose data are absent is skipped with a notice.

One module per figure family: ``common`` (colours, labels, ``save``), ``run``, ``rewards``
(Figs. 6-8), ``paths`` (9), ``adaptation`` (10), ``maps`` (11-16), ``gaits`` (2, 17-19),
``evolution`` (20-21), ``trials`` (reward against trials on the damaged robot), ``tables``
(Table 1), ``damage`` (the severity study), ``render`` (GIFs of a logged walk), ``ite``
(``hexagait map``'s behaviour map), ``fidelity`` (the convergence study). Their
``draw_*(ax, ...)`` functions draw one panel onto a given axes, their ``*_figure`` functions
lay panels out on a ``matplotlib.figure.Figure`` (no pyplot: importing hexagait leaves
matplotlib's global state alone), and the caller saves. A study's family joins ``hexagait
plot`` with one entry in ``OUTPUTS``. Only this package imports matplotlib.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from hexagait.figures import (
    adaptation,
    damage,
    evolution,
    gaits,
    maps,
    paths,
    rewards,
    tables,
    trials,
)
from hexagait.figures.common import FORMATS, check_format, figure_name
from hexagait.figures.run import plot_run
from hexagait.infra import ensure_dir, lazy_names
from hexagait.study import LoadedStudy, NoData, load_study


class Output(NamedTuple):
    """One entry of ``plot_study``'s registry.

    ``draw(study, out, fmt)`` writes its files into ``out`` and returns them (a path or a
    list); a ``per_scenario`` entry is ``draw(study, legs, out, fmt)``, called for each of
    the study's scenarios and named in notices by ``figure_name(name, legs)``. A draw raises
    ``NoData`` when the study lacks its data (it is then skipped with a notice).
    """

    name: str
    draw: Callable[..., Path | list[Path]]
    per_scenario: bool = False


#: What ``plot_study`` writes, in order: Table 1, Figs. 2 and 6-10, the pair maps (11-16)
#: and gaits (17-19) of each scenario, the evolution (20-21), the severity study's figures,
#: reward against trials on the damaged robot (all four methods).
OUTPUTS: list[Output] = [
    Output("Table 1", lambda study, out, fmt: tables.write_table1(study, out)),
    Output("Table 1 by term", lambda study, out, fmt: tables.write_table1_terms(study, out)),
    Output("Table 1 by pair", lambda study, out, fmt: tables.write_table1_pairs(study, out)),
    Output("Fig. 2", gaits.fig02_reference_gaits),
    Output("Fig. 6", rewards.fig06_reference_reward),
    Output("Fig. 7", rewards.fig07_rewards),
    Output("Fig. 8", rewards.fig08_histograms),
    Output("Probability of improvement", rewards.fig_improvement),
    Output("Fig. 9", paths.fig09_paths),
    Output("Fig. 10", adaptation.fig10_adaptation),
    Output("measured", maps.fig_measured, per_scenario=True),
    Output("expected", maps.fig_expected, per_scenario=True),
    Output("gaits", gaits.fig_gaits, per_scenario=True),
    Output("Fig. 20", evolution.fig20_evolution),
    Output("Fig. 21", evolution.fig21_evolution_best),
    Output("Severity study", damage.plot_damage),
    Output("Reward against trials", trials.fig_trials),
]


def _stderr_notice(message: str) -> None:
    print(f"hexagait: notice: {message}", file=sys.stderr)


def plot_study(
    study_dir: Path,
    out_dir: Path | None = None,
    fmt: str = "png",
    notice: Callable[[str], None] | None = _stderr_notice,
    study: LoadedStudy | None = None,
) -> list[Path]:
    """Every figure and Table 1 of a study (``OUTPUTS``); returns the written files.

    ``study_dir`` is the study directory or its results.csv; ``out_dir`` defaults to
    ``<study>/figures``. A figure whose data the study lacks is skipped with a ``notice``;
    a malformed or missing file the study names is a ValueError, raised before anything
    is written. ``study`` may pass the already loaded study.
    """
    check_format(fmt)
    study = study if study is not None else load_study(Path(study_dir))
    out = ensure_dir(Path(out_dir) if out_dir is not None else study.root / "figures")
    say = notice or (lambda _m: None)
    jobs: list[tuple[str, Callable[[], Path | list[Path]]]] = []
    job: Callable[[], Path | list[Path]]
    for entry in OUTPUTS:
        if entry.per_scenario:
            for legs in study.scenarios():
                job = partial(entry.draw, study, legs, out, fmt)
                jobs.append((figure_name(entry.name, legs), job))
        else:
            job = partial(entry.draw, study, out, fmt)
            jobs.append((entry.name, job))
    written: list[Path] = []
    for name, job in jobs:
        try:
            result = job()
        except NoData as e:
            say(f"{name} skipped: {e}")
            continue
        written += result if isinstance(result, list) else [result]
    return written


if TYPE_CHECKING:
    from hexagait.figures.fidelity import save_fidelity
    from hexagait.figures.ite import save_map
    from hexagait.figures.render import render_log

#: The names that load on first use (PEP 562), and the module that owns each.
_OWNERS = {
    "render_log": "hexagait.figures.render",
    "save_fidelity": "hexagait.figures.fidelity",
    "save_map": "hexagait.figures.ite",
}

__all__ = [
    "FORMATS",
    "OUTPUTS",
    "Output",
    "check_format",
    "plot_run",
    "plot_study",
    "render_log",
    "save_fidelity",
    "save_map",
]

__getattr__ = lazy_names(__name__, _OWNERS)
