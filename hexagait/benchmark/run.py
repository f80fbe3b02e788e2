"""The benchmark protocol of docs/benchmark.md: a fixed split of training and held-out test
damages, any agent evaluated on the held-out set, and the project's methods as reference rows.

An **agent** is a callable ``agent(env, seed)`` that adapts by stepping ``env`` (a Gymnasium
environment the benchmark made for one damage): it calls ``env.reset()`` once (the benchmark
fixes the seed and the damage; reset's ``info["damage"]`` tells the agent the damage, as the
study's methods are told which legs are lost) and then steps until the episode is truncated.

* **rhythm track** (``hexagait/HexapodRhythm-v0``, the default): a budget of ``budget``
  trials; a run's score is the best r_GP among its trials (as IT&E's row in the study: the
  best trial's own episode), NaN when every trial failed.
* **joint track** (``hexagait/Hexapod-v0``): one episode of ``max_cycles`` MCs; the score is
  the episode's r_GP (its final five MCs), NaN when it failed.

Reference rows: ``adapt`` and ``miguel`` run through the study's runners
(``hexagait.study.tasks``: the same runs as ``hexagait experiment``), ``evolve``, ``ite`` and
``cmaes`` as agents on the rhythm track (``hexagait.benchmark.agents``).

**Told nothing** (``detect``): no method is told the damage.
A runner's row runs its registry entry's untold method (``MethodEntry.untold``: ``adapt``'s
row is the rule method told by its diagnosis, ``run_detect``; a row without one, such as
``miguel``, which is told nothing anyway, runs as it is). An agent's first trial is the
protocol's: the intact tripod walked by a controller told nothing on the damaged robot
(``diagnosis.untold_walk``, its lost legs lifted by the body), counted as a trial of the
budget and scored; the diagnoser reads that trial's sensing, and reset's ``info["damage"]``
names the diagnosis (``intact`` without an alarm) in place of the damage. Each run records
what was diagnosed (``RunScore.diagnosed``, ``diagnoses.csv``).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import functools
import importlib
import itertools
import math
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from hexagait.analysis import median_ci, seeded
from hexagait.benchmark.protocol import (
    BUDGET,
    SPLITS,
    TEST_DAMAGES,
    TRACK_NAMES,
    BenchmarkConfig,
)
from hexagait.benchmark.protocol import (
    TRAIN_DAMAGES as TRAIN_DAMAGES,  # the protocol's, named here too
)
from hexagait.gym import HEXAPOD_ID, RHYTHM_ID
from hexagait.infra import InlineExecutor, capacity, logs
from hexagait.methods.diagnosis import Diagnoser, diagnose, observations, untold_walk
from hexagait.model import TRIPOD, Damage
from hexagait.sim import SCORE_CYCLES, RunResult, Setup, environment, log_columns
from hexagait.study import METHODS, StudyConfig, Task, names, run_seed, run_task

#: The environment of each track.
TRACKS = dict(zip(TRACK_NAMES, (RHYTHM_ID, HEXAPOD_ID), strict=True))
#: MCs per episode on the joint track.
JOINT_CYCLES = 10
#: Reference rows run by the study's runners rather than as agents: the online methods
#: (``study.methods.METHODS``).
RUNNER_METHODS = names(lambda e: e.online)
SCORE_COLUMNS = ("method", "damage", "run", "seed", "r_gp", "trials")
#: ``diagnoses.csv`` (``--detect``): what each run's method was told by its diagnosis.
DIAGNOSIS_COLUMNS = ("method", "damage", "run", "seed", "diagnosed")

Agent = Callable[[gymnasium.Env, int], Any]


@dataclass(frozen=True)
class RunScore:
    """One run of one method on one damage."""

    method: str
    damage: str
    run: int
    seed: int
    r_gp: float  # NaN: the run failed
    trials: int  # trials on the damaged robot (rhythm track), 0 for an online method
    #: told nothing (``--detect``): the damage its diagnosis told the method ('intact': no
    #: alarm); '' when the method was told the damage, or needs none
    diagnosed: str = ""


def first_alarm(episode: RunResult, setup: Setup) -> str:
    """The damage the shipped diagnoser names at its first alarm over ``episode``'s sensing
    (a fully sensed episode), 'intact' without an alarm."""
    timeline = diagnose(
        observations(log_columns(episode, setup.sim.control_dt)), Diagnoser.shipped()
    )
    alarm = next((d for d in timeline if d.alarm), None)
    return "intact" if alarm is None else alarm.spec


class Protocol(gymnasium.Wrapper):
    """The benchmark's hold on an agent's environment: one reset with the run's seed and
    damage, the trial budget, and a record of every step's reward and info. ``detect``: the
    agent is told nothing; reset walks the protocol's diagnostic trial first (see the
    module's docstring) and its info names the diagnosis."""

    def __init__(
        self,
        env: gymnasium.Env,
        damage: str,
        seed: int,
        budget: int | None,
        detect: bool = False,
    ) -> None:
        super().__init__(env)
        self.damage, self.seed, self.budget, self.detect = damage, seed, budget, detect
        self.rewards: list[float] = []
        self.infos: list[dict[str, Any]] = []
        self.diagnosed = ""  # detect: what the diagnostic trial's diagnosis named
        self._reset = False
        if detect and budget is not None and budget < 2:
            raise ValueError("budget: told nothing, a run spends one trial on the diagnosis")

    @property
    def remaining(self) -> int | None:
        """Trials left of the budget (None: no budget)."""
        return None if self.budget is None else self.budget - len(self.rewards)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if self._reset:
            raise RuntimeError("the benchmark allows one reset per run")
        if options:
            raise ValueError("the benchmark sets the damage; reset takes no options here")
        self._reset = True
        obs, info = self.env.reset(seed=self.seed, options={"damage": [self.damage]})
        if not self.detect:
            return obs, info
        return obs, {**info, **self._diagnostic_trial()}

    def _diagnostic_trial(self) -> dict[str, Any]:
        """The intact tripod walked told nothing on the damaged robot (one trial), and what
        its diagnosis names: reset's info in place of the damage."""
        unwrapped: Any = self.env.unwrapped
        setup: Setup = unwrapped.setup
        damage = Damage.parse([self.damage])
        episode = untold_walk(TRIPOD, damage, 0, SCORE_CYCLES, setup)
        self.diagnosed = first_alarm(episode, setup)
        r = episode.r_gp
        self.rewards.append(float(getattr(unwrapped, "failure_reward", 0.0)) if r is None else r)
        self.infos.append(
            {
                "r_gp": math.nan if r is None else float(r),
                "speed": math.nan if episode.speed is None else episode.speed,
                "status": episode.status,
                "trial": 1,
            }
        )
        return {"damage": self.diagnosed, "diagnostic_trials": 1}

    def step(self, action: Any) -> Any:
        if not self._reset:
            raise RuntimeError("call env.reset() first")
        if self.budget is not None and len(self.rewards) >= self.budget:
            raise RuntimeError(f"the budget of {self.budget} trials is spent")
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.rewards.append(float(reward))
        self.infos.append(info)
        if self.budget is not None and len(self.rewards) >= self.budget:
            truncated = True
        return obs, reward, terminated, truncated, info


def load_agent(spec: str) -> Agent:
    """``module:function`` -> the callable (a one-line ValueError naming the spec)."""
    module, colon, name = spec.partition(":")
    if not colon or not module or not name:
        raise ValueError(f"an agent is module:function, got {spec!r}")
    try:
        found = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot load agent {spec!r}: {e}") from None
    if not callable(found):
        raise ValueError(f"agent {spec!r} is not callable")
    return found


def damages_of(names: Iterable[str]) -> tuple[str, ...]:
    """Split names ('test', 'train') or damage specs -> canonical damage specs."""
    out: list[str] = []
    for name in names:
        for spec in SPLITS.get(name, (name,)):
            out.append(Damage.parse([spec]).spec)
    return tuple(dict.fromkeys(out))


def run_seed_of(damage: str, run: int, root: int = 0) -> int:
    """A run's seed: the same for every agent (common random numbers), its own stream per
    damage (by its CRC-32) and run index."""
    ss = np.random.SeedSequence(root, spawn_key=(zlib.crc32(damage.encode()), run))
    return int(ss.generate_state(1, np.uint32)[0])


def evaluate(
    agent: Agent,
    name: str = "agent",
    damages: Sequence[str] = TEST_DAMAGES,
    runs: int = 5,
    track: str = "rhythm",
    budget: int = BUDGET,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    progress: Callable[[], None] | None = None,
    detect: bool = False,
) -> list[RunScore]:
    """Run ``agent`` ``runs`` times on every damage; one ``RunScore`` per run (``detect``:
    told nothing, the protocol's diagnostic trial first)."""
    _check_track(track, runs, budget, detect)
    out = []
    for damage in damages:
        for run in range(runs):
            out.append(
                evaluate_run(agent, name, damage, run, track, budget, seed, env_kwargs, detect)
            )
            if progress:
                progress()
    return out


def _check_track(track: str, runs: int, budget: int, detect: bool = False) -> None:
    if track not in TRACKS:
        raise ValueError(f"track must be one of {', '.join(TRACKS)}, got {track!r}")
    if runs < 1 or budget < 1:
        raise ValueError("runs and budget must be at least 1")
    if detect and track != TRACK_NAMES[0]:
        raise ValueError("detect: the agents are told nothing on the rhythm track only")
    if detect and budget < 2:
        raise ValueError("budget: told nothing, a run spends one trial on the diagnosis (>= 2)")


def evaluate_run(
    agent: Agent,
    name: str,
    damage: str,
    run: int,
    track: str = "rhythm",
    budget: int = BUDGET,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    detect: bool = False,
) -> RunScore:
    """Run ``run`` of ``agent`` on ``damage``: its own environment, seeded by
    ``run_seed_of``, so that it depends on nothing but its arguments (``detect``: told
    nothing, ``Protocol``'s diagnostic trial first)."""
    kwargs = dict(env_kwargs or {})
    if track == "rhythm":
        kwargs.setdefault("max_trials", budget)
    else:
        kwargs.setdefault("max_cycles", JOINT_CYCLES)
    s = run_seed_of(damage, run, seed)
    env = Protocol(
        gymnasium.make(TRACKS[track], **kwargs),
        damage,
        s,
        budget if track == "rhythm" else None,
        detect,
    )
    try:
        agent(env, s)
        return RunScore(name, damage, run, s, _score(env, track), len(env.rewards), env.diagnosed)
    finally:
        env.close()


def _score(env: Protocol, track: str) -> float:
    values = [i.get("r_gp", math.nan) for i in env.infos]
    if track == "rhythm":
        finite = [v for v in values if math.isfinite(v)]
        return max(finite) if finite else math.nan
    return float(values[-1]) if values and "r_gp" in env.infos[-1] else math.nan


def reference_runs(
    method: str,
    damages: Sequence[str] = TEST_DAMAGES,
    runs: int = 5,
    seed: int = 0,
    setup: Setup | None = None,
    progress: Callable[[], None] | None = None,
    detect: bool = False,
) -> list[RunScore]:
    """``adapt`` or ``miguel`` on every damage through the study's runner (``run_task``): a
    lost-leg damage is the study's amputation scenario, any other a damage point walked
    under the keep policy. Seeds are the study's (``run_seed``). ``detect``: the row's untold
    method (``MethodEntry.untold``), on the row's seeds."""
    if method not in RUNNER_METHODS:
        raise ValueError(f"method must be one of {', '.join(RUNNER_METHODS)}, got {method!r}")
    setup = setup or Setup()
    out = []
    for damage in damages:
        for run in range(runs):
            out.append(reference_run(method, damage, run, seed, setup, detect))
            if progress:
                progress()
    return out


def reference_run(
    method: str, damage: str, run: int, seed: int, setup: Setup, detect: bool = False
) -> RunScore:
    """Run ``run`` of ``adapt`` or ``miguel`` on ``damage`` (see ``reference_runs``)."""
    config = StudyConfig()
    params = {"adapt": config.adapt, "miguel_cycles": config.miguel_cycles, "miguel": config.miguel}
    untold = METHODS[method].untold if detect else ""
    kind = untold or method
    d = Damage.parse([damage])
    if all(i.kind == "lost" for i in d.injuries):
        s = run_seed(seed, method, d.lost, run)
        task = Task(kind, d.lost, run, s)
    else:
        s = run_seed(seed, method, (), run, d.site)
        task = Task(kind, (), run, s, damage=d, policy="keep")
    out = run_task(setup, params, task)
    row, summary = out.row or {}, out.summary or {}
    r = row.get("r_gp")
    diagnosed = str(summary["detect"]["diagnosed"]) if untold else ""
    return RunScore(method, d.spec, run, s, math.nan if r is None else float(r), 0, diagnosed)


def write_scores(path: Path, scores: Sequence[RunScore]) -> Path:
    """``scores.csv``: one row per run (``SCORE_COLUMNS``; r_GP exact, empty when failed)."""
    with logs.atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(SCORE_COLUMNS)
        for x in scores:
            r = "" if math.isnan(x.r_gp) else repr(x.r_gp)
            w.writerow([x.method, x.damage, x.run, x.seed, r, x.trials])
    return path


def write_diagnoses(path: Path, scores: Sequence[RunScore]) -> Path:
    """``diagnoses.csv`` (``detect``): one row per run whose method was told by its
    diagnosis (``DIAGNOSIS_COLUMNS``)."""
    with logs.atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(DIAGNOSIS_COLUMNS)
        for x in scores:
            if x.diagnosed:
                w.writerow([x.method, x.damage, x.run, x.seed, x.diagnosed])
    return path


def read_diagnoses(path: Path) -> dict[tuple[str, str, int], str]:
    """A ``diagnoses.csv``: (method, damage, run) -> the diagnosed damage."""
    with logs.csv_rows(path) as reader:
        header = next(reader, None)
        rows = list(reader)
    if header != list(DIAGNOSIS_COLUMNS):
        raise ValueError(f"{path}: not a benchmark diagnoses.csv (columns {header})")
    return {(m, d, int(r)): g for m, d, r, _, g in rows}


def read_scores(path: Path) -> list[RunScore]:
    """The runs of a ``scores.csv`` (a one-line ValueError naming the file if damaged)."""
    with logs.csv_rows(path) as reader:
        header = next(reader, None)
        rows = list(reader)
    if header != list(SCORE_COLUMNS):
        raise ValueError(f"{path}: not a benchmark scores.csv (columns {header})")
    try:
        return [
            RunScore(m, d, int(r), int(s), float(g) if g else math.nan, int(t))
            for m, d, r, s, g, t in rows
        ]
    except ValueError:
        raise ValueError(f"{path}: malformed scores.csv row") from None


def summary_table(scores: Sequence[RunScore], label: str = "benchmark") -> list[dict[str, Any]]:
    """Per method and damage, and per method over every damage: runs, failures, the median
    r_GP with its 95 % bootstrap interval (``hexagait.analysis.evidence.median_ci``, the
    study's statistics; seeded by the cell's label) and the median trials."""
    methods = list(dict.fromkeys(x.method for x in scores))
    damages = list(dict.fromkeys(x.damage for x in scores))
    rows = []
    for m in methods:
        for d in [*damages, "all"]:
            cell = [x for x in scores if x.method == m and (d == "all" or x.damage == d)]
            if not cell:
                continue
            r = np.array([x.r_gp for x in cell])
            ci = median_ci(r, seeded(f"{label}/{m}/{d}"))
            rows.append(
                {
                    "method": m,
                    "damage": d,
                    "runs": len(cell),
                    "failed": int(np.isnan(r).sum()),
                    "median": ci.point,
                    "low": ci.low,
                    "high": ci.high,
                    "trials": float(np.median([x.trials for x in cell])),
                }
            )
    return rows


def table_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Methods down, damages across: median r_GP [95 % interval] (failed runs)."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    damages = list(dict.fromkeys(r["damage"] for r in rows))
    at = {(r["method"], r["damage"]): r for r in rows}

    def cell(r: Mapping[str, Any] | None) -> str:
        if r is None:
            return ""
        if math.isnan(r["median"]):
            return f"failed ({r['failed']}/{r['runs']})"
        text = f"{r['median']:.0f} [{r['low']:.0f}, {r['high']:.0f}]"
        return text + (f" ({r['failed']} failed)" if r["failed"] else "")

    trials = {m: at[(m, "all")]["trials"] for m in methods if (m, "all") in at}
    head = ["method", "trials", *damages]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in methods:
        t = trials.get(m, math.nan)
        lines.append(
            "| " + " | ".join([m, f"{t:g}", *(cell(at.get((m, d))) for d in damages)]) + " |"
        )
    return "\n".join(lines) + "\n"


#: The reference rows that are agents on the rhythm track: name -> its function in
#: ``hexagait.benchmark.agents`` (a method's row by its registry name; one that adapts from a map is
#: made from it).
AGENTS = {
    "evolve": "evolution",
    "ite": "make_ite",
    "cmaes": "cmaes",
    "tripod": "tripod",
    "random": "random_rhythms",
}
#: The reference rows by name: the study's runners, and agents of ``hexagait.benchmark.agents``.
REFERENCES = (*RUNNER_METHODS, *AGENTS)
SCORES = "scores.csv"
TABLE = "table.md"
SIDECAR = "benchmark.json"
DIAGNOSES = "diagnoses.csv"


def reference_agent(name: str, map_path: Path | None = None) -> Agent:
    """The agent of a reference row that runs on the rhythm track."""
    from hexagait.benchmark import agents

    if name not in AGENTS:
        raise ValueError(f"reference rows are {', '.join(REFERENCES)}, got {name!r}")
    if needs_map(name):
        if map_path is None:
            raise ValueError(f"the {name} reference row needs a behaviour map (map_path)")
        made: Agent = getattr(agents, AGENTS[name])(map_path)
        return made
    agent: Agent = getattr(agents, AGENTS[name])
    return agent


def needs_map(name: str) -> bool:
    """The reference row ``name`` adapts from a behaviour map (its registry entry's)."""
    return name in METHODS and METHODS[name].needs_map


def described(agent: Agent | None) -> dict[str, Any]:
    """What an agent says of itself for the record (its ``describe()``; IT&E: its map), or
    nothing."""
    describe = getattr(agent, "describe", None)
    return dict(describe()) if callable(describe) else {}


def run_one(
    setup: Setup,
    track: str,
    budget: int,
    seed: int,
    unit: tuple[str, Agent | None, str, int],
    detect: bool = False,
) -> RunScore:
    """One run of the benchmark, ``unit = (name, agent, damage, run)``: a reference row of
    the study's runners (agent None) or an agent's run (top level: an executor pickles it);
    ``detect``: told nothing."""
    name, agent, damage, run = unit
    if agent is None:
        return reference_run(name, damage, run, seed, setup, detect)
    kwargs = {"setup": setup}
    return evaluate_run(agent, name, damage, run, track, budget, seed, kwargs, detect)


def run_benchmark(
    methods: Sequence[tuple[str, Agent | None]],
    out: Path,
    damages: Sequence[str] = TEST_DAMAGES,
    runs: int = BenchmarkConfig.runs,
    budget: int = BUDGET,
    seed: int = BenchmarkConfig.seed,
    track: str = BenchmarkConfig.track,
    setup: Setup | None = None,
    resume: bool = False,
    progress: Callable[[], None] | None = None,
    executor: cf.Executor | None = None,
    detect: bool = False,
) -> list[RunScore]:
    """Every method on every damage, ``runs`` times; ``methods`` pairs a row's name with its
    agent (None: ``adapt`` or ``miguel``, run by the study's runner). Each run is one task
    of ``executor`` (default: inline, in this process); an agent must pickle (a top-level
    callable) to run elsewhere. Writes ``scores.csv`` after each finished run and
    ``table.md`` at the end into ``out``; ``resume`` keeps the rows of an earlier
    ``scores.csv`` and runs only the missing (method, damage, run). The rows are in the
    order of ``methods``, ``damages`` and runs (an earlier file's first) whatever the order
    in which the runs finish, so that the files do not depend on the executor.

    ``detect``: every method is told nothing (the module's docstring); ``diagnoses.csv``
    records each run's diagnosis and benchmark.json's config says ``detect``. A resume keeps
    to the earlier run's choice (refused otherwise)."""
    setup = setup or Setup()
    _check_track(track, runs, budget, detect)
    for name, agent in methods:
        if agent is None and name not in RUNNER_METHODS:
            raise ValueError(f"method must be one of {', '.join(RUNNER_METHODS)}, got {name!r}")
    out = logs.ensure_dir(out)
    if (out / SCORES).exists() and not resume:
        raise ValueError(f"{out / SCORES} exists: resume to continue it, or another out")
    kept = read_scores(out / SCORES) if resume and (out / SCORES).exists() else []
    if kept and (out / DIAGNOSES).exists() != detect:
        told = "told nothing (detect)" if not detect else "told the damage"
        raise ValueError(f"{out}: its runs were {told}; resume them the same way")
    if kept and detect:
        diagnosed = read_diagnoses(out / DIAGNOSES)
        kept = [replace(x, diagnosed=diagnosed.get((x.method, x.damage, x.run), "")) for x in kept]
    done = {(x.method, x.damage, x.run) for x in kept}
    units = [
        (name, agent, damage, run)
        for name, agent in methods
        for damage in damages
        for run in range(runs)
        if (name, damage, run) not in done
    ]
    finished: list[RunScore | None] = [None] * len(units)
    ex = executor if executor is not None else InlineExecutor()
    task = functools.partial(run_one, setup, track, budget, seed, detect=detect)
    # at most two runs per worker in flight: an inline executor runs one at a time, and a
    # failed run stops the submission of the rest
    window = 2 * capacity(ex)
    pending: dict[cf.Future[RunScore], int] = {}
    queued = iter(enumerate(units))
    try:
        while True:
            for i, unit in itertools.islice(queued, max(0, window - len(pending))):
                pending[ex.submit(task, unit)] = i
            if not pending:
                break
            ready, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            for future in ready:
                finished[pending.pop(future)] = future.result()
                so_far = [*kept, *(x for x in finished if x is not None)]
                write_scores(out / SCORES, so_far)
                if detect:
                    write_diagnoses(out / DIAGNOSES, so_far)
                if progress:
                    progress()
    except BaseException:
        for future in pending:
            future.cancel()
        raise
    scores = [*kept, *(x for x in finished if x is not None)]
    logs.write_text(out / TABLE, table_markdown(summary_table(scores)))
    config = {
        "methods": [name for name, _ in methods],
        "damages": list(damages),
        "runs": runs,
        "budget": budget,
        "seed": seed,
        "track": track,
        # agents that describe themselves (IT&E: its map), by row
        "agents": {name: d for name, agent in methods if (d := described(agent))},
        # told nothing: only then, so a told run's record is as before
        **({"detect": True} if detect else {}),
    }
    logs.write_sidecar(
        out / SIDECAR,
        "hexagait-benchmark/1",
        config=config,
        setup=setup.as_dict(),
        environment=environment(setup.sim.engine),
    )
    return scores
