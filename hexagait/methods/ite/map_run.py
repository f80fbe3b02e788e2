"""The MAP-Elites run that builds Intelligent Trial and Error's behaviour map on the intact
robot (Cully et al., Nature 521:503, 2015), with pyribs.

* **Archive**: ``ribs.archives.GridArchive`` with five bins per duty factor (``genome.BINS``,
  5^6 = 15625 cells); emitters ``ribs.emitters.IsoLineEmitter`` (Iso+LineDD, Vassiliades &
  Mouret, GECCO 2018); the ``ribs.schedulers.Scheduler`` asks and is told in batches.
* **Checkpoint** (``checkpoint.json``, written last after every batch: the commit point
  a resume starts from, through ``infra.resume``): the run's identity and progress, and
  the scheduler as data.

The map's files are ``map_file``'s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra.params import check_ranges, param
from hexagait.infra.resume import (
    ResumableRun,
    RunDirectory,
    first_line,
    run_identity,
    run_resumable,
)
from hexagait.methods.ite.genome import (
    BINS,
    DUTY_RANGE,
    GENOMES,
    evaluate_batch,
    genome_dim,
)
from hexagait.methods.ite.map_file import FORMAT, MAP_CSV, map_columns, write_map
from hexagait.methods.ite.scheduler_state import restore, scheduler_data
from hexagait.model.legs import N_LEGS
from hexagait.sim.episode import (
    SCORE_CYCLES,
    Setup,
    environment,
)

FAILED_OBJECTIVE = -1e13
THRESHOLD_MIN = -1e12

CHECKPOINT = "checkpoint.json"
CHECKPOINT_FORMAT = "hexagait-map-checkpoint/1"
#: The checkpoint of older versions: a pickle, which loading would let run code.
PICKLE_CHECKPOINT = "checkpoint.pkl"


# -- the MAP-Elites run ----------------------------------------------------------------------
@dataclass(frozen=True)
class MapConfig:
    """MAP-Elites settings; defaults in docs/ite.md."""

    genome: str = param(
        "rhythm",
        "rhythm: five swing starts and the swing duration; rhythm+amplitudes adds per-leg "
        "stride (BC) and lift (CF) scales (docs/ite.md: the default by measured coverage and "
        "quality).",
        choices=GENOMES,
    )
    evaluations: int = param(
        5000,
        "Episodes in all, the random initial ones included (a resume with a larger "
        "value extends a map).",
        low=1,
    )
    batch: int = param(50, "Solutions per ask (the checkpoint interval).", low=1)
    emitters: int = param(2, "IsoLineEmitters, each batch/emitters solutions per ask.", low=1)
    initial: int = param(200, "Random genomes (uniform in the unit cube) before Iso+LineDD.", low=1)
    iso_sigma: float = param(0.01, "Iso+LineDD sigma_iso (Vassiliades & Mouret 2018).", low=0)
    line_sigma: float = param(0.2, "Iso+LineDD sigma_line (Vassiliades & Mouret 2018).", low=0)

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.batch % self.emitters:
            raise ValueError(f"batch: ({self.batch}) must be a multiple of `emitters`")
        if self.initial % self.emitters:
            raise ValueError(f"initial: ({self.initial}) must be a multiple of `emitters`")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def seeds(seed: int, count: int) -> list[int]:
    """``count`` independent 64-bit seeds from the user's seed (``numpy.random.SeedSequence``)."""
    return [
        int(s.generate_state(1, np.uint64)[0]) for s in np.random.SeedSequence(seed).spawn(count)
    ]


def make_scheduler(config: MapConfig, seed: int):
    """The pyribs archive, emitters and scheduler, every generator seeded from ``seed``."""
    from ribs.archives import GridArchive
    from ribs.emitters import IsoLineEmitter
    from ribs.schedulers import Scheduler

    dim = genome_dim(config.genome)
    s = seeds(seed, 2 + config.emitters)
    archive = GridArchive(
        solution_dim=dim,
        dims=[BINS] * N_LEGS,
        ranges=[DUTY_RANGE] * N_LEGS,
        threshold_min=THRESHOLD_MIN,
        learning_rate=1.0,  # with threshold_min: plain MAP-Elites replacement
        seed=s[0],
        extra_fields={"speed": ((), np.float64)},
    )
    initial = np.random.default_rng(s[1]).random((config.initial, dim))
    per = config.initial // config.emitters
    emitters = [
        IsoLineEmitter(
            archive,
            iso_sigma=config.iso_sigma,
            line_sigma=config.line_sigma,
            initial_solutions=initial[k * per : (k + 1) * per],
            bounds=[(0.0, 1.0)] * dim,
            batch_size=config.batch // config.emitters,
            seed=s[2 + k],
        )
        for k in range(config.emitters)
    ]
    return Scheduler(archive, emitters)


def _without_budget(ident: dict[str, Any]) -> dict[str, Any]:
    """The identity less the budget: the budget only decides when to stop, so a map resumed
    with a larger ``evaluations`` is the map a run with that budget gives from the start."""
    return {**ident, "map": {k: v for k, v in ident.get("map", {}).items() if k != "evaluations"}}


def identity(config: MapConfig, seed: int, setup: Setup) -> dict[str, Any]:
    """What determines the map; a checkpoint only resumes a run with the same identity (the
    budget may grow)."""
    return run_identity(
        {"seed": seed, "map": config.as_dict(), "cycles": SCORE_CYCLES, "setup": setup.as_dict()}
    )


class MapRun(ResumableRun):
    """One MAP-Elites run in one output directory: scheduler, progress, files."""

    def __init__(self, config: MapConfig, seed: int, setup: Setup, out: Path) -> None:
        self.config, self.seed, self.setup, self.out = config, seed, setup, Path(out)
        self.identity = identity(config, seed, setup)
        self.scheduler: Any = None  # a ribs Scheduler once opened
        self.evaluated = 0
        self.failed = 0
        self.steps = 0
        self.progress: list[dict[str, Any]] = []
        self.resumed_from: int | None = None
        self.directory = RunDirectory(
            self.out,
            CHECKPOINT,
            CHECKPOINT_FORMAT,
            "map",
            self.identity,
            comparable=_without_budget,
            legacy={PICKLE_CHECKPOINT: "old pickle checkpoint: start afresh (it is not read)"},
            indent=None,  # thousands of elites: one line
        )

    def _load(self, saved: dict[str, Any] | None) -> None:
        self.scheduler = make_scheduler(self.config, self.seed)
        if saved is not None:
            self._resume(saved)

    def _resume(self, data: dict[str, Any]) -> None:
        path = self.checkpoint_path
        try:
            from importlib import metadata

            ribs = data["ribs"]
            if ribs != metadata.version("ribs"):
                raise ValueError(
                    f"{path} was written with ribs {ribs}, this is ribs "
                    f"{metadata.version('ribs')}: a resume would not be bit for bit; install "
                    f"ribs=={ribs} or start afresh"
                )
            progress = data["progress"]
            evaluated, failed, steps = (int(data[k]) for k in ("evaluated", "failed", "steps"))
            if not isinstance(progress, list) or min(evaluated, failed, steps) < 0:
                raise ValueError("progress or counts of the wrong type")
            restore(self.scheduler, data["scheduler"])
        except KeyError as e:
            raise ValueError(f"{path}: not a readable map checkpoint (no {e})") from None
        except ValueError as e:
            if str(e).startswith(str(path)):
                raise
            raise ValueError(f"{path}: not a readable map checkpoint ({first_line(e)})") from None
        except Exception as e:  # any damage at all is the same one-line error
            raise ValueError(f"{path}: not a readable map checkpoint ({first_line(e)})") from None
        if evaluated > self.config.evaluations:
            raise ValueError(
                f"evaluations: {self.config.evaluations} is below the {evaluated} episodes "
                f"already in {self.out}; a map can be extended, not shrunk"
            )
        self.progress = progress
        self.evaluated, self.failed, self.steps = evaluated, failed, steps
        self.resumed_from = evaluated

    @property
    def done(self) -> bool:
        return self.evaluated >= self.config.evaluations

    def _save(self) -> None:
        write_map(self.out, self.elites(), self.sidecar())
        self.directory.save(
            {
                "ribs": _library_versions()["ribs"],
                "progress": self.progress,
                "evaluated": self.evaluated,
                "failed": self.failed,
                "steps": self.steps,
                "scheduler": scheduler_data(self.scheduler),
            }
        )

    # -- building (``run``: ask, evaluate, tell until the budget is spent, a batch a step) --
    def _worker(self) -> Callable[[list[tuple[float, ...]]], list[Any]]:
        return partial(evaluate_batch, self.setup, self.config.genome)

    def _step(self, evaluate: Callable[[list[Any]], list[Any]]) -> None:
        evals = evaluate([tuple(map(float, x)) for x in self.scheduler.ask()])
        obj = np.array([FAILED_OBJECTIVE if e.r_gp is None else e.r_gp for e in evals])
        duty = np.array([e.duty for e in evals])
        speed = np.array([math.nan if e.speed is None else e.speed for e in evals])
        self.scheduler.tell(obj, duty, speed=speed)
        self.evaluated += len(evals)
        self.failed += sum(e.r_gp is None for e in evals)
        self.steps += sum(e.steps for e in evals)
        stats = self.scheduler.archive.stats
        self.progress.append(
            {
                "evaluated": self.evaluated,
                "failed": self.failed,
                "elites": int(stats.num_elites),
                "coverage": float(stats.coverage),
                "best": None if stats.obj_max is None else float(stats.obj_max),
                "batch_best": None if not len(evals) else _max_or_none(obj),
            }
        )

    def elites(self) -> dict[str, np.ndarray]:
        """The archive as ``map.csv`` columns, ordered by cell."""
        data = self.scheduler.archive.data(["index", "solution", "objective", "measures", "speed"])
        return map_columns(
            data["index"],
            data["solution"],
            data["measures"],
            data["objective"],
            data["speed"],
            self.config.genome,
        )

    def summary(self) -> dict[str, Any]:
        cols = self.elites()
        n = len(cols["cell"])
        best = None
        if n:
            j = int(np.argmax(cols["r_gp"]))
            best = {
                "r_gp": float(cols["r_gp"][j]),
                "speed": float(cols["speed"][j]),
                "cell": int(cols["cell"][j]),
                "duty": [float(cols[f"duty{k}"][j]) for k in range(N_LEGS)],
                "phases": [float(cols[f"phi{k}"][j]) for k in range(N_LEGS)],
                "swing": float(cols["swing"][j]),
            }
        cells = BINS**N_LEGS
        return {
            "genome": self.config.genome,
            "evaluations": self.evaluated,
            "failed_evaluations": self.failed,
            "physics_steps": self.steps,
            "finished": self.done,
            "elites": n,
            "cells": cells,
            "coverage": n / cells,
            "best": best,
            "mean_r_gp": float(np.mean(cols["r_gp"])) if n else None,
            "qd_score": float(np.sum(cols["r_gp"])) if n else 0.0,
            "seed": self.seed,
        }

    def sidecar(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "summary": self.summary(),
            "config": {"command": "map", **self.identity},
            "descriptor": {
                "name": "duty factor per leg over the scored window",
                "bins": BINS,
                "range": list(DUTY_RANGE),
            },
            "environment": {**environment(self.setup.sim.engine), **_library_versions()},
            "progress": self.progress,
            "files": {"map": MAP_CSV, "checkpoint": CHECKPOINT},
        }


def _max_or_none(obj: np.ndarray) -> float | None:
    ok = obj[obj > THRESHOLD_MIN]
    return float(ok.max()) if len(ok) else None


def _library_versions() -> dict[str, str]:
    from importlib import metadata

    out = {}
    for name in ("ribs", "scikit-learn"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def run_map(
    config: MapConfig, seed: int, setup: Setup, out: Path, executor, **options: Any
) -> dict[str, Any]:
    """Build (or with ``resume`` continue) one map into ``out``; returns the summary.
    ``options`` are ``infra.resume.run_resumable``'s (``resume``, ``batch_size``,
    ``on_batch``, ``on_step``, ``note``)."""
    return run_resumable(MapRun(config, seed, setup, out), executor, **options)
