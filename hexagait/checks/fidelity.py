"""Convergence of the simulation: does a number belong to the method or to the solver?

``run_fidelity`` walks a fixed panel of gaits along a ladder of numerical settings (physics
step and solver iterations) and compares every setting with the finest one:

* the panel: the three reference gaits on the intact robot, fixed rhythms with one leg lost,
  and seeded random rhythms (intact and one leg lost, ``random_walks``), each but the reference
  gaits also walked as its mirror image (the mirrored rhythm with the mirror leg lost);
* per walk and setting: r_GP, forward speed (m per MC) and the stance slip ratio;
* per setting: the median and worst relative deviation of r_GP and speed from the finest
  setting over the panel, and the median and worst relative difference of mirror pairs;
* the recommendation: the cheapest setting (fewest force evaluations per control iteration:
  physics steps times the integrator's stages; then fewest physics steps, then fewest solver
  iterations) whose deviations lie within 2 % median and 5 % worst.

A setting is (physics_dt, solver iterations) or (physics_dt, solver iterations, MuJoCo
integrator), so one ladder compares integrators too.

docs/fidelity.md reports the study with the servo model before and after the change.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np

from hexagait.infra import map_batches
from hexagait.methods import score_rhythms
from hexagait.model import MIRROR, REFERENCE_GAITS, Condition, GaitRhythm, P
from hexagait.sim import RunResult, Setup, SimConfig, slip_ratios, window_start

#: Fixed rhythms with one leg lost (swing starts phi_0..phi_5, '-' legs are ignored): two
#: rhythms that exposed the old servo's step dependence, the evolution's best rhythm of each
#: thesis scenario in the earlier study (docs/evolution.md), and the wave gait without a front
#: leg. Each is also walked mirrored.
PANEL_RHYTHMS: tuple[tuple[str, tuple[float, ...], float, int], ...] = (
    ("rhythm-A", (3.1, 1.0, 2.2, 0.0, 0.0, 4.2), 2 * P / 6, 4),
    ("rhythm-B", (0.4, 3.5, 0.0, 0.0, 2.9, 1.6), 2 * P / 6, 2),
    ("evolved-0", (0.0, 4.559, 5.655, 0.0, 1.611, 2.541), 2 * P / 6, 0),
    ("evolved-4", (0.234, 2.715, 4.243, 0.0, 0.0, 2.438), 2 * P / 6, 4),
    ("evolved-2", (5.076, 2.675, 0.0, 0.0, 3.025, 2.449), 2 * P / 6, 2),
    ("wave-0", REFERENCE_GAITS["wave"].phases, P / 6, 0),
)

#: Seeded random rhythms in the panel: this many intact and this many with one leg lost
#: (each also mirrored), drawn by ``random_walks`` from RANDOM_SEED.
RANDOM_WALKS = 4
RANDOM_SEED = 21

#: The default ladder: (physics_dt in seconds, solver iterations); the last is the finest.
DEFAULT_LADDER: tuple[tuple[float, int], ...] = (
    (0.005, 5),
    (0.005, 10),
    (0.005, 50),
    (0.0025, 10),
    (0.0025, 50),
    (0.00125, 10),
    (0.000625, 10),
    (0.0003125, 50),
)
MEDIAN_TOLERANCE = 0.02
WORST_TOLERANCE = 0.05


@dataclass(frozen=True)
class Walk:
    """One panel entry: a rhythm with its lost legs; ``mirror_of`` names its left twin."""

    name: str
    rhythm: GaitRhythm
    amputated: tuple[int, ...]
    mirror_of: str | None = None


def _with_mirror(name: str, rhythm: GaitRhythm, leg: int | None) -> list[Walk]:
    if leg is None:
        return [
            Walk(f"{name}-intact", rhythm, ()),
            Walk(f"{name}-intact-mirrored", rhythm.mirrored(), (), f"{name}-intact"),
        ]
    return [
        Walk(f"{name}-leg{leg}", rhythm, (leg,)),
        Walk(f"{name}-leg{MIRROR[leg]}", rhythm.mirrored(), (MIRROR[leg],), f"{name}-leg{leg}"),
    ]


def random_walks(rng: np.random.Generator, n: int = RANDOM_WALKS) -> list[Walk]:
    """``n`` random rhythms on the intact robot and ``n`` with a random leg lost, each with its
    mirror: swing starts uniform in [0, P), swing duration uniform in [P/6, P/2]."""
    walks = []
    for kind in ("intact", "lost"):
        for k in range(n):
            phases = tuple(float(p) for p in rng.uniform(0.0, P, 6))
            swing = float(rng.uniform(P / 6, P / 2))
            leg = int(rng.integers(6)) if kind == "lost" else None
            name = f"random-{kind}{k}"
            walks += _with_mirror(name, GaitRhythm(phases, swing, name), leg)
    return walks


def panel(random: int = RANDOM_WALKS) -> tuple[Walk, ...]:
    """The reference gaits, PANEL_RHYTHMS and ``random`` seeded random rhythms of each kind."""
    walks = [Walk(f"{g}-intact", r, ()) for g, r in REFERENCE_GAITS.items()]
    for name, phases, swing, leg in PANEL_RHYTHMS:
        walks += _with_mirror(name, GaitRhythm(phases, swing, name), leg)
    walks += random_walks(np.random.default_rng(RANDOM_SEED), random)
    return tuple(walks)


#: Force evaluations per physics step of each MuJoCo integrator (the cost of a setting).
INTEGRATOR_STAGES = {"RK4": 4}


def setting_name(dt: float, iterations: int, integrator: str | None = None) -> str:
    name = f"dt={dt * 1000:g}ms,it={iterations}"
    return name if integrator is None else f"{name},{integrator}"


Rung = tuple[float, int, "str | None"]


def rungs(ladder: Sequence[Sequence[Any]]) -> list[Rung]:
    """Ladder entries as (physics_dt, iterations, integrator or None)."""
    return [(float(r[0]), int(r[1]), str(r[2]) if len(r) > 2 else None) for r in ladder]


def rung_config(sim: SimConfig, rung: Rung) -> SimConfig:
    dt, iterations, integrator = rung
    config = replace(sim, physics_dt=dt, solver_iterations=iterations)
    return config if integrator is None else replace(config, mujoco_integrator=integrator)


def _measures(setup: Setup, res: RunResult) -> dict[str, Any]:
    rec, tr = res.recording, res.trajectory
    out: dict[str, Any] = {"r_gp": res.r_gp, "speed": res.speed, "slip_ratio": None}
    if res.r_gp is not None:
        slip = slip_ratios(rec, tr.s_sw, tr.amputated, setup.morphology, window_start(rec.n))
        out.update(slip)
    return out


def walk_batch(
    base: Setup, walks: tuple[Walk, ...], batch: list[tuple[Rung, int]]
) -> list[dict[str, Any]]:
    """Score (rung, walk index) items (top level, so a pool can pickle it); the walks of one
    rung in one call (batched where the engine batches)."""
    out: list[dict[str, Any]] = [{} for _ in batch]
    by_rung: dict[Rung, list[int]] = {}
    for k, (rung, _) in enumerate(batch):
        by_rung.setdefault(rung, []).append(k)
    for rung, ks in by_rung.items():
        setup = replace(base, sim=rung_config(base.sim, rung))
        chosen = [walks[batch[k][1]] for k in ks]
        results = score_rhythms(
            [(w.rhythm, Condition.of(w.amputated)) for w in chosen], 5, setup, full=True
        )
        for k, res in zip(ks, results, strict=True):
            out[k] = _measures(setup, res)
    return out


def evaluations(config: SimConfig) -> int:
    """Force evaluations per control iteration: physics steps times the integrator's stages
    (MuJoCo's RK4 has four; PyBullet and the other integrators one)."""
    stages = INTEGRATOR_STAGES.get(config.mujoco_integrator, 1) if config.engine == "mujoco" else 1
    return config.steps_per_iteration * stages


def _relative(a: float | None, b: float | None) -> float:
    if a is None or b is None or b == 0:
        return math.inf
    return abs(a - b) / abs(b)


def _stats(values: Sequence[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    return {"median": float(np.median(v)), "worst": float(np.max(v))}


def run_fidelity(
    setup: Setup,
    executor: Any,
    ladder: Sequence[Sequence[Any]] = DEFAULT_LADDER,
    walks: tuple[Walk, ...] | None = None,
    on_batch: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Walk the panel along the ladder; returns the JSON-ready result (see module docstring).

    The finest setting is the one with the most force evaluations per control iteration,
    then the most solver iterations.
    """
    walks = walks or panel()
    ladder = rungs(ladder)
    configs = [rung_config(setup.sim, rung) for rung in ladder]
    items = [(rung, i) for rung in ladder for i in range(len(walks))]
    results = map_batches(executor, partial(walk_batch, setup, walks), items, None, on_batch)
    by_setting = [results[k * len(walks) : (k + 1) * len(walks)] for k in range(len(ladder))]
    # at equal force evaluations fewer steps are cheaper (RK4 at 5 ms: 12 % below
    # implicitfast at 1.25 ms in CPU time, docs/sim2sim.md)
    cost = [(evaluations(c), c.steps_per_iteration, c.solver_iterations) for c in configs]
    finest = max(range(len(ladder)), key=lambda k: cost[k])
    index = {w.name: i for i, w in enumerate(walks)}
    settings = []
    for k, ((dt, it, integrator), config) in enumerate(zip(ladder, configs, strict=True)):
        rows = by_setting[k]
        ref = by_setting[finest]
        dev = {
            key: _stats([_relative(r[key], f[key]) for r, f in zip(rows, ref, strict=True)])
            for key in ("r_gp", "speed")
        }
        mirror = [
            _relative(rows[i]["r_gp"], rows[index[w.mirror_of]]["r_gp"])
            for i, w in enumerate(walks)
            if w.mirror_of
        ]
        within = all(
            dev[key]["median"] <= MEDIAN_TOLERANCE and dev[key]["worst"] <= WORST_TOLERANCE
            for key in dev
        )
        settings.append(
            {
                "name": setting_name(dt, it, integrator),
                "physics_dt": config.step_dt,
                "solver_iterations": it,
                "integrator": integrator,
                "steps_per_iteration": config.steps_per_iteration,
                "deviation": dev,
                "mirror": _stats(mirror) if mirror else None,
                "within_tolerance": within,
                "walks": {w.name: rows[i] for i, w in enumerate(walks)},
            }
        )
    candidates = [k for k in range(len(ladder)) if settings[k]["within_tolerance"]]
    best = min(candidates, key=lambda k: cost[k]) if candidates else None
    return {
        "panel": [
            {
                "name": w.name,
                "phases": list(w.rhythm.phases),
                "swing": w.rhythm.swing,
                "amputated": list(w.amputated),
                "mirror_of": w.mirror_of,
            }
            for w in walks
        ],
        "tolerance": {"median": MEDIAN_TOLERANCE, "worst": WORST_TOLERANCE},
        "finest": settings[finest]["name"],
        "recommended": None if best is None else settings[best]["name"],
        "recommended_setting": None
        if best is None
        else {
            "physics_dt": ladder[best][0],
            "solver_iterations": ladder[best][1],
            **({"mujoco_integrator": ladder[best][2]} if ladder[best][2] else {}),
        },
        "settings": settings,
        "base_setup": setup.as_dict(),
    }
