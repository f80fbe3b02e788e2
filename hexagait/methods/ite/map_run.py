"""The MAP-Elites run that builds Intelligent Trial and Error's behaviour map on the intact
robot (Cully et al., Nature 521:503, 2015), with pyribs.

* **Archive** (``MapConfig.archive``): ``grid``, ``ribs.archives.GridArchive`` with five bins
  per duty factor (``genome.BINS``, 5^6 = 15625 cells); or ``cvt``, ``ribs.archives.CVTArchive``
  whose ``cells`` centroids are k-means centroids (``ribs.archives.k_means_centroids``) of the
  duty factors that the random initial genomes actually reached (``cvt_centroids``), so that
  no cell is spent on duty factors this robot does not walk. Emitters
  ``ribs.emitters.IsoLineEmitter`` (Iso+LineDD, Vassiliades & Mouret, GECCO 2018); the
  ``ribs.schedulers.Scheduler`` asks and is told in batches. A ``cvt`` run first walks its
  ``initial`` genomes (in batches, checkpointed), then builds the archive and adds them.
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

from hexagait.infra import (
    ResumableRun,
    RunDirectory,
    check_ranges,
    first_line,
    param,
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
from hexagait.methods.ite.map_file import CENTROIDS_CSV, MAP_CSV, map_columns, write_map
from hexagait.methods.ite.scheduler_state import restore, scheduler_data
from hexagait.model import N_LEGS, NO_DAMAGE, Condition
from hexagait.sim import SCORE_CYCLES, Setup, environment

FAILED_OBJECTIVE = -1e13
THRESHOLD_MIN = -1e12
ARCHIVES = ("grid", "cvt")
#: pyribs' ``qd_score_offset``: subtracted from every elite's r_GP in the QD score, so that an
#: elite adds to it unless it walks worse than standing still badly (docs/ite.md).
QD_SCORE_OFFSET = -1000.0
#: The cvt centroids: each reached duty-factor vector stands for a small Gaussian cloud
#: (standard deviation ``CENTROID_JITTER``, clipped to [0, 1]) of ``CENTROID_SAMPLES`` points in
#: all, which k-means clusters into the cells: more samples than cells, none far from a gait.
CENTROID_JITTER = 0.02
CENTROID_SAMPLES = 20_000
DUTY_UNIT = (0.0, 1.0)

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
    archive: str = param(
        "grid",
        "grid: five bins per duty factor (Cully et al. 2015); cvt: `cells` centroids where the "
        "initial genomes' duty factors lie (docs/ite.md).",
        choices=ARCHIVES,
    )
    cells: int = param(3000, "cvt: the archive's cells (k-means centroids).", low=1)

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.batch % self.emitters:
            raise ValueError(f"batch: ({self.batch}) must be a multiple of `emitters`")
        if self.initial % self.emitters:
            raise ValueError(f"initial: ({self.initial}) must be a multiple of `emitters`")

    def as_dict(self) -> dict[str, Any]:
        """The settings that determine the map: a grid map has no ``archive`` and ``cells``
        (its identity is that of the maps built before CVT archives existed)."""
        d = asdict(self)
        if self.archive == "grid":
            del d["archive"], d["cells"]
        return d

    @property
    def n_cells(self) -> int:
        return BINS**N_LEGS if self.archive == "grid" else self.cells


def seeds(seed: int, count: int) -> list[int]:
    """``count`` independent 64-bit seeds from the user's seed (``numpy.random.SeedSequence``)."""
    return [
        int(s.generate_state(1, np.uint64)[0]) for s in np.random.SeedSequence(seed).spawn(count)
    ]


def initial_genomes(config: MapConfig, seed: int) -> np.ndarray:
    """The random genomes (uniform in the unit cube) that start the run."""
    s = seeds(seed, 2)
    return np.random.default_rng(s[1]).random((config.initial, genome_dim(config.genome)))


def centroid_seed(config: MapConfig, seed: int) -> int:
    """The centroids' seed: the child after the archive's, the initial genomes' and the
    emitters' (``seeds``), so that adding it changed none of theirs."""
    return seeds(seed, 3 + config.emitters)[-1]


def cvt_centroids(duty: np.ndarray, cells: int, seed: int) -> np.ndarray:
    """``cells`` centroids over the duty factors reached (``duty``, (n, 6)): k-means
    (``ribs.archives.k_means_centroids``) of ``CENTROID_SAMPLES`` points drawn around them
    (at least four per cell), every draw from ``seed``."""
    from ribs.archives import k_means_centroids
    from threadpoolctl import threadpool_limits

    duty = np.asarray(duty, dtype=float)
    if duty.ndim != 2 or duty.shape[1] != N_LEGS or not len(duty):
        raise ValueError("the cvt centroids need the duty factors of at least one walked genome")
    rng = np.random.default_rng(seed)
    samples = max(CENTROID_SAMPLES, 4 * cells)
    around = duty[rng.integers(len(duty), size=samples)]
    points = np.clip(around + rng.normal(0.0, CENTROID_JITTER, around.shape), *DUTY_UNIT)
    k_seed = int(rng.integers(2**31))  # scikit-learn's random_state takes 32 bits
    # one thread: k-means' parallel sums differ in the last bit with the threads' scheduling
    # (measured: a map killed and resumed got other centroids), and the cells must not
    with threadpool_limits(limits=1):
        centroids, _ = k_means_centroids(
            centroids=cells, ranges=[DUTY_UNIT] * N_LEGS, samples=points, seed=k_seed
        )
    return np.asarray(centroids, dtype=float)


def make_scheduler(config: MapConfig, seed: int, centroids: np.ndarray | None = None):
    """The pyribs archive, emitters and scheduler, every generator seeded from ``seed``;
    a cvt archive needs its ``centroids``."""
    from ribs.archives import CVTArchive, GridArchive
    from ribs.emitters import IsoLineEmitter
    from ribs.schedulers import Scheduler

    dim = genome_dim(config.genome)
    s = seeds(seed, 2 + config.emitters)
    common: dict[str, Any] = {
        "solution_dim": dim,
        "threshold_min": THRESHOLD_MIN,
        "learning_rate": 1.0,  # with threshold_min: plain MAP-Elites replacement
        "qd_score_offset": QD_SCORE_OFFSET,
        "seed": s[0],
        "extra_fields": {"speed": ((), np.float64)},
    }
    if config.archive == "grid":
        archive: Any = GridArchive(dims=[BINS] * N_LEGS, ranges=[DUTY_RANGE] * N_LEGS, **common)
    else:
        if centroids is None:
            raise ValueError("a cvt archive needs its centroids")
        archive = CVTArchive(centroids=centroids, ranges=[DUTY_UNIT] * N_LEGS, **common)
    initial = initial_genomes(config, seed)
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


def damage_record(condition: Condition) -> dict[str, Any] | None:
    """The damage a map was built under as map.json records it (its identity's ``damage``):
    the canonical spec, the policy and the legs treated as lost; None on the intact robot."""
    if not condition.damage.injuries:
        return None
    return {
        "spec": condition.damage.spec,
        "policy": condition.policy,
        "lost": list(condition.told()),
    }


def identity(
    config: MapConfig,
    seed: int,
    setup: Setup,
    search: Setup | None = None,
    condition: Condition = NO_DAMAGE,
) -> dict[str, Any]:
    """What determines the map; a checkpoint only resumes a run with the same identity (the
    budget may grow). A map searched on its judge's settings has no search entry, a map of
    the intact robot no damage entry."""
    data = {"seed": seed, "map": config.as_dict(), "cycles": SCORE_CYCLES, "setup": setup.as_dict()}
    if search is not None:
        data["search_setup"] = search.as_dict()
    damage = damage_record(condition)
    if damage is not None:
        data["damage"] = damage
    return run_identity(data)


class MapRun(ResumableRun):
    """One MAP-Elites run in one output directory: scheduler, progress, files."""

    def __init__(
        self,
        config: MapConfig,
        seed: int,
        setup: Setup,
        out: Path,
        search: Setup | None = None,
        condition: Condition = NO_DAMAGE,
    ) -> None:
        """``search``: the setup the map's episodes run on, when not ``setup``. The map then
        holds the search's r_GP (the prior M-BOA corrects on the damaged robot), its
        progress and summary name them ``search_*``, and the finished map's best elite is
        walked again on ``setup``, the judge, for the summary's ``best.r_gp``.
        ``condition``: the robot every episode walks (the intact one by default; a damaged
        one builds a prior for that damage, ``methods.ite.priors``)."""
        self.config, self.seed, self.setup, self.out = config, seed, setup, Path(out)
        self.search = search
        self.condition = condition
        self.identity = identity(config, seed, setup, search, condition)
        self._judged: dict[tuple[float, ...], float | None] = {}  # the best's re-walk
        self.scheduler: Any = None  # a ribs Scheduler once opened (cvt: once centroids exist)
        self.centroids: np.ndarray | None = None  # cvt: the archive's centroids
        self.walked: list[dict[str, Any]] = []  # cvt: the initial genomes walked so far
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
        if self.config.archive == "grid":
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
            if self.config.archive == "cvt":
                self._resume_cvt(data)
            else:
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

    def _resume_cvt(self, data: dict[str, Any]) -> None:
        """A cvt checkpoint holds the walked initial genomes until the archive exists, then
        the centroids and the scheduler."""
        if data["centroids"] is None:
            walked = data["walked"]
            if not isinstance(walked, list) or len(walked) > self.config.initial:
                raise ValueError("walked initial genomes of the wrong type or number")
            self.walked = walked
            return
        centroids = np.array(data["centroids"], dtype=float)
        if centroids.shape != (self.config.cells, N_LEGS):
            raise ValueError(f"centroids of shape {centroids.shape}, not ({self.config.cells}, 6)")
        self.centroids = centroids
        self.scheduler = make_scheduler(self.config, self.seed, centroids)
        restore(self.scheduler, data["scheduler"])

    def _ask(self) -> np.ndarray:
        """The next solutions: pyribs' ask, or (cvt, before the archive exists) the next
        batch of the initial genomes."""
        if self.scheduler is not None:
            return self.scheduler.ask()
        k = len(self.walked)
        return initial_genomes(self.config, self.seed)[k : k + self.config.batch]

    def _tell(self, sols, obj: np.ndarray, duty: np.ndarray, speed: np.ndarray) -> None:
        """pyribs' tell; or keep the initial genomes' episodes and, once all are walked, build
        the cvt archive on the duty factors they reached and add them to it."""
        if self.scheduler is not None:
            self.scheduler.tell(obj, duty, speed=speed)
            return
        for x, o, d, v in zip(sols, obj, duty, speed, strict=True):
            self.walked.append(
                {
                    "solution": [float(u) for u in x],
                    "objective": float(o),
                    "duty": list(d),
                    "speed": None if math.isnan(v) else float(v),
                }
            )
        if len(self.walked) < self.config.initial:
            return
        obj_all = np.array([w["objective"] for w in self.walked])
        duty_all = np.array([w["duty"] for w in self.walked], dtype=float)
        ok = obj_all > THRESHOLD_MIN
        self.centroids = cvt_centroids(
            duty_all[ok] if ok.any() else duty_all,
            self.config.cells,
            centroid_seed(self.config, self.seed),
        )
        self.scheduler = make_scheduler(self.config, self.seed, self.centroids)
        speed_all = np.array([math.nan if w["speed"] is None else w["speed"] for w in self.walked])
        sol_all = np.array([w["solution"] for w in self.walked])
        self.scheduler.archive.add(sol_all, obj_all, duty_all, speed=speed_all)
        self.walked = []

    def _stats(self) -> tuple[int, float, float | None]:
        """Elites, coverage and best r_GP so far (none before a cvt archive exists)."""
        if self.scheduler is None:
            return 0, 0.0, None
        st = self.scheduler.archive.stats
        return (
            int(st.num_elites),
            float(st.coverage),
            None if st.obj_max is None else float(st.obj_max),
        )

    @property
    def done(self) -> bool:
        return self.evaluated >= self.config.evaluations

    def _save(self) -> None:
        write_map(self.out, self.elites(), self.sidecar(), self.centroids)
        self.directory.save(
            {
                "ribs": _library_versions()["ribs"],
                "progress": self.progress,
                "evaluated": self.evaluated,
                "failed": self.failed,
                "steps": self.steps,
                "scheduler": None if self.scheduler is None else scheduler_data(self.scheduler),
                **(
                    {}
                    if self.config.archive == "grid"
                    else {
                        "centroids": None if self.centroids is None else self.centroids.tolist(),
                        "walked": self.walked,
                    }
                ),
            }
        )

    # -- building (``run``: ask, evaluate, tell until the budget is spent, a batch a step) --
    def _worker(self) -> Callable[[list[tuple[float, ...]]], list[Any]]:
        if self.condition == NO_DAMAGE:
            return partial(evaluate_batch, self.search or self.setup, self.config.genome)
        return partial(
            evaluate_batch, self.search or self.setup, self.config.genome, condition=self.condition
        )

    def _step(self, evaluate: Callable[[list[Any]], list[Any]]) -> None:
        sols = self._ask()
        evals = evaluate([tuple(map(float, x)) for x in sols])
        obj = np.array([FAILED_OBJECTIVE if e.r_gp is None else e.r_gp for e in evals])
        duty = np.array([e.duty for e in evals])
        speed = np.array([math.nan if e.speed is None else e.speed for e in evals])
        self._tell(sols, obj, duty, speed)
        self.evaluated += len(evals)
        self.failed += sum(e.r_gp is None for e in evals)
        self.steps += sum(e.steps for e in evals)
        elites, coverage, best = self._stats()
        entry = {
            "evaluated": self.evaluated,
            "failed": self.failed,
            "elites": elites,
            "coverage": coverage,
            "best": best,
            "batch_best": None if not len(evals) else _max_or_none(obj),
        }
        if self.search is not None:  # the search's numbers, named so
            entry = {f"search_{k}" if "best" in k else k: v for k, v in entry.items()}
        self.progress.append(entry)

    def elites(self) -> dict[str, np.ndarray]:
        """The archive as ``map.csv`` columns, ordered by cell (none before a cvt archive
        exists)."""
        if self.scheduler is None:
            dim = genome_dim(self.config.genome)
            data = {"index": np.zeros(0, int), "solution": np.zeros((0, dim)), "speed": np.zeros(0)}
            data |= {"objective": np.zeros(0), "measures": np.zeros((0, N_LEGS))}
        else:
            fields = ["index", "solution", "objective", "measures", "speed"]
            data = self.scheduler.archive.data(fields)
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
            if self.search is not None:
                judge = self._judge_best() if self.done else None
                best = {"r_gp": judge, "search_r_gp": best.pop("r_gp"), **best}
        cells = self.config.n_cells
        qd = self._qd()
        mean = "mean_r_gp" if self.search is None else "search_mean_r_gp"
        if self.search is not None:
            qd = {("search_" + k if k.endswith("score") else k): v for k, v in qd.items()}
        return {
            "genome": self.config.genome,
            "evaluations": self.evaluated,
            "failed_evaluations": self.failed,
            "physics_steps": self.steps,
            "finished": self.done,
            "elites": n,
            "archive": self.config.archive,
            "cells": cells,
            "coverage": n / cells,
            "best": best,
            mean: float(np.mean(cols["r_gp"])) if n else None,
            **qd,
            "seed": self.seed,
            # only on a damaged robot: an intact map's summary is as it was before damage
            **({} if (d := damage_record(self.condition)) is None else {"damage": d}),
        }

    def _judge_best(self) -> float | None:
        """The archive's best elite walked again on the judge (``setup``), in this process,
        once per elite."""
        data = self.scheduler.archive.data(["solution", "objective"])
        x = tuple(float(u) for u in data["solution"][int(np.argmax(data["objective"]))])
        if x not in self._judged:
            walked = evaluate_batch(self.setup, self.config.genome, [x], self.condition)
            self._judged[x] = walked[0].r_gp
        return self._judged[x]

    def _qd(self) -> dict[str, float]:
        """pyribs' ``archive.stats``: QD score with ``QD_SCORE_OFFSET`` (the sum over the
        elites of r_GP - offset, QDax's definition too), the same per cell, coverage."""
        if self.scheduler is None:
            return {"qd_score": 0.0, "norm_qd_score": 0.0, "qd_score_offset": QD_SCORE_OFFSET}
        st = self.scheduler.archive.stats
        return {
            "qd_score": float(st.qd_score),
            "norm_qd_score": float(st.norm_qd_score),
            "qd_score_offset": float(self.scheduler.archive.qd_score_offset),
        }

    def sidecar(self) -> dict[str, Any]:
        return {
            "summary": self.summary(),
            "config": {"command": "map", **self.identity},
            "descriptor": self._descriptor(),
            "environment": {**self._environment(), **_library_versions()},
            "progress": self.progress,
            "files": {"map": MAP_CSV, "checkpoint": CHECKPOINT},
        }

    def _environment(self) -> dict[str, str]:
        env = environment(self.setup.sim.engine)
        if self.search is not None:
            env |= environment(self.search.sim.engine)
        return env

    def _descriptor(self) -> dict[str, Any]:
        name = "duty factor per leg over the scored window"
        if self.config.archive == "grid":
            return {"name": name, "archive": "grid", "bins": BINS, "range": list(DUTY_RANGE)}
        return {
            "name": name,
            "archive": "cvt",
            "cells": self.config.cells,
            "range": list(DUTY_UNIT),
            "centroids": CENTROIDS_CSV,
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
    config: MapConfig,
    seed: int,
    setup: Setup,
    out: Path,
    executor,
    search: Setup | None = None,
    condition: Condition = NO_DAMAGE,
    **options: Any,
) -> dict[str, Any]:
    """Build (or with ``resume`` continue) one map into ``out``; returns the summary.
    ``search``: the setup its episodes run on, when not ``setup``; ``condition``: the robot
    they walk (``MapRun``); ``options`` are ``infra.resume.run_resumable``'s (``resume``,
    ``batch_size``, ``on_batch``, ``on_step``, ``note``)."""
    run = MapRun(config, seed, setup, out, search, condition)
    return run_resumable(run, executor, **options)
