"""``hexagait throughput``: episodes per second on every path, and what the loop costs on top of
bare physics.

``run_episode_throughput``: in one process, the same open-loop walks (the intact tripod, lean
sensing, as the evolution scores) on PyBullet, on MuJoCo per step, and on MuJoCo batched
(``episode.play_batch``) on one thread and on every core; repeated and interleaved, medians and
their ratios to PyBullet.

``run_throughput``: time bare engine steps (``Engine.bare_steps``: PyBullet's ``stepSimulation``,
MuJoCo's ``mj_step``) on a fresh world with the same engine settings, then the full scoring
loop (world reset, trajectory, servo torques, sensing, reward) of the intact tripod for the
same number of physics steps. Repeated and interleaved, so slow drift of the machine affects
both sides alike; the reported overhead is the median ratio. Callers may time further
loops of the same walk beside them (``loops``: the Gymnasium environment's, from
``hexagait throughput`` with its gym option), each reported as its median ratio over the engine's
per-step loop: the scoring loop walked one ``advance`` call per MC, as a caller that steps
the engine itself must walk it. On an engine that batches (MuJoCo), whose scoring loop is
one rollout with no Python per iteration, that per-step loop is timed beside it, and each
loop is also reported over the batched scoring loop (docs/gym.md, Overhead).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.methods import score_rhythm, score_rhythms
from hexagait.model import ITERATIONS_PER_MC, NO_DAMAGE, TRIPOD, fixed_rhythm
from hexagait.sim import Setup, batched, parse_terrain, play, score, simulation

#: The clocks of the loop timings: all the loops run in this process, on one thread.
_CLOCK: dict[str, Callable[[], float]] = {"wall": time.perf_counter, "cpu": time.process_time}
CLOCKS = tuple(_CLOCK)


@dataclass(frozen=True)
class ThroughputConfig:
    """How ``hexagait throughput`` times: its defaults, ranges and help."""

    repeats: int = param(
        5, "Timings of each path (interleaved; the medians are reported).", low=1, high=100
    )
    episodes: int = param(16, "Episodes per timing of the episode paths.", low=1, high=10000)
    clock: str = param(
        "wall",
        "How the loop timings (bare physics, the scoring loops, the gym walk) are taken: wall "
        "(time.perf_counter) or cpu (time.process_time: this process's CPU time, which other "
        "jobs on a shared machine disturb far less). The episode paths always use wall time: "
        "the batched path runs threads.",
        choices=CLOCKS,
    )

    def __post_init__(self) -> None:
        check_ranges(self)


def _bare(setup: Setup, steps: int, now: Callable[[], float] = time.perf_counter) -> float:
    sim = simulation(setup)
    tr = fixed_rhythm(TRIPOD, 1, np.zeros(6, bool), setup.mapping)
    sim.reset(tr.targets[0])
    t = now()
    sim.bare_steps(steps)
    return now() - t


def _loop(
    setup: Setup, cycles: int, per_step: bool = False, now: Callable[[], float] = time.perf_counter
) -> float:
    """Seconds of the scoring loop (``score_rhythm``'s walk of the intact tripod, fully
    sensed); ``per_step`` walks it through ``advance`` even on an engine that batches."""
    t = now()
    tr = fixed_rhythm(TRIPOD, cycles * ITERATIONS_PER_MC, np.zeros(6, bool), setup.mapping)
    result = score(tr, play(tr, setup, True, per_step=per_step), setup)
    elapsed = now() - t
    if result.r_gp is None:
        raise RuntimeError(f"benchmark walk failed: {result.status}")
    return elapsed


def _ratios(times: list[float], over: list[float]) -> dict[str, Any]:
    """The median of the repeats' ratios ``times / over``, their range, and the ratio of the
    fastest repeats (the least disturbed by a shared machine)."""
    r = np.array(times) / np.array(over)
    return {
        "": float(np.median(r)),
        "_range": [float(r.min()), float(r.max())],
        "_fastest": float(min(times) / min(over)),
    }


def run_throughput(
    setup: Setup | None = None,
    cycles: int = 5,
    repeats: int = 5,
    loops: Mapping[str, Callable[[Setup, int, Callable[[], float]], float]] | None = None,
    clock: str = "wall",
) -> dict[str, Any]:
    """``loops`` maps a name to a function that walks the intact tripod for ``cycles`` MCs
    in its own way and returns its seconds; each is reported as ``<name>_overhead``, its
    median ratio over the engine's per-step loop (timed in the same repeats; on an engine
    that does not batch, the scoring loop itself), ``<name>_overhead_range`` and
    ``<name>_overhead_fastest``, the ratio of the two loops' fastest repeats (each walk gets
    the ``clock``'s function, ``CLOCKS``, to time itself with). On an engine
    that batches, ``<name>_overhead_batched`` (and its range and fastest) is the same over
    the batched scoring loop, and ``per_step_loop_steps_per_s`` the per-step loop's rate."""
    setup = setup or Setup()
    cfg = setup.sim
    settle = cfg.settle_iterations
    steps = (settle + cycles * ITERATIONS_PER_MC) * cfg.steps_per_iteration
    if clock not in _CLOCK:
        raise ValueError(f"clock: {clock!r} is not one of {', '.join(CLOCKS)}")
    now = _CLOCK[clock]
    loops = dict(loops or {})
    # the yardstick of a loop stepped from Python: timed apart only where the scoring loop
    # is not itself per step
    separate = bool(loops) and batched(setup)
    _loop(setup, cycles, now=now)  # warm-up: imports, first world, caches
    if separate:
        _loop(setup, cycles, per_step=True, now=now)
    for walk in loops.values():
        walk(setup, cycles, now)
    bare, loop, per_step = [], [], []
    extra: dict[str, list[float]] = {name: [] for name in loops}
    for _ in range(repeats):
        bare.append(_bare(setup, steps, now))
        loop.append(_loop(setup, cycles, now=now))
        if separate:
            per_step.append(_loop(setup, cycles, per_step=True, now=now))
        for name, walk in loops.items():
            extra[name].append(walk(setup, cycles, now))
    ratios = np.array(loop) / np.array(bare)
    added: dict[str, Any] = {}
    if separate:
        added["per_step_loop_steps_per_s"] = steps / float(np.median(per_step))
    for name, times in extra.items():
        for key, value in _ratios(times, per_step if separate else loop).items():
            added[f"{name}_overhead{key}"] = value
        if separate:
            for key, value in _ratios(times, loop).items():
                added[f"{name}_overhead_batched{key}"] = value
    return {
        "engine": cfg.engine,
        "clock": clock,
        "physics_steps": steps,
        "repeats": repeats,
        "physics_steps_per_s": steps / float(np.median(bare)),
        "loop_steps_per_s": steps / float(np.median(loop)),
        "overhead": float(np.median(ratios)),
        "overhead_range": [float(ratios.min()), float(ratios.max())],
        "control_dt": cfg.control_dt,
        "physics_dt": cfg.step_dt,
        "steps_per_iteration": cfg.steps_per_iteration,
        "engine_substeps": cfg.engine_substeps,
        "solver_iterations": cfg.solver_iterations,
        **added,
    }


#: The paths ``run_episode_throughput`` times: (name, engine, threads; 0 = per step, -1 = every
#: core).
EPISODE_PATHS = (
    ("pybullet", "pybullet", 0),
    ("mujoco_per_step", "mujoco", 0),
    ("mujoco_batched_1", "mujoco", 1),
    ("mujoco_batched_all", "mujoco", -1),
)


def _episodes(setup: Setup, episodes: int, threads: int) -> float:
    """Seconds for ``episodes`` lean tripod walks, one by one or batched on ``threads``."""
    walks = [(TRIPOD, NO_DAMAGE)] * episodes
    t = time.perf_counter()
    if threads == 0:
        results = [score_rhythm(TRIPOD, NO_DAMAGE, 5, setup, full=False) for _ in range(episodes)]
    else:
        results = score_rhythms(walks, 5, setup, threads)
    elapsed = time.perf_counter() - t
    if any(r.r_gp is None for r in results):
        raise RuntimeError("benchmark walk failed")
    return elapsed


def contacts_per_step(setup: Setup, cycles: int = 5) -> float:
    """The robot's mean contact points with the ground (``Engine.contact_count``) at the end
    of each control iteration of the intact tripod's walk of ``cycles`` MCs on ``setup``'s
    engine and ground (its settle left out): at the default ``physics_dt`` one reading per
    physics step. The walk is played one iteration at a time, the same physics as in one
    call (tests/test_mujoco.py holds the two to each other)."""
    sim = simulation(setup)
    tr = fixed_rhythm(TRIPOD, cycles * ITERATIONS_PER_MC, np.zeros(6, bool), setup.mapping)
    sim.reset(tr.targets[0], False)
    counts = []
    for row in tr.targets:
        if sim.advance(row[None]) != "ok":
            raise RuntimeError(f"benchmark walk failed: {sim.status}")
        counts.append(sim.contact_count())
    return float(np.mean(counts))


def run_episode_throughput(
    setup: Setup | None = None, episodes: int = 16, repeats: int = 3, threads: int | None = None
) -> dict[str, Any]:
    """Episodes per second of every path (``EPISODE_PATHS``) with ``setup``'s settings on each
    engine; ``threads`` is "every core" (default: this process's cores). On a terrain other
    than flat, ``terrain_cost`` is each path's median ratio of its time on the terrain over
    its time on flat ground, timed in the same repeats (and ``terrain_cost_range``), and
    ``terrain_contacts`` each engine's contacts per step on flat ground and on the terrain
    (``contacts_per_step``, one untimed walk each after the timings)."""
    from hexagait.sim import default_threads

    setup = setup or Setup()
    cores = threads or default_threads()
    configs = {e: replace(setup.sim, engine=e) for e in ("pybullet", "mujoco")}
    paths = [(name, engine, cores if t < 0 else t) for name, engine, t in EPISODE_PATHS]
    times: dict[str, list[float]] = {name: [] for name, _, _ in paths}
    # on a terrain, every timing has its twin on flat ground in the same repeat: the cost of
    # the terrain as the ratio of the two (each timing after one untimed episode, as the
    # process keeps one engine and one batcher: the world of the other ground is built then)
    terrain = not parse_terrain(setup.sim.terrain).flat
    flat_times: dict[str, list[float]] = {name: [] for name, _, _ in paths}
    for _name, engine, t in paths:  # warm-up: imports, models, pools
        _episodes(Setup(sim=configs[engine], morphology=setup.morphology), 2, t)
    for _ in range(repeats):
        for name, engine, t in paths:
            run = Setup(sim=configs[engine], morphology=setup.morphology)
            if terrain:
                flat = replace(run, sim=replace(run.sim, terrain="flat", terrain_seed=0))
                _episodes(flat, 1, t)
                flat_times[name].append(_episodes(flat, episodes, t))
                _episodes(run, 1, t)
            times[name].append(_episodes(run, episodes, t))
    rate = {name: episodes / float(np.median(v)) for name, v in times.items()}
    out: dict[str, Any] = {
        "episodes": episodes,
        "repeats": repeats,
        "threads": cores,
        "episodes_per_s": rate,
        "ratio_to_pybullet": {name: r / rate["pybullet"] for name, r in rate.items()},
        "sim": {e: c.as_dict() for e, c in configs.items()},
    }
    if terrain:
        out["terrain_cost"] = {
            name: float(np.median(np.array(times[name]) / np.array(flat_times[name])))
            for name in times
        }
        out["terrain_cost_range"] = {
            name: [float(r.min()), float(r.max())]
            for name in times
            for r in [np.array(times[name]) / np.array(flat_times[name])]
        }
        m = setup.morphology
        out["terrain_contacts"] = {
            engine: {
                "flat": contacts_per_step(
                    Setup(sim=replace(c, terrain="flat", terrain_seed=0), morphology=m)
                ),
                "terrain": contacts_per_step(Setup(sim=c, morphology=m)),
            }
            for engine, c in configs.items()
        }
    return out
