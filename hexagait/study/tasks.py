"""The study's unit of work: a ``Task``, run in a worker by the runner its kind names.

Each method's runner (``study.methods.METHODS``: its entry names it) is a function
``(setup, params, task) -> MethodResult``; ``Task.method`` names the method a task counts for.
``run_task`` turns that into a :class:`TaskOutput`:
the run's results.csv row, its summary and its path columns, all plain data that pickles
back to the parent process.

Every summary says how many trials its run spent on the damaged robot (``trials``, the
results.csv column): 0 for adapt (it adapts while walking) and miguel (it senses during its
MCs but tries no candidate gait), the evolution's evaluations for each of its re-walked best
(``Task.trials``), and the M-BOA trials for ite.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexagait.methods import reward_terms_json, run_adapt, run_detect, score_rhythm
from hexagait.methods.ite import (
    DEFAULT_ENTRY,
    MapEvaluation,
    measured,
    run_hybrid,
    run_ite,
    score_gait,
    walk_told,
)
from hexagait.methods.miguel import run_miguel
from hexagait.model import LIMP, NO_DAMAGE, REFERENCE_GAITS, Condition, Damage, GaitRhythm, Scenario
from hexagait.sim import (
    SCORE_CYCLES,
    TERM_COLUMNS,
    TERM_NAMES,
    RunResult,
    Setup,
    log_columns,
    window_start,
)
from hexagait.study.files import PATH_COLUMNS, run_name
from hexagait.study.methods import METHODS, MethodResult


@dataclass(frozen=True)
class Task:
    """One simulation of the study, small enough to send to a worker."""

    kind: str  # a key of RUNNERS, or "reference"
    legs: tuple[int, ...]
    run: int
    seed: int
    phases: tuple[float, ...] = ()  # rescore: the individual's six swing starts
    swing: float = 0.0
    gait: str = ""  # reference: the gait's name
    damage: Damage | None = None  # a damage point's damage; None for an amputation
    policy: str = ""  # with a damage: keep, drop or limp
    trials: int = 0  # rescore: the evaluations its evolution spent on the damaged robot
    replicate: int = 0  # rescore: the index of its evolution (files.RESULT_COLUMNS' replicate)

    @property
    def scenario(self) -> Scenario:
        """The amputation scenario, or the damage point (its ``lost``: the legs told lost)."""
        if self.damage is None:
            return Scenario(self.legs)
        return Scenario.damaged(self.damage, self.policy)

    @property
    def condition(self) -> Condition:
        """The condition the task's method runs under (``Scenario.condition``)."""
        return self.scenario.condition

    @property
    def method(self) -> str:
        """The results.csv method the task's run counts for (an evolution's, for a re-walk)."""
        return next((m for m, e in METHODS.items() if e.task_kind == self.kind), self.kind)

    @property
    def name(self) -> str:
        """The stem of the run's files (``files.run_name``), or the reference gait."""
        if self.kind == "reference":
            return self.gait
        return run_name(self.method, self.scenario, self.run)


@dataclass(frozen=True)
class TaskOutput:
    """What a finished task sends back: a run (row, summary, path) or a reference log."""

    task: Task
    row: Mapping[str, Any] | None = None
    summary: Mapping[str, Any] | None = None
    path: Mapping[str, list[float]] | None = None
    log: Mapping[str, np.ndarray] | None = None  # reference gaits only


Runner = Callable[[Setup, Mapping[str, Any], Task], MethodResult]


def run_rules(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """The coordination-rule method (``methods.adapt``)."""
    result, summary = run_adapt(task.condition, task.seed, setup, params["adapt"])
    return MethodResult(result, {**summary, "trials": 0})


def run_rules_untold(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """The coordination-rule method told nothing (``methods.adapt_detect``): the damage
    strikes untold, and the diagnosis of the robot's own sensing tells the rules; at a damage
    point they treat a diagnosed damage as the point's policy says, in an amputation
    scenario as limp (the rules' most capable policy; a lost leg is adapted to under any)."""
    policy = task.policy if task.damage is not None else LIMP
    adapt_params = params["adapt"]
    result, summary = run_detect(
        task.condition.damage, task.seed, setup, adapt_params, None, policy
    )
    return MethodResult(result, {**summary, "trials": 0})


def run_competitor(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """The competitor; at a damage point it is not told of the damage (keep: its load
    feedback copes), or (drop) the damaged leg is given up as a lost one: its controller
    removed, the leg lifted (its joint damage still acts, as for adapt's drop)."""
    cycles, miguel = params["miguel_cycles"], params["miguel"]
    result, summary = run_miguel(task.condition, task.seed, cycles, setup, miguel)
    if task.damage is not None:
        summary["policy"] = task.policy
    return MethodResult(result, {**summary, "trials": 0})


def rescore(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """An evolved individual walked again (its reward must equal the evolution's); at a
    damage point on the damaged robot, with the legs its policy gives up lifted."""
    rhythm = GaitRhythm(task.phases, task.swing, "evolved")
    result = score_rhythm(rhythm, task.condition, setup=setup)
    amp = task.scenario.damage_vector
    summary = {
        "phases": [None if amp[i] else task.phases[i] for i in range(len(amp))],
        "swing": task.swing,
        "cycles": SCORE_CYCLES,
        "r_gp": result.r_gp,
        "trials": task.trials,
    }
    return MethodResult(result, summary)


def map_index(run: int, maps: int) -> int:
    """The map of ite run ``run`` among ``maps`` maps: run r adapts from map r mod maps, so the
    runs spread evenly over the maps (the first run of each scenario on the first map)."""
    return run % maps


def run_ite_task(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """M-BOA over the study's maps (``params["maps"]``, ``BehaviourMap``s; run r on map r mod
    their number, ``map_index``) on the damaged robot; at a damage point with the damage
    acting, and under drop the damaged leg lifted as a lost one (its joint damage still
    acting, as for the other methods).

    The run's result is its best trial's own episode (the simulation is deterministic, so
    walking that gait again would give the same episode): its r_GP, speed, reward terms and
    scored path. When every trial failed, the last trial's episode stands for the run."""
    evaluate, episodes = _trials(setup, params, task)
    ite, history = run_ite(
        task_map(params, task)[1], task.condition, task.seed, setup, params["ite"], evaluate
    )
    return _map_run(params, task, ite, history, episodes)


def run_hybrid_task(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """The hybrid (``methods.ite.hybrid``): the rule method's run, then M-BOA told its gait.
    Its result is the best gait's episode, the rule gait's own (its adapt run, or its trial)
    when no trial beat it."""
    return _hybrid(setup, params, task, detect=False)


def run_hybrid_untold(setup: Setup, params: Mapping[str, Any], task: Task) -> MethodResult:
    """The hybrid told nothing (``methods.ite.hybrid``, ``detect``): the untold rule method's
    run (``run_detect``, as ``run_rules_untold``), then M-BOA told the diagnosed condition, its
    trials on the task's truly damaged robot. Its result as ``run_hybrid_task``'s."""
    return _hybrid(setup, params, task, detect=True)


def _hybrid(setup: Setup, params: Mapping[str, Any], task: Task, detect: bool) -> MethodResult:
    bmap = task_map(params, task)[1]
    episodes: dict[int, RunResult] = {}

    def trials(told: Condition):
        def evaluate(j: int) -> MapEvaluation:
            episodes[j] = walk_told(bmap.gaits[j], task.condition, told, setup)
            return measured(episodes[j], setup)

        return evaluate

    ite, history, rules = run_hybrid(
        bmap,
        task.condition,
        task.seed,
        setup,
        params["ite"],
        params["adapt"],
        params.get("hybrid_entry", DEFAULT_ENTRY),
        trials,
        detect,
    )
    best = ite["best"]
    last = history[-1]["map_row"] if history else -1
    if (best["map_row"] is None) if best is not None else last == -1:
        # the rule gait is the answer (or every trial failed and the last was the rule gait's)
        rhythm = GaitRhythm(tuple(ite["rules"]["phases"]), ite["rules"]["swing"], "rules")
        return _summarised(task, rules, rhythm, ite, history, params)
    return _map_run(params, task, ite, history, episodes)


def task_map(params: Mapping[str, Any], task: Task) -> tuple[int, Any]:
    """A run's map among the study's (``map_index``): its index and the map."""
    k = map_index(task.run, len(params["maps"]))
    return k, params["maps"][k]


def _trials(setup: Setup, params: Mapping[str, Any], task: Task):
    """The trials' evaluator on the task's damaged robot, and the episodes it walked."""
    bmap = task_map(params, task)[1]
    episodes: dict[int, RunResult] = {}
    condition = task.condition

    def evaluate(j: int) -> MapEvaluation:
        episodes[j] = score_gait(bmap.gaits[j], condition, setup)
        return measured(episodes[j], setup)

    return evaluate, episodes


def _map_run(
    params: Mapping[str, Any],
    task: Task,
    ite: dict[str, Any],
    history: list[dict[str, Any]],
    episodes: dict[int, RunResult],
) -> MethodResult:
    """A run's result from its best map elite's episode (the last trial's if all failed)."""
    best = ite["best"]
    j = best["map_row"] if best is not None else history[-1]["map_row"]
    bmap = task_map(params, task)[1]
    return _summarised(task, episodes[j], bmap.gaits[j].rhythm, ite, history, params)


def _summarised(
    task: Task,
    result: RunResult,
    rhythm: GaitRhythm,
    ite: dict[str, Any],
    history: list[dict[str, Any]],
    params: Mapping[str, Any],
) -> MethodResult:
    amp = task.scenario.damage_vector
    ref = rhythm.phases[task.scenario.reference_leg]  # 0 unless leg 3 is lost: the map's phi3
    aligned = [float((p - ref) % (2 * np.pi)) for p in rhythm.phases]
    summary = {
        **ite,
        "phases": [None if amp[i] else aligned[i] for i in range(len(amp))],
        "swing": float(rhythm.swing),
        "cycles": SCORE_CYCLES,
        "map_index": task_map(params, task)[0],
        "history": history,
    }
    return MethodResult(result, summary)


def runners() -> dict[str, Runner]:
    """Every task kind's runner, from the registry (``MethodEntry.task_kind``, ``runner``)."""
    return {e.task_kind: e.load() for e in METHODS.values()}


def result_row(task: Task, result: RunResult, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The run's results.csv row (``files.RESULT_COLUMNS``, in that order)."""
    amp = task.scenario.damage_vector
    phases = summary.get("phases_aligned")
    if phases is None:  # miguel reports aligned phases already; evolve phases have phi_3 = 0
        phases = summary["phases"]
    row = {
        "method": task.method,
        "legs": task.scenario.tag,
        "run": task.run,
        "seed": task.seed,
        "r_gp": result.r_gp,
        "status": result.status,
        **{
            f"phi{i}": None if amp[i] or phases[i] is None else float(phases[i])
            for i in range(len(amp))
        },
        "swing": float(summary["swing"]),
        "amputation_phase": summary.get("amputation_phase"),
        "adaptation_cycles": summary.get("adaptation_cycles"),
        "settled": None if "settled" not in summary else int(bool(summary["settled"])),
        "cycles": int(summary["cycles"]),
        "speed": result.speed,
        "path": f"paths/{task.name}.csv",
        "damage": "" if task.damage is None else task.damage.spec,
        "policy": task.policy,
        "trials": int(summary["trials"]),
        "replicate": task.replicate if task.kind == "rescore" else None,
    }
    terms = reward_terms_json(result)
    for name, column in zip(TERM_NAMES, TERM_COLUMNS, strict=True):
        row[column] = None if terms is None else terms[name]
    return row


def _path_columns(result: RunResult, control_dt: float) -> dict[str, list[float]]:
    cols = log_columns(result, control_dt)
    start = window_start(result.n)
    return {c: np.asarray(cols[c][start:], dtype=float).tolist() for c in PATH_COLUMNS}


def run_task(setup: Setup, params: Mapping[str, Any], task: Task) -> TaskOutput:
    """Run one task in this process (a worker)."""
    if task.kind == "reference":
        result = score_rhythm(REFERENCE_GAITS[task.gait], NO_DAMAGE, SCORE_CYCLES, setup)
        return TaskOutput(task, log=log_columns(result, setup.sim.control_dt))
    kinds = {e.task_kind: e for e in METHODS.values()}
    if task.kind not in kinds:
        raise ValueError(f"unknown task kind {task.kind!r}; known: {', '.join(kinds)}")
    out = kinds[task.kind].load()(setup, params, task)
    result, summary = out.episode, dict(out.summary)
    return TaskOutput(
        task,
        row=result_row(task, result, summary),
        summary=summary,
        path=_path_columns(result, setup.sim.control_dt),
    )


def run_tasks(setup: Setup, params: Mapping[str, Any], batch: list[Task]) -> list[TaskOutput]:
    """A batch of tasks (top level, so a process pool can pickle it)."""
    return [run_task(setup, params, t) for t in batch]
