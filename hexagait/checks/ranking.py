"""Does a cheap simulation setting rank gaits as the judge does? (the ranking panel of
``hexagait fidelity``; docs/fidelity.md, "Search cheap, judge accurate")

A search (the evolution's generations, MAP-Elites' episodes) only compares gaits; what it
reports is walked again on the judge. So a search setting must order gaits as the judge
orders them, not reproduce its r_GP. ``run_ranking`` walks a panel of seeded random rhythms
in groups (the intact robot, one leg lost, a graded damage) on every candidate setting and
on each judge, and reports per candidate, judge and group:

* Spearman's rho with its 95 % bootstrap interval (``analysis.evidence.spearman_ci``; a
  failed episode ranks last);
* the share of the judge's top 10 % that the candidate's top 10 % holds
  (``analysis.evidence.top_overlap``);
* the CPU seconds per episode (the workers' process time over the setting's episodes) and
  its ratio to the judge's.

The recommendation is the cheapest candidate, the judges excluded, with rho >= 0.98 and a
top-decile overlap >= 80 % in every group against the judge of its own engine.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.analysis import seeded, spearman_ci, top_overlap
from hexagait.infra import logs, map_batches
from hexagait.methods import score_rhythms
from hexagait.model import SWING_MAX, SWING_MIN, Condition, Damage, GaitRhythm, P
from hexagait.sim import SCORE_CYCLES, Setup, apply_sim_options

#: The judges a user may pick with --sim: PyBullet's default and MuJoCo's default (RK4 5 ms).
JUDGES: dict[str, tuple[str, ...]] = {
    "pybullet": ("engine=pybullet",),
    "mujoco": ("engine=mujoco",),
}
#: The candidate search settings (NAME=VALUE, applied over the run's --sim); the judges'
#: own settings are candidates too, so each judge is ranked against the other.
CANDIDATES: dict[str, tuple[str, ...]] = {
    "mujoco-implicitfast-5ms": ("engine=mujoco", "mujoco_integrator=implicitfast"),
    "mujoco-implicitfast-2.5ms": (
        "engine=mujoco",
        "mujoco_integrator=implicitfast",
        "physics_dt=0.0025",
    ),
    "mujoco-implicit-5ms": ("engine=mujoco", "mujoco_integrator=implicit"),
    "mujoco-rk4-5ms": JUDGES["mujoco"],
    "pybullet-5ms": JUDGES["pybullet"],
}
#: The panel's groups: (name, legs lost from the start, damage spec or "").
GROUPS: tuple[tuple[str, tuple[int, ...], str], ...] = (
    ("intact", (), ""),
    ("leg 0 lost", (0,), ""),
    ("weak:0=0.5", (), "weak:0=0.5"),
)
RHYTHMS = 200
SEED = 30
RHO_TARGET = 0.98
OVERLAP_TARGET = 0.8
TOP_FRACTION = 0.1


@dataclass(frozen=True)
class Item:
    """One episode of the panel: a setting, a group and a rhythm."""

    setting: tuple[str, ...]
    legs: tuple[int, ...]
    damage: str
    phases: tuple[float, ...]
    swing: float


def random_rhythms(count: int, seed: int) -> list[GaitRhythm]:
    """``count`` rhythms: swing starts uniform in [0, P), the swing duration uniform in
    [P/6, P/2] (one seeded Generator)."""
    rng = np.random.default_rng(seed)
    return [
        GaitRhythm(
            tuple(float(p) for p in rng.uniform(0, P, 6)), float(rng.uniform(SWING_MIN, SWING_MAX))
        )
        for _ in range(count)
    ]


def setting_setup(setup: Setup, options: Sequence[str]) -> Setup:
    """``setup`` with a setting's NAME=VALUE options applied over its own."""
    config, morphology = apply_sim_options(options, setup.sim, setup.morphology)
    return replace(setup, sim=config, morphology=morphology)


def walk_batch(setup: Setup, batch: list[Item]) -> list[tuple[float | None, float]]:
    """Each item's r_GP and its share of the CPU seconds of its setting's and group's
    episodes in this batch (top level: picklable); batched where the engine batches."""
    out: list[tuple[float | None, float] | None] = [None] * len(batch)
    groups: dict[tuple, list[int]] = {}
    for i, item in enumerate(batch):
        groups.setdefault((item.setting, item.legs, item.damage), []).append(i)
    for (setting, legs, damage), idx in groups.items():
        run = setting_setup(setup, setting)
        injury = Damage.parse([damage]) if damage else None
        condition = Condition.of(legs, injury)
        walks = [(GaitRhythm(batch[i].phases, batch[i].swing), condition) for i in idx]
        t0 = time.process_time()
        results = score_rhythms(walks, SCORE_CYCLES, run)
        cpu = (time.process_time() - t0) / len(idx)
        for i, res in zip(idx, results, strict=True):
            out[i] = (res.r_gp, cpu)
    return [o for o in out if o is not None]


def run_ranking(
    setup: Setup,
    executor: Any,
    rhythms: int = RHYTHMS,
    seed: int = SEED,
    candidates: dict[str, tuple[str, ...]] | None = None,
    judges: dict[str, tuple[str, ...]] | None = None,
    on_batch: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """The ranking panel (module docstring) on ``executor``: every episode of every setting,
    then the statistics; returns plain data (``rows``: one per candidate, judge and group)."""
    candidates = dict(CANDIDATES if candidates is None else candidates)
    judges = dict(JUDGES if judges is None else judges)
    if rhythms < 10:
        raise ValueError(f"rhythms: must be at least 10 for a top 10 %, got {rhythms}")
    settings = {**candidates}
    for name, options in judges.items():  # a judge that is a candidate is walked once
        if options not in settings.values():
            settings[f"judge-{name}"] = options
    for options in settings.values():  # every setting valid before the first episode
        setting_setup(setup, options)
    panel = random_rhythms(rhythms, seed)
    items = [
        Item(options, legs, damage, r.phases, r.swing)
        for options in settings.values()
        for _, legs, damage in GROUPS
        for r in panel
    ]
    walked = map_batches(executor, partial(walk_batch, setup), items, None, on_batch)
    values: dict[tuple[tuple[str, ...], str], np.ndarray] = {}
    cpu: dict[tuple[str, ...], float] = {}
    for options in settings.values():
        spent = 0.0
        for group, legs, damage in GROUPS:
            at = [
                i
                for i, it in enumerate(items)
                if it.setting == options and (it.legs, it.damage) == (legs, damage)
            ]
            values[options, group] = np.array(
                [math.nan if walked[i][0] is None else walked[i][0] for i in at], dtype=float
            )
            spent += sum(walked[i][1] for i in at)
        cpu[options] = spent / (len(GROUPS) * rhythms)
    rows = []
    for judge, jopts in judges.items():
        for name, options in candidates.items():
            for group, _, _ in GROUPS:
                x, y = values[options, group], values[jopts, group]
                rho = spearman_ci(x, y, seeded(f"ranking {name} {judge} {group}"))
                rows.append(
                    {
                        "judge": judge,
                        "setting": name,
                        "group": group,
                        "rho": rho.point,
                        "rho_low": rho.low,
                        "rho_high": rho.high,
                        "top10_overlap": top_overlap(x, y, TOP_FRACTION),
                        "failed": int(np.isnan(x).sum()),
                        "judge_failed": int(np.isnan(y).sum()),
                        "cpu_per_episode_s": cpu[options],
                        "cpu_ratio_to_judge": cpu[options] / cpu[jopts],
                    }
                )
    return {
        "rhythms": rhythms,
        "seed": seed,
        "groups": [{"name": g, "lost": list(legs), "damage": d} for g, legs, d in GROUPS],
        "candidates": {k: list(v) for k, v in candidates.items()},
        "judges": {k: list(v) for k, v in judges.items()},
        "targets": {"rho": RHO_TARGET, "top10_overlap": OVERLAP_TARGET},
        "setup": setup.as_dict(),
        "rows": rows,
        "recommended": recommended(rows, candidates, judges),
    }


def _engine(options: Sequence[str]) -> str:
    engines = [o.partition("=")[2] for o in options if o.startswith("engine=")]
    return engines[-1] if engines else "pybullet"


def recommended(
    rows: list[dict[str, Any]],
    candidates: dict[str, tuple[str, ...]],
    judges: dict[str, tuple[str, ...]],
) -> str | None:
    """The cheapest candidate (CPU per episode), the judges' own settings excluded, that
    meets both targets in every group against the judge of its own engine."""
    passing = []
    for name, options in candidates.items():
        if options in judges.values():
            continue
        own = [j for j, jopts in judges.items() if _engine(jopts) == _engine(options)]
        mine = [r for r in rows if r["setting"] == name and r["judge"] in own]
        if mine and all(
            r["rho"] >= RHO_TARGET and r["top10_overlap"] >= OVERLAP_TARGET for r in mine
        ):
            passing.append((mine[0]["cpu_per_episode_s"], name))
    return min(passing)[1] if passing else None


COLUMNS = (
    "judge",
    "setting",
    "group",
    "rho",
    "rho_low",
    "rho_high",
    "top10_overlap",
    "failed",
    "judge_failed",
    "cpu_per_episode_s",
    "cpu_ratio_to_judge",
)


def ranking_markdown(data: dict[str, Any]) -> str:
    """The panel's table, one row per judge, candidate and group."""
    lines = [
        f"{data['rhythms']} random rhythms (seed {data['seed']}) per group; rho with its 95 % "
        "bootstrap interval; top 10 %: the share of the judge's best decile the setting's "
        "best decile holds; CPU per episode in the workers.",
        "",
        "| judge | setting | group | Spearman rho [95 % CI] | top 10 % | failed "
        "| CPU/episode | CPU vs judge |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in data["rows"]:
        lines.append(
            f"| {r['judge']} | {r['setting']} | {r['group']} | {r['rho']:.3f} "
            f"[{r['rho_low']:.3f}, {r['rho_high']:.3f}] | {100 * r['top10_overlap']:.0f} % | "
            f"{r['failed']} | {1000 * r['cpu_per_episode_s']:.0f} ms | "
            f"{r['cpu_ratio_to_judge']:.2f} |"
        )
    lines += ["", f"recommended: {data['recommended'] or 'none meets both targets'}"]
    return "\n".join(lines) + "\n"


def write_ranking(out: Path, data: dict[str, Any]) -> dict[str, Path]:
    """``ranking.json`` (everything), ``ranking.csv`` (``COLUMNS``, one row per judge,
    setting and group) and ``ranking.md`` (``ranking_markdown``) into ``out``."""
    out = logs.ensure_dir(Path(out))
    paths = {"json": out / "ranking.json", "csv": out / "ranking.csv", "md": out / "ranking.md"}
    logs.write_sidecar(paths["json"], "hexagait-ranking/1", **data)
    with logs.atomic_open(paths["csv"]) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        for r in data["rows"]:
            w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in COLUMNS])
    with logs.atomic_open(paths["md"]) as f:
        f.write(ranking_markdown(data))
    return paths
