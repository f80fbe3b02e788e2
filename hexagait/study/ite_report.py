"""IT&E's study rows against the evolution's (its targets, docs/ite.md): per scenario
the median r_GP with its interval and as a percentage of the evolution's median, the trials,
the trials until the best trial reaches the target fraction of the evolution's median, the maps
the runs came from and how far the trials moved the GP from the map (``mboa.posterior_shift``);
and two studies' IT&E rows compared (A12, Mann-Whitney U, Holm over the scenarios): maps built
on another engine against maps built on the one adapted on (the engine gap).

Every interval is the study's: a 95 % percentile bootstrap seeded by the cell's label
(``analysis.evidence``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from hexagait.analysis import Comparison, Interval, best_so_far, compare, holm, median_ci, seeded
from hexagait.model import Scenario
from hexagait.study.evidence import median_interval
from hexagait.study.files import LoadedStudy, read_record, record_file, run_name
from hexagait.study.methods import BY_TRIALS, UPPER_BOUND, by_role

#: The issue's targets: the fraction of the evolution's median r_GP, and the median trials
#: within which IT&E must reach it, for one lost leg and for two.
TARGETS = {1: (0.9, 5), 2: (0.8, 15)}


def target(legs: Sequence[int]) -> tuple[float, int]:
    """(fraction of the evolution's median, trials) IT&E should reach for ``legs``."""
    return TARGETS[min(len(legs), 2)]


def trials_to(history: np.ndarray, threshold: float) -> float:
    """The first trial (1-based) whose best-so-far r_GP reaches ``threshold``; inf if none."""
    reached = np.flatnonzero(np.nan_to_num(best_so_far(history), nan=-np.inf) >= threshold)
    return float(reached[0] + 1) if len(reached) else math.inf


@dataclass(frozen=True)
class IteCell:
    """One scenario's IT&E row against the evolution's median."""

    legs: tuple[int, ...]
    runs: int
    failed: int
    maps: int  # distinct maps among the runs (``map_index`` of their records)
    r_gp: Interval  # median [95 % CI] of the scored runs
    evolution_median: float  # nan: the study has no evolution for the scenario
    fraction: float  # the target fraction of the evolution's median
    trials: Interval  # median trials [CI]
    #: median over the runs of the trials until the target (inf: more than half never did)
    trials_to_target: float
    reached: int  # runs whose best trial reached the target
    posterior_shift: Interval  # median [CI] over the runs; nan when not recorded
    #: each map's median r_GP (in map order): a run's seed only breaks exact UCB ties, so the
    #: runs on one map are one result repeated and the maps are the replicates
    per_map: tuple[float, ...] = ()

    @property
    def percent(self) -> float:
        """IT&E's median r_GP as a percentage of the evolution's median (nan unless that is
        positive)."""
        if not self.evolution_median > 0:
            return math.nan
        return 100.0 * self.r_gp.point / self.evolution_median

    @property
    def met(self) -> bool:
        """Whether the target holds: the target reached in a median of at most the
        target's trials."""
        return self.trials_to_target <= target(self.legs)[1]


def evolution_median(legs: tuple[int, ...], studies: Sequence[LoadedStudy]) -> float:
    """The median r_GP of the evolution's row (its first evolution's best) of the first of
    ``studies`` that evolved for ``legs``; nan if none did."""
    for study in studies:
        evo = [r.r_gp for r in study.select(legs, by_role(UPPER_BOUND), ok_only=True)]
        if evo:
            return float(np.median(evo))
    return math.nan


def ite_cells(study: LoadedStudy, evolution: Sequence[LoadedStudy] = ()) -> list[IteCell]:
    """Each scenario's IT&E row of ``study`` against the evolution's median, taken from the
    first of ``evolution`` that has one for the scenario (default: the study itself), in the
    study's scenario order."""
    sources = list(evolution) or [study]
    ite = by_role(BY_TRIALS)
    out = []
    for legs in study.scenarios():
        runs = study.select(legs, ite)
        if not runs:
            continue
        tag = Scenario(legs).tag
        med = evolution_median(legs, sources)
        fraction = target(legs)[0]
        histories = study.trial_histories.get(legs, [])
        # nan: no positive evolution median (a fraction of a negative r_GP is no target)
        judged = math.isfinite(med) and med > 0
        needed = np.array([trials_to(h, fraction * med) if judged else math.nan for h in histories])
        records = [record_file(study.root, run_name(ite, Scenario(legs), r.run)) for r in runs]
        summaries: list[dict[str, Any]] = [
            read_record(p)["summary"] if p.is_file() else {} for p in records
        ]
        shifts = np.array([s.get("posterior_shift", math.nan) for s in summaries], dtype=float)
        maps = {s.get("map_index", 0) for s in summaries}
        ok = np.array([r.r_gp for r in runs if r.ok])
        by_map: dict[int, list[float]] = {}
        for r, summ in zip(runs, summaries, strict=True):
            if r.ok:
                by_map.setdefault(int(summ.get("map_index", 0)), []).append(r.r_gp)
        out.append(
            IteCell(
                legs=legs,
                runs=len(runs),
                failed=len(runs) - len(ok),
                maps=len(maps),
                r_gp=median_interval(ok, tag, ite),
                evolution_median=med,
                fraction=fraction,
                trials=median_ci([r.trials for r in runs], seeded(f"trials {tag} {ite}")),
                trials_to_target=float(np.median(needed)) if len(needed) else math.nan,
                reached=int(np.isfinite(needed).sum()),
                posterior_shift=median_ci(shifts, seeded(f"shift {tag} {ite}")),
                per_map=tuple(float(np.median(by_map[k])) for k in sorted(by_map)),
            )
        )
    return out


@dataclass(frozen=True)
class GapTest:
    """IT&E from maps of one engine (``x``) against maps of the engine adapted on (``y``)."""

    legs: tuple[int, ...]
    r_gp: Comparison  # A12 of x's r_GP over y's, Mann-Whitney p
    p_holm: float  # Holm over the scenarios


def gap_tests(x: LoadedStudy, y: LoadedStudy) -> list[GapTest]:
    """Per scenario in both studies, IT&E's r_GP of ``x`` against ``y``'s."""
    cells = []
    ite = by_role(BY_TRIALS)
    for legs in x.scenarios():
        a = [r.r_gp for r in x.select(legs, ite, ok_only=True)]
        b = [r.r_gp for r in y.select(legs, ite, ok_only=True)]
        if a and b:
            tag = Scenario(legs).tag
            cells.append((legs, compare(a, b, seeded(f"gap {tag}"))))
    adjusted = [float(p) for p in holm([c.p for _, c in cells])] if cells else []
    return [GapTest(legs, c, float(p)) for (legs, c), p in zip(cells, adjusted, strict=True)]


def as_data(obj: IteCell | GapTest) -> dict[str, Any]:
    """A cell or test as JSON data: non-finite numbers (no data, never reached) as None."""

    def clean(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, float) and not math.isfinite(v):
            return None
        return v

    extra = {"percent": obj.percent, "met": obj.met} if isinstance(obj, IteCell) else {}
    return clean(asdict(obj) | extra)


# -- the Markdown ---------------------------------------------------------------------------
def _num(v: float, digits: int = 1) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}f}"


def _interval(i: Interval, digits: int = 1) -> str:
    if not math.isfinite(i.point):
        return "-"
    return f"{i.point:.{digits}f} [{i.low:.{digits}f}, {i.high:.{digits}f}]"


def cells_markdown(cells: Sequence[IteCell], title: str) -> str:
    """The IT&E table (one row per scenario)."""
    lines = [
        f"### {title}",
        "",
        "| lost | runs (failed) | maps | IT&E median r_GP [95 % CI] | evolution median | "
        "IT&E / evolution | trials, median [CI] | target | trials to target, median | "
        "runs reaching it | posterior shift, median [CI] | per map |",
        "| :--- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | :--- |",
    ]
    for c in cells:
        to = "never (median)" if c.trials_to_target == math.inf else _num(c.trials_to_target, 0)
        pct = f"{c.percent:.1f} %" if math.isfinite(c.percent) else "-"
        lines.append(
            f"| {Scenario(c.legs).tag} | {c.runs} ({c.failed}) | {c.maps} | {_interval(c.r_gp)} "
            f"| {_num(c.evolution_median)} | {pct} | {_interval(c.trials, 0)} | "
            f"{100 * c.fraction:.0f} % in ≤ {target(c.legs)[1]} | {to} | {c.reached} | "
            f"{_interval(c.posterior_shift, 3)} | {', '.join(f'{v:.0f}' for v in c.per_map)} |"
        )
    return "\n".join(lines) + "\n"


def gap_markdown(tests: Sequence[GapTest], x: str, y: str) -> str:
    """The engine-gap table: A12 of x's IT&E r_GP over y's, p, Holm p."""
    lines = [
        f"### IT&E r_GP: {x} against {y}",
        "",
        "| lost | A12 [95 % CI] | p (Mann-Whitney U) | Holm p |",
        "| :--- | ---: | ---: | ---: |",
    ]
    for t in tests:
        lines.append(
            f"| {Scenario(t.legs).tag} | {_interval(t.r_gp.a12, 2)} | {t.r_gp.p:.3g} | "
            f"{t.p_holm:.3g} |"
        )
    return "\n".join(lines) + "\n"
