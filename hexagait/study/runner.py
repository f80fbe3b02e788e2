"""The study of the thesis (5.5, ch. 6): every method on every scenario, in parallel.

For each scenario (the amputated legs: 0, 4 and 2 by default) ``runs`` seeded runs of the
coordination-rule method (``adapt``) and of the competitor (``miguel``), and one evolution
(``evolve``) whose ``top`` best individuals enter the comparison. Every seed derives from one
root seed, so the whole study is reproducible; the results do not depend on the executor or
on the number of workers.

Files in the output directory (the contract ``hexagait plot`` reads; docs/architecture.md):

* ``results.csv``: one row per run (see ``RESULT_COLUMNS``);
* ``paths/<method>-<legs>-run<NN>.csv``: the scored window of every run (path, reward, swing
  indicators);
* ``runs/<method>-<legs>-run<NN>.json``: each run's row and summary, written as soon as the run
  finishes; ``--resume`` skips runs whose file is there;
* ``evolve/<legs>/``: each evolution's own files (``individuals.csv``, checkpoint, sidecar);
* ``reference/<gait>.csv``: full logs of the intact tripod, ripple and wave gaits;
* ``experiment.json``: configuration, seeds, setup, versions and wall times.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import json
import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.infra.lock import locked
from hexagait.infra.parallel import exclusive
from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.evolution.run import TOP, differences, run_evolution
from hexagait.methods.miguel import DEFAULT_CYCLES as MIGUEL_CYCLES
from hexagait.methods.miguel import MiguelParams, run_miguel
from hexagait.methods.scoring import reward_terms_json, score_rhythm
from hexagait.model.legs import N_LEGS, damage_vector
from hexagait.model.rhythm import REFERENCE_GAITS, GaitRhythm
from hexagait.model.rules import check_walkable
from hexagait.sim.episode import (
    SCORE_CYCLES,
    RunResult,
    Setup,
    environment,
    log_columns,
    window_start,
)
from hexagait.sim.reward import TERM_COLUMNS, TERM_NAMES

METHODS = ("adapt", "miguel", "evolve")
FORMAT = "hexagait-study/1"
RESULT_COLUMNS = (
    ("method", "legs", "run", "seed", "r_gp", "status")
    + tuple(f"phi{leg}" for leg in range(N_LEGS))
    + ("swing", "amputation_phase", "adaptation_cycles", "settled", "cycles", "speed", "path")
    + TERM_COLUMNS  # each reward term's contribution to r_GP (reward.term_contributions)
)
PATH_COLUMNS = ("iteration", "mc", "phi_mc", "x", "y", "yaw", "r", "r_cum") + tuple(
    f"sw{leg}" for leg in range(N_LEGS)
)


def legs_tag(legs: Sequence[int]) -> str:
    """'0' or '0+3': how results.csv names a scenario."""
    return "+".join(str(leg) for leg in legs)


@dataclass(frozen=True)
class StudyConfig:
    """What the study runs. The defaults are the thesis's protocol."""

    scenarios: tuple[tuple[int, ...], ...] = ((0,), (4,), (2,))
    runs: int = 30
    methods: tuple[str, ...] = METHODS
    seed: int = 0
    top: int = TOP
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    adapt: AdaptParams = field(default_factory=AdaptParams)
    miguel_cycles: int = MIGUEL_CYCLES
    miguel: MiguelParams = field(default_factory=MiguelParams)

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise ValueError("--legs needs at least one scenario")
        for s in self.scenarios:
            if not s:
                raise ValueError("every scenario needs an amputated leg")
            check_walkable(s)
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            raise ValueError(
                f"--methods must be among {', '.join(METHODS)}, got {unknown or 'none'}"
            )
        if self.runs < 1:
            raise ValueError(f"--runs must be at least 1, got {self.runs}")
        if not 1 <= self.top:
            raise ValueError(f"the evolution's top must be at least 1, got {self.top}")
        if self.miguel_cycles < SCORE_CYCLES:
            raise ValueError(f"the competitor needs at least {SCORE_CYCLES} MCs")

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scenarios"] = [list(s) for s in self.scenarios]
        return d


def run_seed(root: int, method: str, legs: Sequence[int], run: int) -> int:
    """The seed of one run: independent streams per method, scenario and run index."""
    code = sum((leg + 1) * 7**i for i, leg in enumerate(sorted(legs)))
    ss = np.random.SeedSequence(root, spawn_key=(METHODS.index(method), code, run))
    return int(ss.generate_state(1, np.uint32)[0])


@dataclass(frozen=True)
class Task:
    """One simulation of the study, small enough to send to a worker."""

    kind: str  # "adapt", "miguel", "rescore" (an evolved individual) or "reference"
    legs: tuple[int, ...]
    run: int
    seed: int
    phases: tuple[float, ...] = ()  # rescore: the individual's six swing starts
    swing: float = 0.0
    gait: str = ""  # reference: the gait's name

    @property
    def name(self) -> str:
        if self.kind == "reference":
            return self.gait
        method = "evolve" if self.kind == "rescore" else self.kind
        return f"{method}-leg{legs_tag(self.legs)}-run{self.run:02d}"


def _path_columns(result: RunResult, control_dt: float) -> dict[str, list[float]]:
    cols = log_columns(result, control_dt)
    start = window_start(result.n)
    return {c: np.asarray(cols[c][start:], dtype=float).tolist() for c in PATH_COLUMNS}


def _row(task: Task, result: RunResult, data: dict[str, Any], method: str) -> dict[str, Any]:
    amp = damage_vector(task.legs)
    phases = data.get("phases_aligned")
    if phases is None:  # miguel reports aligned phases already; evolve phases have phi_3 = 0
        phases = data["phases"]
    row = {
        "method": method,
        "legs": legs_tag(task.legs),
        "run": task.run,
        "seed": task.seed,
        "r_gp": result.r_gp,
        "status": result.status,
        **{f"phi{i}": None if amp[i] or phases[i] is None else float(phases[i]) for i in range(6)},
        "swing": float(data["swing"]),
        "amputation_phase": data.get("amputation_phase"),
        "adaptation_cycles": data.get("adaptation_cycles"),
        "settled": None if "settled" not in data else int(bool(data["settled"])),
        "cycles": int(data["cycles"]),
        "speed": result.speed,
        "path": f"paths/{task.name}.csv",
    }
    terms = reward_terms_json(result)
    for name, column in zip(TERM_NAMES, TERM_COLUMNS, strict=True):
        row[column] = None if terms is None else terms[name]
    return row


def run_task(setup: Setup, params: dict[str, Any], task: Task) -> dict[str, Any]:
    """Run one task in this process (a worker): returns its row, summary and path."""
    if task.kind == "adapt":
        result, data = run_adapt(task.legs, task.seed, setup, params["adapt"])
        method = "adapt"
    elif task.kind == "miguel":
        result, data = run_miguel(
            task.legs, task.seed, params["miguel_cycles"], setup, params["miguel"]
        )
        method = "miguel"
    elif task.kind == "rescore":
        rhythm = GaitRhythm(task.phases, task.swing, "evolved")
        result = score_rhythm(rhythm, task.legs, SCORE_CYCLES, setup)
        amp = damage_vector(task.legs)
        data = {
            "phases": [None if amp[i] else task.phases[i] for i in range(6)],
            "swing": task.swing,
            "cycles": SCORE_CYCLES,
            "r_gp": result.r_gp,
        }
        method = "evolve"
    elif task.kind == "reference":
        result = score_rhythm(REFERENCE_GAITS[task.gait], (), SCORE_CYCLES, setup)
        return {
            "task": task,
            "log": log_columns(result, setup.sim.control_dt),
            "r_gp": result.r_gp,
            "status": result.status,
        }
    else:
        raise ValueError(f"unknown task kind {task.kind!r}")
    return {
        "task": task,
        "row": _row(task, result, data, method),
        "summary": data,
        "path": _path_columns(result, setup.sim.control_dt),
    }


def run_tasks(setup: Setup, params: dict[str, Any], batch: list[Task]) -> list[dict[str, Any]]:
    """A batch of tasks (top level, so a process pool can pickle it)."""
    with exclusive:
        return [run_task(setup, params, t) for t in batch]


@dataclass
class Study:
    """One study in one output directory."""

    config: StudyConfig
    setup: Setup
    out: Path
    timings: dict[str, float] = field(default_factory=dict)
    _records: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)

    @property
    def params(self) -> dict[str, Any]:
        return {
            "adapt": self.config.adapt,
            "miguel_cycles": self.config.miguel_cycles,
            "miguel": self.config.miguel,
        }

    def tasks(self) -> list[Task]:
        """The online methods' runs and the reference gaits, in a fixed order."""
        c = self.config
        out = [Task("reference", (), 0, 0, gait=g) for g in REFERENCE_GAITS]
        for legs in c.scenarios:
            for method in ("adapt", "miguel"):
                if method in c.methods:
                    out += [
                        Task(method, legs, r, run_seed(c.seed, method, legs, r))
                        for r in range(c.runs)
                    ]
        return out

    def done(self, task: Task) -> bool:
        """Whether ``task`` finished earlier with this study's identity (``load_records``)."""
        if task.kind == "reference":
            return (self.out / "reference" / f"{task.gait}.csv").is_file()
        saved = self._records.get(task.name)
        return saved is not None and saved["seed"] == task.seed

    def load_records(self, note: Callable[[str], None] | None = None) -> None:
        """Read the finished runs' records for ``--resume``.

        A damaged record is left out (its run is done again) with a ``note``; a readable one
        written with another identity makes the whole resume refuse, naming what differs."""
        self._records = {}
        for path in sorted((self.out / "runs").glob("*.json")):
            try:
                record = read_record(path)
            except ValueError as e:
                if note is not None:
                    note(f"{e}; running it again")
                continue
            if record["identity"] != self.identity():
                diff = ", ".join(differences(record["identity"], self.identity()))
                raise ValueError(
                    f"{self.out} holds a study run with other settings (differing: {diff}; in "
                    f"{path.name}); resume with the same options or choose another --out"
                )
            self._records[path.stem] = record

    def identity(self) -> dict[str, Any]:
        """What makes a finished run reusable: everything but the study's size."""
        c = self.config
        return json.loads(
            logs.to_json(
                {
                    "format": FORMAT,
                    "seed": c.seed,
                    "adapt": c.adapt.as_dict(),
                    "miguel_cycles": c.miguel_cycles,
                    "miguel": c.miguel.as_dict(),
                    "setup": self.setup.as_dict(),
                }
            )
        )

    def save(self, out: dict[str, Any]) -> None:
        """Write a finished task's files (in the calling process)."""
        task: Task = out["task"]
        if task.kind == "reference":
            result_log = out["log"]
            logs.write_columns(self.out / "reference" / f"{task.gait}.csv", result_log)
            return
        # paths are for figures: 9 significant digits (sub-micrometre) keep the files small
        logs.write_columns(
            self.out / "paths" / f"{task.name}.csv",
            {c: np.asarray(v) for c, v in out["path"].items()},
            fmt="%.9g",
        )
        record = {
            "seed": task.seed,
            "identity": self.identity(),
            "row": out["row"],
            "summary": out["summary"],
        }
        logs.write_json(self.out / "runs" / f"{task.name}.json", record)

    def rows(self, tasks: Iterable[Task]) -> list[dict[str, Any]]:
        rows = []
        for t in tasks:
            if t.kind == "reference":
                continue
            rows.append(read_record(self.out / "runs" / f"{t.name}.json")["row"])
        return rows


def read_record(path: Path) -> dict[str, Any]:
    """One run's record (``runs/*.json``), checked; damage raises one ValueError naming it."""
    data = logs.read_json(path, "study run record")
    ok = (
        isinstance(data, dict)
        and isinstance(data.get("seed"), int)
        and not isinstance(data.get("seed"), bool)
        and isinstance(data.get("identity"), dict)
        and isinstance(data.get("row"), dict)
        and isinstance(data.get("summary"), dict)
    )
    if not ok:
        raise ValueError(f"{path}: not a study run record (seed, identity, row or summary)")
    row = data["row"]
    missing = [c for c in RESULT_COLUMNS if c not in row]
    if missing:
        raise ValueError(f"{path}: the record's row lacks {', '.join(missing)}")
    bad = [
        c
        for c in RESULT_COLUMNS
        if not (row[c] is None or isinstance(row[c], str | int | float))
        or (c in ("method", "legs", "status", "path") and not isinstance(row[c], str))
    ]
    if bad:
        raise ValueError(f"{path}: the record's row holds bad values in {', '.join(bad)}")
    return data


def _run_all(
    study: Study,
    executor: cf.Executor,
    tasks: list[Task],
    on_done: Callable[[Task], None] | None,
    per_batch: int = 1,
) -> None:
    """Run the tasks and save each batch as it completes; the first failure cancels the rest."""
    from functools import partial

    fn = partial(run_tasks, study.setup, study.params)
    chunks = [tasks[i : i + per_batch] for i in range(0, len(tasks), per_batch)]
    futures = [executor.submit(fn, chunk) for chunk in chunks]
    try:
        for future in cf.as_completed(futures):
            for out in future.result():
                study.save(out)
                if on_done is not None:
                    on_done(out["task"])
    except BaseException:
        for future in futures:
            future.cancel()
        raise


def write_results(path: Path, rows: list[dict[str, Any]]) -> Path:
    """results.csv: text columns as they are, missing values empty, floats exact."""

    def fmt(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return ""
        if isinstance(v, float):
            return repr(v)
        return str(v)

    with logs.atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(RESULT_COLUMNS)
        for row in rows:
            w.writerow([fmt(row.get(c)) for c in RESULT_COLUMNS])
    return path


def read_results(path: Path) -> list[dict[str, Any]]:
    """results.csv back as dicts with numbers parsed (empty cells become None)."""
    path = Path(path)
    with logs.csv_rows(path) as reader:
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file, expected a results.csv header")
        rows = list(reader)
    missing = [c for c in ("method", "legs", "run", "r_gp") if c not in header]
    if missing:
        raise ValueError(f"{path}: not a results.csv (missing {', '.join(missing)})")
    text = {"method", "legs", "status", "path"}
    out = []
    for line, cells in enumerate(rows, start=2):
        if len(cells) > len(header):
            raise ValueError(f"{path}, line {line}: more values than columns")
        parsed: dict[str, Any] = {}
        for k, v in zip(header, cells + [""] * (len(header) - len(cells)), strict=True):
            if k in text:
                parsed[k] = v
            elif v == "":
                parsed[k] = None
            else:
                try:
                    parsed[k] = float(v)
                except ValueError:
                    raise ValueError(f"{path}: column {k} holds {v!r}, not a number") from None
        out.append(parsed)
    return out


def run_study(
    config: StudyConfig,
    setup: Setup,
    out: Path,
    executor: cf.Executor,
    *,
    resume: bool = False,
    progress: Callable[[str, int, int], None] | None = None,
    note: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run (or continue) the study into ``out``; returns its summary.

    ``progress(phase, done, total)`` is called as work completes; ``note(message)`` hears
    what ``resume`` could not keep (nothing to resume, a damaged record run again). The
    directory is locked for the whole study (``lock``).
    """
    out = logs.ensure_dir(Path(out))
    with locked(out):
        return _run_study(config, setup, out, executor, resume, progress, note)


def _run_study(
    config: StudyConfig,
    setup: Setup,
    out: Path,
    executor: cf.Executor,
    resume: bool,
    progress: Callable[[str, int, int], None] | None,
    note: Callable[[str], None] | None,
) -> dict[str, Any]:
    study = Study(config, setup, out)
    manifest = out / "experiment.json"
    started = any((out / "runs").glob("*.json")) or any(out.glob("evolve/*/checkpoint.json"))
    if started and not resume:
        raise ValueError(
            f"{out} already holds a study; pass --resume to continue it or choose another --out"
        )
    if resume:
        if not started and note is not None:
            note(f"--resume: no study in {out} yet; starting a new one")
        study.load_records(note)
    t0 = time.perf_counter()

    tasks = study.tasks()
    todo = [t for t in tasks if not (resume and study.done(t))]
    total = len(tasks)
    finished = total - len(todo)
    if progress:
        progress("runs", finished, total)

    def tick(_: Task) -> None:
        nonlocal finished
        finished += 1
        if progress:
            progress("runs", finished, total)

    _run_all(study, executor, todo, tick)
    study.timings["online_s"] = time.perf_counter() - t0

    evolutions: dict[str, Any] = {}
    rescore: list[Task] = []
    if "evolve" in config.methods:
        t1 = time.perf_counter()
        for legs in config.scenarios:
            seed = run_seed(config.seed, "evolve", legs, 0)
            ev_out = out / "evolve" / f"leg{legs_tag(legs)}"
            has_checkpoint = (ev_out / "checkpoint.json").exists()

            def on_generation(p: dict[str, Any], legs=legs) -> None:
                if progress:
                    progress(
                        f"evolve leg {legs_tag(legs)}",
                        int(p["generation"]),
                        config.evolution.generations,
                    )

            summary = run_evolution(
                config.evolution,
                legs,
                seed,
                setup,
                ev_out,
                executor,
                resume=resume and has_checkpoint,
                on_generation=on_generation,
            )
            evolutions[legs_tag(legs)] = {
                k: summary[k]
                for k in (
                    "generations",
                    "evaluations",
                    "failed_evaluations",
                    "physics_steps",
                    "seed",
                )
            }
            for rank, ind in enumerate(summary["top"][: config.top]):
                phases = tuple(0.0 if p is None else float(p) for p in ind["phases"])
                rescore.append(
                    Task("rescore", tuple(legs), rank, seed, phases, config.evolution.swing)
                )
        study.timings["evolve_s"] = time.perf_counter() - t1
        t2 = time.perf_counter()
        todo = [t for t in rescore if not (resume and study.done(t))]
        done_rescore = len(rescore) - len(todo)

        def tick2(_: Task) -> None:
            nonlocal done_rescore
            done_rescore += 1
            if progress:
                progress("evolution's best, re-walked", done_rescore, len(rescore))

        _run_all(study, executor, todo, tick2, per_batch=5)
        study.timings["rescore_s"] = time.perf_counter() - t2
        _check_rescored(study, rescore, out)

    rows = study.rows(tasks + rescore)
    rows.sort(
        key=lambda r: (METHODS.index(r["method"]), _scenario_index(config, r["legs"]), r["run"])
    )
    write_results(out / "results.csv", rows)
    study.timings["total_s"] = time.perf_counter() - t0
    summary = _summary(config, rows, evolutions)
    logs.write_json(
        manifest,
        {
            "format": FORMAT,
            "config": config.as_dict(),
            "setup": setup.as_dict(),
            "environment": environment(setup.sim.engine),
            "evolutions": evolutions,
            "summary": summary,
            "timings_s": study.timings,
            "files": {
                "results": "results.csv",
                "paths": "paths/",
                "runs": "runs/",
                "evolutions": "evolve/",
                "reference": "reference/",
            },
        },
    )
    return {"summary": summary, "timings_s": study.timings, "results": str(out / "results.csv")}


def _scenario_index(config: StudyConfig, tag: str) -> int:
    tags = [legs_tag(s) for s in config.scenarios]
    return tags.index(tag) if tag in tags else len(tags)


def _check_rescored(study: Study, rescore: list[Task], out: Path) -> None:
    """Walking an evolved individual again must give the reward the evolution recorded."""
    by_legs: dict[tuple[int, ...], list[dict[str, Any]]] = {}
    for t in rescore:
        if t.legs not in by_legs:
            path = out / "evolve" / f"leg{legs_tag(t.legs)}" / "evolve.json"
            try:
                by_legs[t.legs] = logs.read_json(path, "evolution sidecar")["summary"]["top"]
            except (KeyError, TypeError):
                raise ValueError(f"{path}: not an evolution sidecar (no summary.top)") from None
        expected = by_legs[t.legs][t.run]["r_gp"]
        got = read_record(out / "runs" / f"{t.name}.json")["row"]["r_gp"]
        if got != expected:
            raise RuntimeError(
                f"{t.name}: re-walked r_GP {got} differs from the evolution's "
                f"{expected}; the simulation is not deterministic"
            )


def statistics(values: Sequence[float]) -> dict[str, float | None]:
    """Table 1's statistics (population std, ddof = 0)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if len(v) == 0:
        return {"min": None, "max": None, "median": None, "mean": None, "std": None, "n": 0}
    return {
        "min": float(v.min()),
        "max": float(v.max()),
        "median": float(np.median(v)),
        "mean": float(v.mean()),
        "std": float(v.std()),
        "n": int(len(v)),
    }


def _summary(
    config: StudyConfig, rows: list[dict[str, Any]], evolutions: dict[str, Any]
) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for legs in config.scenarios:
        tag = legs_tag(legs)
        out[tag] = {}
        for method in config.methods:
            sel = [r for r in rows if r["legs"] == tag and r["method"] == method]
            stats = statistics([r["r_gp"] for r in sel])
            stats["failed"] = sum(1 for r in sel if r["r_gp"] is None)
            out[tag][method] = stats
    return out
