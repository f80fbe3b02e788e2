"""The evolution run: the ask/tell optimiser of ``evolution`` driven over an executor, with a
checkpoint after every generation.

The fitness of an individual is ``scoring.score_rhythm`` of its rhythm (5 MCs, r_GP over
them) in a fresh world of the worker's own PyBullet client. Files in the output directory:

* ``checkpoint.json``: the optimiser state (generator state included) and every individual
  so far; written last in each generation, it is the commit point ``--resume`` starts from.
* ``individuals.csv``: one row per individual per generation (docs/evolution.md).
* ``evolve.json``: the sidecar (summary, configuration, Setup, versions, per-generation
  progress).

Every file is rewritten atomically from the in-memory record, so a run killed at any moment
leaves the files of its last finished generation (or of the one before), and a resumed run
rewrites them all from the checkpoint before it goes on.
"""

from __future__ import annotations

import json
import math
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np

from . import logs
from .episode import SCORE_CYCLES, Setup, environment, simulation
from .evolution import (
    EvolutionConfig,
    EvolutionState,
    ask,
    initial_state,
    phases_of,
    state_from_json,
    state_to_json,
    tell,
)
from .legs import N_LEGS
from .parallel import exclusive, map_batches
from .rhythm import GaitRhythm
from .rules import check_walkable
from .scoring import rhythm_reward_terms, score_rhythm
from .sim import SimConfig

CHECKPOINT = "checkpoint.json"
INDIVIDUALS = "individuals.csv"
SIDECAR = "evolve.json"
FORMAT = "hexagait-evolve/1"
TOP = 30

#: ``status`` column codes of individuals.csv.
STATUS_CODES = {"ok": 0, "tipped_over": 1, "blew_up": 2, "incomplete": 3}
STATUS_NAMES = {v: k for k, v in STATUS_CODES.items()}

COLUMNS = (
    ("generation", "index")
    + tuple(f"phi{leg}" for leg in range(N_LEGS))
    + ("swing", "r_gp", "elite", "failed", "status", "parent1", "parent2", "source", "steps")
)


# -- evaluation (runs in the workers) ------------------------------------------------------
@dataclass(frozen=True)
class Evaluation:
    r_gp: float | None  # None: the run failed
    status: str  # "ok", "tipped_over", "blew_up" (as Recording.status) or "incomplete"
    steps: int  # physics steps simulated, the settling included


def settle_iterations(cfg: SimConfig) -> int:
    """Control iterations of standing still before an episode (as ``Simulation.reset``)."""
    return max(1, round(cfg.settle_seconds / cfg.control_dt))


def init_worker(setup: Setup) -> None:
    """Pool initializer: create this process's PyBullet client once, before the first task.

    Ctrl-C is left to the parent, which cancels the pending tasks and reports once; without
    this every worker would print its own traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    simulation(setup)


def score_batch(
    setup: Setup, amputated: tuple[int, ...], swing: float, batch: list[tuple[float, ...]]
) -> list[Evaluation]:
    """Score each six-phase rhythm of ``batch`` (top level, so a pool can pickle it)."""
    out = []
    with exclusive:
        for phases in batch:
            rhythm = GaitRhythm(tuple(phases), swing, "evolved")
            res = score_rhythm(rhythm, amputated, SCORE_CYCLES, setup, full=False)
            status = res.status if res.r_gp is not None or res.status != "ok" else "incomplete"
            steps = (settle_iterations(setup.sim) + res.n) * setup.sim.substeps
            out.append(Evaluation(res.r_gp, status, steps))
    return out


# -- the run ---------------------------------------------------------------------------------
def identity(
    config: EvolutionConfig, amputated: Sequence[int], seed: int, setup: Setup
) -> dict[str, Any]:
    """What determines the result; a checkpoint only resumes a run with the same identity."""
    return json.loads(
        logs.to_json(
            {
                "amputated": sorted(int(i) for i in amputated),
                "seed": seed,
                "evolution": config.as_dict(),
                "cycles": SCORE_CYCLES,
                "setup": setup.as_dict(),
            }
        )
    )


def _nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


def _none(x: float) -> float | None:
    return None if isinstance(x, float) and math.isnan(x) else x


class EvolutionRun:
    """One evolution in one output directory: state, record of individuals, files."""

    def __init__(
        self,
        config: EvolutionConfig,
        amputated: Sequence[int],
        seed: int,
        setup: Setup,
        out: Path,
    ) -> None:
        self.amputated = check_walkable(amputated)  # the intact robot () is allowed too
        self.config, self.seed, self.setup, self.out = config, seed, setup, Path(out)
        self.identity = identity(config, self.amputated, seed, setup)
        self.state: EvolutionState = initial_state(config, self.amputated, seed)
        self.rows: dict[str, list[float]] = {c: [] for c in COLUMNS}
        self.progress: list[dict[str, Any]] = []
        self.resumed_from: int | None = None

    # -- checkpoint ---------------------------------------------------------------------
    @property
    def checkpoint_path(self) -> Path:
        return self.out / CHECKPOINT

    def open(self, resume: bool) -> None:
        """Refuse to overwrite an earlier run unless resuming; load it when resuming."""
        logs.ensure_dir(self.out)
        path = self.checkpoint_path
        if not path.exists():
            return
        if not resume:
            raise ValueError(
                f"{self.out} already holds an evolution run; pass --resume to continue it "
                "or choose another --out"
            )
        try:
            data = json.loads(path.read_text())
            if data.get("format") != FORMAT:
                raise KeyError("format")
            saved, state = data["identity"], state_from_json(data["state"])
            rows, progress = data["individuals"], data["progress"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: not a readable evolution checkpoint ({e})") from None
        if saved != self.identity:
            diff = sorted(k for k in self.identity if saved.get(k) != self.identity[k])
            raise ValueError(
                f"{path} was written with other settings ({', '.join(diff)} differ); "
                "resume with the same options or choose another --out"
            )
        self.state = state
        self.rows = {c: [_nan(v) for v in rows[c]] for c in COLUMNS}
        self.progress = progress
        self.resumed_from = state.generation

    def _save(self) -> None:
        logs.write_columns(self.out / INDIVIDUALS, {c: np.array(v) for c, v in self.rows.items()})
        logs.write_json(self.out / SIDECAR, self.sidecar())
        logs.write_json(
            self.checkpoint_path,
            {
                "format": FORMAT,
                "identity": self.identity,
                "state": state_to_json(self.state),
                "individuals": {c: [_none(v) for v in vals] for c, vals in self.rows.items()},
                "progress": self.progress,
            },
        )

    # -- evolving -------------------------------------------------------------------------
    def run(
        self,
        executor,
        batch_size: int | None = None,
        on_batch: Callable[[int], None] | None = None,
        on_generation: Callable[[dict[str, Any]], None] | None = None,
    ) -> dict[str, Any]:
        """Evolve until the last generation, checkpointing after each; returns the summary."""
        fn = partial(score_batch, self.setup, self.amputated, self.config.swing)
        self._save()  # a resumed run's files come from its checkpoint, whatever was there
        while not self.state.done:
            cands = ask(self.state)
            phases = [tuple(map(float, p)) for p in phases_of(cands.to_evaluate, self.amputated)]
            evals = map_batches(executor, fn, phases, batch_size, on_batch)
            self.state = tell(self.state, cands, [e.r_gp for e in evals])
            self._record(cands, evals)
            self._save()
            if on_generation is not None:
                on_generation(self.progress[-1])
        return self.summary()

    def _record(self, cands, evals: list[Evaluation]) -> None:
        st, g = self.state, cands.generation
        prev_status = self._statuses(g - 1)
        phases = phases_of(st.genes, self.amputated)
        phases[:, list(self.amputated)] = np.nan
        by_index = dict(zip(cands.pending.tolist(), evals, strict=True))
        for i in range(len(st.genes)):
            e = by_index.get(i)
            status = STATUS_CODES[e.status] if e else prev_status[int(cands.source[i])]
            row = [g, i, *phases[i], self.config.swing, st.rewards[i], float(st.elite[i])]
            row += [float(status != 0), status, *cands.parents[i], cands.source[i]]
            row.append(e.steps if e else 0)
            for c, v in zip(COLUMNS, row, strict=True):
                self.rows[c].append(float(v))
        r = st.rewards[~np.isnan(st.rewards)]
        self.progress.append(
            {
                "generation": g,
                "size": len(st.genes),
                "evaluated": len(evals),
                "failed": int(np.isnan(st.rewards[cands.pending]).sum()),
                "sigma": cands.sigma,
                "best": float(r.max()) if len(r) else None,
                "mean": float(r.mean()) if len(r) else None,
                "best_so_far": self._best_so_far(),
            }
        )

    def _statuses(self, generation: int) -> dict[int, int]:
        g = np.array(self.rows["generation"])
        sel = g == generation
        idx = np.array(self.rows["index"])[sel].astype(int)
        status = np.array(self.rows["status"])[sel].astype(int)
        return dict(zip(idx.tolist(), status.tolist(), strict=True))

    def _best_so_far(self) -> float | None:
        top = self.top(1)
        return top[0]["r_gp"] if top else None

    # -- results ----------------------------------------------------------------------------
    def top(self, count: int = TOP) -> list[dict[str, Any]]:
        """The ``count`` best simulated individuals of the whole run (elite copies are not
        counted again), best first; ties go to the earlier one."""
        rows = self.rows
        r = np.array(rows["r_gp"])
        sim = (np.array(rows["elite"]) == 0) & ~np.isnan(r)
        idx = np.flatnonzero(sim)
        order = idx[np.argsort(-r[idx], kind="stable")][:count]
        out = []
        for j in order:
            phases = [rows[f"phi{leg}"][j] for leg in range(N_LEGS)]
            out.append(
                {
                    "r_gp": float(r[j]),
                    "phases": [None if math.isnan(p) else float(p) for p in phases],
                    "generation": int(rows["generation"][j]),
                    "index": int(rows["index"][j]),
                }
            )
        return out

    def summary(self) -> dict[str, Any]:
        st = self.state
        rows = self.rows
        simulated = np.array(rows["elite"]) == 0
        failed = simulated & (np.array(rows["failed"]) == 1)
        top = self.top(TOP)
        best = top[0] if top else None
        if best is not None and st.done:  # the final best, walked once more for its terms
            best = {**best, "reward_terms": _best_terms(self, tuple(best["phases"]))}
        return {
            "best": best,
            "top": top,
            "generations": st.generation,
            "evaluations": int(simulated.sum()),
            "failed_evaluations": int(failed.sum()),
            "physics_steps": int(np.array(rows["steps"]).sum()),
            "finished": st.done,
            "amputated": list(self.amputated),
            "fixed_leg": st.fixed_leg,
            "free_legs": list(st.free_legs),
            "swing": self.config.swing,
            "seed": self.seed,
            "population_sizes": list(self.config.sizes()),
        }

    def sidecar(self) -> dict[str, Any]:
        return {
            "summary": self.summary(),
            "config": {"command": "evolve", **self.identity},
            "environment": environment(),
            "progress": self.progress,
            "files": {"individuals": INDIVIDUALS, "checkpoint": CHECKPOINT},
            "status_codes": STATUS_CODES,
        }


@lru_cache(maxsize=4)
def _best_terms(run: EvolutionRun, phases: tuple[float | None, ...]) -> dict | None:
    return rhythm_reward_terms(phases, run.config.swing, run.amputated, run.setup)


def run_evolution(
    config: EvolutionConfig,
    amputated: Sequence[int],
    seed: int,
    setup: Setup,
    out: Path,
    executor,
    *,
    resume: bool = False,
    batch_size: int | None = None,
    on_batch: Callable[[int], None] | None = None,
    on_generation: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Run (or with ``resume`` continue) one evolution into ``out``; returns the summary."""
    run = EvolutionRun(config, amputated, seed, setup, out)
    run.open(resume)
    return run.run(executor, batch_size, on_batch, on_generation)
