"""The competitor's sensitivity to its feedback weight alpha (``hexagait miguel``'s sweep):
fixed alphas and the learned one with either learner, over seeds, on any
executor (docs/results.md)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hexagait.methods.miguel import (
    DEFAULT_CYCLES,
    LEARNERS,
    MiguelParams,
    config,
    run_miguel,
)
from hexagait.model import Condition, check_walkable
from hexagait.sim import Setup, check_cycles


# -- the feedback-weight sweep ------------------------------------------------------------------
@dataclass(frozen=True)
class SweepCondition:
    """One column of the sweep: alpha held fixed, or learned with one learner."""

    label: str  # "alpha-0.02" or "learned-rescaled": also the subdirectory's name
    fixed_alpha: float | None
    learner: str


def sweep_conditions(
    alphas: Iterable[float], learners: Iterable[str] = ("rescaled",)
) -> list[SweepCondition]:
    """The fixed weights in the order given, then the learned weight with each learner."""
    out = []
    for a in alphas:
        a = float(a)
        if not math.isfinite(a):
            raise ValueError(f"`alphas`: {a} is not a finite number")
        out.append(SweepCondition(f"alpha-{a:g}", a, "rescaled"))
    for learner in learners:
        if learner not in LEARNERS:
            raise ValueError(f"learners: must be among {', '.join(LEARNERS)}, got {learner!r}")
        out.append(SweepCondition(f"learned-{learner}", None, learner))
    labels = [c.label for c in out]
    if len(set(labels)) != len(labels):
        raise ValueError("`alphas` and `learners`: each value may appear once")
    return out


def parse_seeds(text: str) -> tuple[int, ...]:
    """'0-9', '3' or '0,2,5-7' -> seeds in the order given, each at most once."""
    seeds: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        lo, sep, hi = part.partition("-")
        try:
            a, b = (int(lo), int(hi)) if sep else (int(part), int(part))
        except ValueError:
            raise ValueError(f"`seeds`: {part!r} is not a seed or a range like 0-9") from None
        if a < 0 or b < a:
            raise ValueError(f"`seeds`: {part!r} is not a range of seeds >= 0 like 0-9")
        seeds += [s for s in range(a, b + 1) if s not in seeds]
    return tuple(seeds)


def parse_alphas(text: str) -> tuple[float, ...]:
    """'0,0.01,0.3' -> the fixed feedback weights of a sweep."""
    try:
        return tuple(float(p) for p in text.split(",") if p.strip())
    except ValueError:
        raise ValueError(f"`alphas`: {text!r} is not a comma list of numbers") from None


def _sweep_run(
    amputated: tuple[int, ...],
    cycles: int,
    setup: Setup,
    params: MiguelParams,
    out: str | None,
    batch: list[tuple[SweepCondition, int]],
) -> list[dict[str, Any]]:
    """Run a batch of (condition, seed) of a sweep in this process (top level: picklable)."""
    from pathlib import Path

    from hexagait.sim import write_run

    rows = []
    for cond, seed in batch:
        p = replace(params, fixed_alpha=cond.fixed_alpha, learner=cond.learner)
        result, data = run_miguel(Condition.of(amputated), seed, cycles, setup, p)
        if out is not None:
            write_run(
                Path(out) / cond.label / f"seed{seed}",
                "log",
                result,
                data,
                config(p, amputated, seed, cycles),
                setup,
            )
        rows.append(
            {
                "condition": cond.label,
                "fixed_alpha": cond.fixed_alpha,
                "learner": cond.learner,
                "seed": seed,
                "r_gp": data["r_gp"],
                "status": data["status"],
                "speed": data["speed_m_per_mc"],
                "swing": data["swing"],
                "alpha": data["alpha"],
                "reward_terms": data["reward_terms"],
            }
        )
    return rows


def _median(values: list[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def run_alpha_sweep(
    amputated: Iterable[int],
    alphas: Iterable[float],
    seeds: Iterable[int],
    cycles: int = DEFAULT_CYCLES,
    setup: Setup | None = None,
    params: MiguelParams | None = None,
    learners: Iterable[str] = ("rescaled",),
    executor: Any = None,
    out: Any = None,
) -> dict[str, Any]:
    """r_GP of the competitor with alpha held at each of ``alphas`` and learned with each of
    ``learners``, over ``seeds``; ``params`` gives everything else (e.g. the drive).

    Runs on ``executor`` (``parallel.make_executor``; inline without one); with ``out`` every
    run's log and sidecar go to ``out/<condition>/seed<S>/`` and the summary to
    ``out/sweep.json`` and ``out/sweep.csv``. Returns the summary: per condition the runs
    and the median r_GP and speed over the scored ones.
    """
    from functools import partial
    from pathlib import Path

    from hexagait.infra import logs, make_executor, map_batches

    legs = check_walkable(amputated)
    setup = setup or Setup()
    params = params or MiguelParams()
    check_cycles(cycles)
    conds = sweep_conditions(alphas, learners)
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ValueError("`seeds`: give at least one seed")
    if out is not None:
        out = logs.ensure_dir(Path(out))
    tasks = [(c, s) for c in conds for s in seeds]
    ex = executor if executor is not None else make_executor("inline")
    fn = partial(_sweep_run, legs, cycles, setup, params, None if out is None else str(out))
    rows = map_batches(ex, fn, tasks)
    conditions = []
    for c in conds:
        runs = [r for r in rows if r["condition"] == c.label]
        conditions.append(
            {
                "condition": c.label,
                "fixed_alpha": c.fixed_alpha,
                "learner": c.learner,
                "median_r_gp": _median([r["r_gp"] for r in runs]),
                "median_speed": _median([r["speed"] for r in runs]),
                "failed": sum(r["r_gp"] is None for r in runs),
                "runs": runs,
            }
        )
    summary = {
        "amputated": list(legs),
        "seeds": list(seeds),
        "cycles": cycles,
        "drive": params.drive,
        "conditions": conditions,
    }
    if out is not None:
        logs.write_sidecar(
            out / "sweep.json", "hexagait-alpha-sweep/1", summary=summary, params=params.as_dict()
        )
        logs.write_text(out / "sweep.csv", sweep_csv(summary))
    return summary


def sweep_csv(summary: dict[str, Any]) -> str:
    """One row per run of a sweep: condition, seed, r_GP, speed and the reward terms."""
    from hexagait.sim import TERM_COLUMNS, TERM_NAMES

    def cell(v: Any) -> str:
        return "" if v is None else repr(v) if isinstance(v, float) else str(v)

    head = ["condition", "fixed_alpha", "learner", "seed", "r_gp", "status", "speed", "swing"]
    head += list(TERM_COLUMNS)
    lines = [",".join(head)]
    for c in summary["conditions"]:
        for r in c["runs"]:
            terms = r["reward_terms"] or {}
            vals = [r["condition"], r["fixed_alpha"], r["learner"], r["seed"], r["r_gp"]]
            vals += [r["status"], r["speed"], r["swing"]] + [terms.get(n) for n in TERM_NAMES]
            lines.append(",".join(cell(v) for v in vals))
    return "\n".join(lines) + "\n"


def sweep_markdown(summaries: Iterable[dict[str, Any]]) -> str:
    """Sweeps of several scenarios (``run_alpha_sweep`` summaries, one drive each) as Markdown:
    median r_GP per condition and scenario, one table per drive, then the median final alpha
    of the functional legs for the learned conditions."""
    by_drive: dict[str, list[dict[str, Any]]] = {}
    for s in summaries:
        by_drive.setdefault(s["drive"], []).append(s)

    def scenario(s: dict[str, Any]) -> str:
        return "intact" if not s["amputated"] else "leg " + "+".join(map(str, s["amputated"]))

    def num(v: float | None, fmt: str) -> str:
        return "–" if v is None else format(v, fmt)

    lines: list[str] = []
    for drive, sweeps in by_drive.items():
        seeds = sorted({len(s["seeds"]) for s in sweeps})
        lines += [
            f"Median r_GP, drive `{drive}` ({'/'.join(map(str, seeds))} seeds per cell; "
            "failed runs, if any, in brackets):",
            "",
            "| α | " + " | ".join(scenario(s) for s in sweeps) + " |",
            "| :--- |" + " ---: |" * len(sweeps),
        ]
        labels = [c["condition"] for c in sweeps[0]["conditions"]]
        for label in labels:
            cells = []
            for s in sweeps:
                c = next((c for c in s["conditions"] if c["condition"] == label), None)
                if c is None:
                    cells.append("")
                    continue
                failed = f" ({c['failed']})" if c["failed"] else ""
                cells.append(num(c["median_r_gp"], ".0f") + failed)
            name = label.removeprefix("alpha-")
            if name.startswith("learned-"):
                name = f"learned, {name.removeprefix('learned-')} learner"
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
        lines.append("")
        learned = [c for c in sweeps[0]["conditions"] if c["fixed_alpha"] is None]
        if learned:
            lines += [
                f"Median final α of the functional legs (all legs and seeds), drive `{drive}`:",
                "",
                "| learner | " + " | ".join(scenario(s) for s in sweeps) + " |",
                "| :--- |" + " ---: |" * len(sweeps),
            ]
            for c0 in learned:
                cells = []
                for s in sweeps:
                    c = next(c for c in s["conditions"] if c["condition"] == c0["condition"])
                    a = [x for r in c["runs"] for x in r["alpha"] if x is not None]
                    lo = f" [{min(a):.3f}, {max(a):.3f}]" if a else ""
                    cells.append(num(float(np.median(a)) if a else None, ".4f") + lo)
                lines.append(f"| {c0['learner']} | " + " | ".join(cells) + " |")
            lines.append("")
    return "\n".join(lines)
