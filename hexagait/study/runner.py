"""The study of the thesis (5.5, ch. 6): every method on every scenario, in parallel.

For each scenario (the amputated legs: 0, 4 and 2 by default) ``runs`` seeded runs of the
coordination-rule method (``adapt``) and of the competitor (``miguel``), and one evolution
(``evolve``) whose ``top`` best individuals enter the comparison, and optionally ``runs``
seeded adaptations by Intelligent Trial and Error (``ite``) from shared behaviour maps
(``StudyConfig.maps``: run r on map r mod their number). Every seed derives from one
root seed (``config.run_seed``), so the whole study is reproducible; the results do not
depend on the executor or on the number of workers. ``files`` owns the directory's format.

The severity study (``StudyConfig.damage``) adds, for every damage point of every ladder and
both policies (keep, drop), ``damage_runs`` runs of miguel and ``damage_evolutions``
evolutions (``damage_evolution``) whose ``top`` best are re-walked, and under all three of
the rule method's policies (keep, drop, limp) ``runs_at_damage('adapt')`` runs of adapt.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, partial
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.analysis import statistics
from hexagait.infra import (
    locked,
    logs,
    refuse_other_settings,
    refuse_overwrite,
    run_each,
    run_identity,
)
from hexagait.methods.evolution import FORMAT as EVOLUTION_FORMAT
from hexagait.methods.evolution import run_evolution
from hexagait.methods.ite import MAP_CSV, BehaviourMap, read_map
from hexagait.model import POLICIES, REFERENCE_GAITS, RULE_POLICIES, Damage, Scenario
from hexagait.sim import Setup, environment
from hexagait.study import files
from hexagait.study.config import StudyConfig, policies, run_seed, seed_method, task_methods
from hexagait.study.methods import METHODS, UPPER_BOUND, by_role, entry
from hexagait.study.tasks import Task, TaskOutput, map_index, run_tasks

Progress = Callable[[str, int, int], None]
Note = Callable[[str], None]


@dataclass
class StudyRun:
    """One study in one output directory: its tasks, its records and what resume keeps."""

    config: StudyConfig
    setup: Setup
    out: Path
    #: The setup the evolutions search on, when not ``setup`` (``--search-sim``): their best
    #: are judged on ``setup``, and their rows carry the search's r_GP as ``search_r_gp``.
    search: Setup | None = None
    timings: dict[str, float] = field(default_factory=dict)
    #: What this invocation found done and what it ran (``run_study`` returns it as ``work``).
    work: dict[str, int] = field(default_factory=dict)
    _records: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)
    #: Every finished run's row by file stem: just run, or kept from its record by resume.
    _rows: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)
    #: ``identity`` by method kind ('ite' or the others): config and setup never change.
    _identities: dict[tuple[str, int], dict[str, Any]] = field(default_factory=dict, repr=False)
    #: With ``search``: each re-walked best's r_GP in its search, by file stem.
    _search_r_gp: dict[str, float | None] = field(default_factory=dict, repr=False)

    @property
    def params(self) -> dict[str, Any]:
        return {
            "adapt": self.config.adapt,
            "miguel_cycles": self.config.miguel_cycles,
            "miguel": self.config.miguel,
            "ite": self.config.ite,
            "hybrid_entry": self.config.hybrid_entry,
            "maps": self.behaviour_maps if self.config.map_methods else None,
        }

    @cached_property
    def map_files(self) -> tuple[Path, ...]:
        """The ite runs' map.csv files (``StudyConfig.maps`` names each or its directory)."""
        if not self.config.maps:
            raise ValueError("methods: ite needs a `map` (a map.csv from `hexagait map`)")
        return tuple(p / MAP_CSV if p.is_dir() else p for p in map(Path, self.config.maps))

    @cached_property
    def behaviour_maps(self) -> tuple[BehaviourMap, ...]:
        return tuple(read_map(p) for p in self.map_files)

    @cached_property
    def map_digests(self) -> tuple[str, ...]:
        """SHA-256 of each map.csv's bytes: a map's identity (its path is not)."""
        out = []
        for path in self.map_files:
            try:
                out.append(hashlib.sha256(path.read_bytes()).hexdigest())
            except OSError as e:
                raise ValueError(f"{path}: cannot read the map ({e.strerror})") from None
        for i, digest in enumerate(out):
            if digest in out[:i]:
                first = out.index(digest)
                raise ValueError(
                    f"map: {self.map_files[i]} is the same map as {self.map_files[first]} "
                    "(the same map.csv bytes): IT&E's runs on them would be one result counted "
                    "twice; give distinct maps"
                )
        return tuple(out)

    def tasks(self) -> list[Task]:
        """The online methods' runs and the reference gaits, in a fixed order."""
        c = self.config
        out = [Task("reference", (), 0, 0, gait=g) for g in REFERENCE_GAITS]
        for legs in c.scenarios:
            for method in task_methods():
                if method in c.methods:
                    out += [
                        Task(method, legs, r, run_seed(c.seed, seed_method(method), legs, r))
                        for r in range(entry(method).runs_of(c.runs, len(c.maps)))
                    ]
        for damage in self.damage_points():
            for policy in RULE_POLICIES:
                for method in task_methods():
                    if method in c.methods and policy in policies(method):
                        out += [
                            Task(
                                method,
                                (),
                                r,
                                run_seed(c.seed, seed_method(method), (), r, damage.site),
                                damage=damage,
                                policy=policy,
                            )
                            for r in range(
                                entry(method).runs_of(c.runs_at_damage(method), len(c.maps))
                            )
                        ]
        return out

    def damage_points(self) -> list[Damage]:
        """Every ladder's points, one after the other."""
        return [d for ladder in self.config.damage_points() for d in ladder]

    def done(self, task: Task) -> bool:
        """Whether ``task`` finished earlier with this study's identity (``load_records``)."""
        if task.kind == "reference":
            return files.reference_file(self.out, task.gait).is_file()
        saved = self._records.get(task.name)
        return saved is not None and saved["seed"] == task.seed

    def load_records(self, note: Note | None = None) -> None:
        """Read the finished runs' records for a resume.

        A damaged record is left out (its run is done again) with a ``note``; a readable one
        written with another identity makes the whole resume refuse, naming what differs."""
        self._records = {}
        for path in sorted((self.out / "runs").glob("*.json")):
            try:
                record = files.read_record(path)
            except ValueError as e:
                if note is not None:
                    note(f"{e}; running it again")
                continue
            method = record["row"]["method"]
            if method in METHODS and entry(method).needs_map and method not in self.config.methods:
                continue  # not this study's: its map need not be given to resume the others
            run = int(record["row"].get("run", 0))
            refuse_other_settings(path, record["identity"], self.identity(method, run))
            self._records[path.stem] = record
            self._rows[path.stem] = record["row"]

    def identity(self, method: str = "adapt", run: int = 0) -> dict[str, Any]:
        """What makes finished run ``run`` of ``method`` reusable: everything but the study's
        size.

        adapt, miguel and evolve share one identity (as before ite joined, so older study
        directories resume); an ite run's is the root seed, the setup, M-BOA's parameters and
        the digest of its map (run r's is map r mod the number of maps); the hybrid's adds the
        rule method's parameters and its entry."""
        kind = (method, self.map_index(run)) if entry(method).needs_map else ("online", 0)
        if kind not in self._identities:
            self._identities[kind] = self._identity(kind)
        return self._identities[kind]

    def map_index(self, run: int) -> int:
        """The map that ite run ``run`` adapts from (``tasks._ite`` takes the same one)."""
        return map_index(run, len(self.config.maps))

    def _identity(self, kind: tuple[str, int]) -> dict[str, Any]:
        c = self.config
        if kind[0] != "online":
            data = {
                "format": files.FORMAT,
                "seed": c.seed,
                "ite": c.ite.as_dict(),
                "map": {"sha256": self.map_digests[kind[1]]},
                "setup": self.setup.as_dict(),
            }
            if entry(kind[0]).combines:  # a hybrid: the rule method's parameters too
                data |= {"adapt": c.adapt.as_dict(), "entry": c.hybrid_entry}
        else:
            data = {
                "format": files.FORMAT,
                "seed": c.seed,
                "adapt": c.adapt.as_dict(),
                "miguel_cycles": c.miguel_cycles,
                "miguel": c.miguel.as_dict(),
                "setup": self.setup.as_dict(),
            }
        return run_identity(data)

    def save(self, out: TaskOutput) -> None:
        """Write a finished task's files (in the calling process)."""
        task = out.task
        if task.kind == "reference":
            assert out.log is not None
            logs.write_columns(files.reference_file(self.out, task.gait), out.log)
            return
        assert out.path is not None and out.row is not None and out.summary is not None
        files.write_path(self.out, task.name, out.path)
        row = files.as_stored(out.row)
        if task.name in self._search_r_gp:
            row["search_r_gp"] = self._search_r_gp[task.name]
        record = {
            "seed": task.seed,
            "identity": self.identity(task.method, task.run),
            "row": row,
            "summary": out.summary,
        }
        files.write_record(self.out, task.name, record)
        self._rows[task.name] = row

    def rows(self, tasks: list[Task]) -> list[dict[str, Any]]:
        """The finished runs' rows (``save`` and ``load_records`` keep them).

        A record written before the ``trials`` column gets its value here: 0 for adapt and
        miguel, the evolution's evaluations (``Task.trials``) for the evolution's best; one
        written before ``replicate`` gets its evolution's index (``Task.replicate``)."""
        out = []
        for t in tasks:
            if t.kind == "reference":
                continue
            row = self._rows[t.name]
            if row.get("trials") is None and (t.kind == "rescore" or entry(t.method).online):
                row = {**row, "trials": t.trials}
            if row.get("replicate") is None and t.kind == "rescore":
                row = {**row, "replicate": t.replicate}
            out.append(row)
        return out


def _run_all(
    study: StudyRun,
    executor: cf.Executor,
    tasks: list[Task],
    on_done: Callable[[Task], None],
    per_batch: int = 1,
) -> None:
    """Run the tasks and save each batch as it completes; the first failure cancels the rest."""
    fn = partial(run_tasks, study.setup, study.params)
    chunks = [tasks[i : i + per_batch] for i in range(0, len(tasks), per_batch)]

    def saved(_chunk: list[Task], outs: list[TaskOutput]) -> None:
        for out in outs:
            study.save(out)
            on_done(out.task)

    run_each(executor, fn, chunks, saved)


class _Counter:
    """Counts finished tasks of one phase and reports them to ``progress``."""

    def __init__(
        self, phase: str, done: int, total: int, progress: Progress | None, first: bool = True
    ) -> None:
        self.phase, self.done, self.total, self.progress = phase, done, total, progress
        if first:
            self.report()

    def report(self) -> None:
        if self.progress is not None:
            self.progress(self.phase, self.done, self.total)

    def __call__(self, _task: Task) -> None:
        self.done += 1
        self.report()


def run_study(
    config: StudyConfig,
    setup: Setup,
    out: Path,
    executor: cf.Executor,
    *,
    resume: bool = False,
    progress: Progress | None = None,
    note: Note | None = None,
    search: Setup | None = None,
) -> dict[str, Any]:
    """Run (or continue) the study into ``out``; returns its summary.

    ``progress(phase, done, total)`` is called as work completes; ``note(message)`` hears
    what ``resume`` could not keep (nothing to resume, a damaged record run again). The
    directory is locked for the whole study (``lock``). ``search``: the setup the evolutions
    search on (``StudyRun.search``); every other run, and every reported r_GP, is ``setup``'s.
    """
    out = logs.ensure_dir(Path(out))
    with locked(out):
        study = StudyRun(config, setup, out, search)
        _start(study, resume, note)
        t0 = time.perf_counter()
        tasks = _run_online(study, executor, resume, progress)
        study.timings["online_s"] = time.perf_counter() - t0
        evolutions: dict[str, Any] = {}
        rescore: list[Task] = []
        if any(entry(m).evolution for m in config.methods):
            evolutions, rescore = _run_evolutions(study, executor, resume, progress)
        rows = study.rows(tasks + rescore)
        rows.sort(key=_order(study))
        files.write_results(out / "results.csv", rows)
        study.timings["total_s"] = time.perf_counter() - t0
        summary = _summary(study, rows)
        _write_manifest(study, evolutions, summary)
        return {
            "summary": summary,
            "work": study.work,
            "timings_s": study.timings,
            "results": str(out / "results.csv"),
        }


def _start(study: StudyRun, resume: bool, note: Note | None) -> None:
    out = study.out
    if study.config.map_methods:  # a missing or damaged map stops before any run
        _ = study.map_digests, study.behaviour_maps
    started = any((out / "runs").glob("*.json")) or any(out.glob("evolve/*/checkpoint.json"))
    if started and not resume:
        refuse_overwrite(out, "study")
    if resume:
        if not started and note is not None:
            note(f"`resume`: no study in {out} yet; starting a new one")
        study.load_records(note)


def _run_online(
    study: StudyRun,
    executor: cf.Executor,
    resume: bool,
    progress: Progress | None,
) -> list[Task]:
    """The online methods' runs and the reference gaits; returns every such task."""
    tasks = study.tasks()
    todo = [t for t in tasks if not (resume and study.done(t))]
    study.work.update(runs_kept=len(tasks) - len(todo), runs_to_run=len(todo))
    _run_all(study, executor, todo, _Counter("runs", len(tasks) - len(todo), len(tasks), progress))
    return tasks


def _run_evolutions(
    study: StudyRun,
    executor: cf.Executor,
    resume: bool,
    progress: Progress | None,
) -> tuple[dict[str, Any], list[Task]]:
    """``replicates`` evolutions per scenario (and ``damage_evolutions`` per damage point and
    policy), then each one's ``top`` best walked again as the method's runs (replicate e's are
    runs e·top + rank, as a damage point's evolutions)."""
    config, out = study.config, study.out
    t1 = time.perf_counter()
    evolutions: dict[str, Any] = {}
    rescore: list[Task] = []
    sources: dict[Task, tuple[Path, int]] = {}  # a rescore task: its evolution's dir, rank
    # replicate e of a scenario: seed of run index e (replicate 0 is the thesis's evolution,
    # its seed and directory as before replicates existed)
    # (replicate-major: every scenario gets its next replicate before any gets the one after)
    jobs: list[tuple[Scenario, int, Damage | None, int]] = [
        (Scenario(legs), e, None, run_seed(config.seed, "evolve", legs, e))
        for e in range(config.replicates)
        for legs in config.scenarios
    ]
    for point in study.damage_points():
        for policy in POLICIES:
            for e in range(config.damage_evolutions):
                seed = run_seed(config.seed, "evolve", (), e, point.site)
                jobs.append((Scenario.damaged(point, policy), e, point, seed))
    new = sum(
        not (files.evolution_dir(out, s, e) / "checkpoint.json").exists() for s, e, _, _ in jobs
    )
    study.work.update(evolutions=len(jobs), evolutions_started=new)
    for scenario, e, damage, seed in jobs:
        ev_config = config.evolution if damage is None else config.damage_evolution
        ev_out = files.evolution_dir(out, scenario, e)
        label = f"evolve {ev_out.name}" if damage is not None or e else f"evolve leg {scenario.tag}"

        def on_generation(
            p: dict[str, Any], label: str = label, total: int = ev_config.generations
        ) -> None:
            if progress:
                progress(label, int(p["generation"]), total)

        summary = run_evolution(
            ev_config,
            scenario.condition,
            seed,
            study.setup,
            ev_out,
            executor,
            resume=resume and (ev_out / "checkpoint.json").exists(),
            on_generation=on_generation,
            search=study.search,
        )
        evolutions[scenario.tag if damage is None and e == 0 else ev_out.name] = {
            k: summary[k]
            for k in ("generations", "evaluations", "failed_evaluations", "physics_steps", "seed")
        }
        for rank, ind in enumerate(summary["top"][: config.top]):
            phases = tuple(0.0 if p is None else float(p) for p in ind["phases"])
            # all on the damaged robot: the search's, and the judge's re-walks of its best
            evaluations = int(summary["evaluations"]) + int(summary.get("judge_evaluations", 0))
            if damage is None:
                task = Task(
                    "rescore",
                    scenario.lost,
                    e * config.top + rank,
                    seed,
                    phases,
                    ev_config.swing,
                    trials=evaluations,
                    replicate=e,
                )
            else:
                task = Task(
                    "rescore",
                    (),
                    e * config.top + rank,
                    seed,
                    phases,
                    ev_config.swing,
                    damage=damage,
                    policy=scenario.policy,
                    trials=evaluations,
                    replicate=e,
                )
            rescore.append(task)
            sources[task] = (ev_out, rank)
            if study.search is not None:
                study._search_r_gp[task.name] = ind["search_r_gp"]
    study.timings["evolve_s"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    todo = [t for t in rescore if not (resume and study.done(t))]
    counter = _Counter(
        "evolution's best, re-walked", len(rescore) - len(todo), len(rescore), progress, False
    )
    _run_all(study, executor, todo, counter, per_batch=5)
    study.timings["rescore_s"] = time.perf_counter() - t2
    _check_rescored(study, rescore, sources)
    return evolutions, rescore


def _write_manifest(study: StudyRun, evolutions: dict[str, Any], summary: dict[str, Any]) -> None:
    manifest: dict[str, Any] = {
        "config": study.config.as_dict(),
        "setup": study.setup.as_dict(),
        "environment": environment(study.setup.sim.engine),
        "evolutions": evolutions,
    }
    if study.search is not None:  # a study searched on its judge's settings: as before
        manifest["search_setup"] = study.search.as_dict()
        manifest["environment"] |= environment(study.search.sim.engine)
    if study.config.map_methods:  # a study without ite keeps its manifest as before
        maps = [
            {"path": str(p), "sha256": d}
            for p, d in zip(study.map_files, study.map_digests, strict=True)
        ]
        manifest["map"] = maps[0] if len(maps) == 1 else maps  # one map: as before
    manifest |= {
        "summary": summary,
        "timings_s": study.timings,
        "files": {
            "results": "results.csv",
            "paths": "paths/",
            "runs": "runs/",
            "evolutions": "evolve/",
            "reference": "reference/",
        },
    }
    logs.write_sidecar(study.out / "experiment.json", files.FORMAT, **manifest)


def _scenario_index(config: StudyConfig, tag: str) -> int:
    tags = [Scenario(s).tag for s in config.scenarios]
    return tags.index(tag) if tag in tags else len(tags)


def _order(study: StudyRun) -> Callable[[dict[str, Any]], tuple]:
    """results.csv's row order: the thesis's rows as before (method, scenario, run), then the
    damage points in their ladders' order, each by method, policy and run."""
    config = study.config
    points = [d.spec for d in study.damage_points()]

    def key(r: dict[str, Any]) -> tuple:
        damage, policy = r.get("damage") or "", r.get("policy") or ""
        point = points.index(damage) + 1 if damage in points else (len(points) + 1 if damage else 0)
        return (
            point,
            list(METHODS).index(r["method"]),
            _scenario_index(config, r["legs"]) if not damage else 0,
            RULE_POLICIES.index(policy) if policy in RULE_POLICIES else -1,
            r["run"],
        )

    return key


def _check_rescored(
    study: StudyRun, rescore: list[Task], sources: dict[Task, tuple[Path, int]]
) -> None:
    """Walking an evolved individual again must give the reward the evolution recorded."""
    by_dir: dict[Path, list[dict[str, Any]]] = {}
    for t in rescore:
        ev_dir, rank = sources[t]
        if ev_dir not in by_dir:
            path = ev_dir / "evolve.json"
            try:
                side = logs.read_sidecar(path, EVOLUTION_FORMAT, "evolution sidecar")
                by_dir[ev_dir] = side["summary"]["top"]
            except (KeyError, TypeError):
                raise ValueError(f"{path}: not an evolution sidecar (no summary.top)") from None
        expected = by_dir[ev_dir][rank]["r_gp"]
        got = study.rows([t])[0]["r_gp"]
        if got != expected:
            raise RuntimeError(
                f"{t.name}: re-walked r_GP {got} differs from the evolution's "
                f"{expected}; the simulation is not deterministic"
            )


def _summary(study: StudyRun, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """r_GP statistics per scenario ('0') or damage point and policy ('weak:4=0.6 keep')."""
    config = study.config
    evolution = by_role(UPPER_BOUND)
    names = [Scenario(legs).tag for legs in config.scenarios]
    names += [f"{d.spec} {p}" for d in study.damage_points() for p in RULE_POLICIES]

    def group(r: dict[str, Any]) -> str:
        return f"{r['damage']} {r['policy']}" if r.get("damage") else r["legs"]

    def row_of(r: dict[str, Any], name: str, method: str) -> bool:
        if group(r) != name:
            return False
        if method == files.REPLICATE_BESTS:  # each replicate's best: rank 0
            return r["method"] == evolution and r["run"] == (r.get("replicate") or 0) * config.top
        # an amputation scenario's evolve row is its first evolution's (Table 1's)
        first = bool(r.get("damage")) or not r.get("replicate")
        return r["method"] == method and first

    methods = list(config.methods)
    if config.replicates > 1 and evolution in methods:
        methods.insert(methods.index(evolution) + 1, files.REPLICATE_BESTS)
    out: dict[str, Any] = {}
    for name in names:
        out[name] = {}
        policy = name.rpartition(" ")[2] if " " in name else ""
        for method in methods:
            if method == files.REPLICATE_BESTS and policy:
                continue  # a damage point: its evolutions are its evolve row
            if policy and policy not in policies(method):
                continue
            sel = [r for r in rows if row_of(r, name, method)]
            stats = statistics([r["r_gp"] for r in sel])
            stats["failed"] = sum(1 for r in sel if r["r_gp"] is None)
            trials = [r["trials"] for r in sel if r["trials"] is not None]
            stats["trials"] = float(np.median(trials)) if trials else None
            out[name][method] = stats
    return out
