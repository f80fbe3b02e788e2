"""The evolution run: the ask/tell optimiser of ``evolution`` driven over an executor, with a
checkpoint after every generation.

The fitness of an individual is ``scoring.score_rhythm`` of its rhythm (5 MCs, r_GP over
them) in a fresh world of the worker's own PyBullet client. Files in the output directory:

* ``checkpoint.json``: the optimiser state (generator state included) and every individual
  so far; written last in each generation, it is the commit point a resume starts from.
* ``individuals.csv``: one row per individual per generation (docs/evolution.md).
* ``evolve.json``: the sidecar (summary, configuration, Setup, versions, per-generation
  progress).

Every file is rewritten atomically from the in-memory record, so a run killed at any moment
leaves the files of its last finished generation (or of the one before), and a resumed run
rewrites them all from the checkpoint before it goes on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import (
    STATUS_CODES,
    ResumableRun,
    RunDirectory,
    first_line,
    logs,
    run_identity,
    run_resumable,
)
from hexagait.infra import fresh_note as _fresh_note
from hexagait.infra import read_checkpoint as _read_checkpoint
from hexagait.methods.evolution.optimiser import (
    EvolutionConfig,
    EvolutionState,
    ask,
    generator,
    initial_state,
    phases_of,
    state_from_json,
    state_to_json,
    tell,
)
from hexagait.methods.scoring import rhythm_reward_terms, score_rhythms
from hexagait.model import N_LEGS, Condition, GaitRhythm
from hexagait.sim import SCORE_CYCLES, Setup, damaged_setup, environment

CHECKPOINT = "checkpoint.json"
INDIVIDUALS = "individuals.csv"
SIDECAR = "evolve.json"
FORMAT = "hexagait-evolve/1"
TOP = 30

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


def score_batch(
    setup: Setup, condition: Condition, swing: float, batch: list[tuple[float, ...]]
) -> list[Evaluation]:
    """Score each six-phase rhythm of ``batch`` (top level, so a pool can pickle it) under
    ``condition``: the legs it treats as lost lifted (``Condition.told``), its damage
    (joint and geometry) acting from the start."""
    walks = [(GaitRhythm(tuple(phases), swing, "evolved"), condition) for phases in batch]
    out = []
    for res in score_rhythms(walks, SCORE_CYCLES, setup):  # batched where the engine batches
        status = res.status if res.r_gp is not None or res.status != "ok" else "incomplete"
        steps = (setup.sim.settle_iterations + res.n) * setup.sim.steps_per_iteration
        out.append(Evaluation(res.r_gp, status, steps))
    return out


#: An item of a run searched on other settings (``search``): which setup walks it, the
#: search's or the judge's, and the six phases.
SEARCH, JUDGE = "search", "judge"


def score_two(
    search: Setup,
    judge: Setup,
    condition: Condition,
    swing: float,
    batch: list[tuple[str, tuple[float, ...]]],
) -> list[Evaluation]:
    """``score_batch`` of each ``(which, phases)`` item on the ``search`` or the ``judge``
    setup, in order (top level, so a pool can pickle it)."""
    out: list[Evaluation | None] = [None] * len(batch)
    for which, setup in ((SEARCH, search), (JUDGE, judge)):
        idx = [i for i, (w, _) in enumerate(batch) if w == which]
        if idx:
            evals = score_batch(setup, condition, swing, [batch[i][1] for i in idx])
            for i, e in zip(idx, evals, strict=True):
                out[i] = e
    return [e for e in out if e is not None]


# -- the run ---------------------------------------------------------------------------------
def identity(
    config: EvolutionConfig,
    condition: Condition,
    seed: int,
    setup: Setup,
    search: Setup | None = None,
) -> dict[str, Any]:
    """What determines the result; a checkpoint only resumes a run with the same identity:
    the legs ``condition`` treats as lost ('amputated') and its damage.

    (An amputation's identity has no damage entry, as before damage existed; a run searched
    on its judge's settings has no search entry.)"""
    damage = condition.injury
    data: dict[str, Any] = {
        "amputated": sorted(int(i) for i in condition.told()),
        "seed": seed,
        "evolution": config.as_dict(),
        "cycles": SCORE_CYCLES,
        "setup": setup.as_dict(),
    }
    if search is not None:
        data["search_setup"] = search.as_dict()
    if damage is not None and damage.injuries:
        data["damage"] = damage.spec
    return run_identity(data)


#: The generators a checkpoint may name (``evolution.generator`` builds the one named).
BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


def read_checkpoint(path: Path, identity: dict[str, Any]) -> dict[str, Any]:
    """A checkpoint's state, individuals and progress, every part checked, for a run of
    ``identity``.

    A checkpoint of other settings raises a ValueError naming the settings that differ
    (checked first, so nothing of such a file is built). A truncated or damaged file raises
    one ValueError naming it: a checkpoint is only ever written whole (atomically), so damage
    means something else wrote or cut it."""
    return checked_checkpoint(
        path, _read_checkpoint(path, FORMAT, identity, "evolution checkpoint")
    )


def checked_checkpoint(path: Path, data: dict[str, Any]) -> dict[str, Any]:
    """The state, individuals and progress of a checkpoint's ``data`` whose format and
    identity are checked, every part checked (one ValueError naming ``path``)."""
    saved = data["identity"]
    try:
        rows, progress, raw = data["individuals"], data["progress"], data["state"]
        if not isinstance(progress, list) or not isinstance(rows, dict):
            raise ValueError("progress or individuals of the wrong type")
        # the state's own settings must be the identity's (bounded: the caller's settings)
        if not isinstance(raw, dict) or raw.get("config") != saved.get("evolution"):
            raise ValueError("the state's settings differ from its identity")
        if not isinstance(raw.get("rng_state"), dict) or (
            raw["rng_state"].get("bit_generator") not in BIT_GENERATORS
        ):
            raise ValueError("no known generator state")
        state = state_from_json(raw)
        generator(state.rng_state)  # the generator state must be usable
        if list(state.amputated) != saved.get("amputated"):
            raise ValueError("the state's legs differ from its identity")
        if not 0 <= state.generation <= state.config.generations:
            raise ValueError(f"generation {state.generation} is out of range")
        table = {c: [_cell(v) for v in rows[c]] for c in COLUMNS}
        if len({len(v) for v in table.values()}) != 1:
            raise ValueError("the individuals' columns differ in length")
    except KeyError as e:
        raise ValueError(f"{path}: not a readable evolution checkpoint (no {e})") from None
    except Exception as e:  # any damage at all is the same one-line error
        raise ValueError(f"{path}: not a readable evolution checkpoint ({first_line(e)})") from None
    return {"identity": saved, "state": state, "individuals": table, "progress": progress}


#: A generation's progress entries that are the search's numbers (``search_`` in their name
#: when the search runs on other settings than the judge).
_SEARCH_KEYS = ("best", "mean", "best_so_far")


def _judged(path: Path, data: Any) -> list[dict[str, Any]] | None:
    """A checkpoint's judge re-walks (None: not walked yet), checked."""
    if data is None:
        return None
    keys = {"generation", "index", "r_gp", "status", "steps"}
    if not isinstance(data, list) or not all(
        isinstance(d, dict) and set(d) == keys and isinstance(d["generation"], int) for d in data
    ):
        raise ValueError(f"{path}: not a readable evolution checkpoint (bad judge re-walks)")
    return data


def _cell(x: Any) -> float:
    """A checkpoint's table cell: a number, or None for NaN."""
    if x is None:
        return math.nan
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise ValueError(f"individuals hold {x!r}, not a number")
    return float(x)


def _none(x: float) -> float | None:
    return None if isinstance(x, float) and math.isnan(x) else x


class EvolutionRun(ResumableRun):
    """One evolution in one output directory: state, record of individuals, files."""

    def __init__(
        self,
        config: EvolutionConfig,
        condition: Condition,
        seed: int,
        setup: Setup,
        out: Path,
        search: Setup | None = None,
    ) -> None:
        """``condition``: the robot's damage and the legs the rhythm has no genes for (the
        ones it treats as lost: lost, or given up under its policy, ``Condition.told``),
        derived once here; its damage (``Condition.injury``) is what else is wrong with the
        robot in every evaluation; ``search``: the setup the generations' episodes run on,
        when not ``setup``. ``setup`` is then the judge: after the last generation the
        search's ``TOP`` best are walked again on it, and the run's bests are theirs
        (``judged``)."""
        self.condition = condition
        self.amputated = condition.told()  # the intact robot () is allowed too
        self.config, self.seed, self.out = config, seed, Path(out)
        injury = condition.injury
        self.damage = injury if injury is not None and injury.injuries else None
        self.setup = damaged_setup(setup, self.damage)  # the robot (identity, sidecar)
        self._base_setup = setup  # what score_rhythm damages itself (once)
        self._base_search = search
        self.search = None if search is None else damaged_setup(search, self.damage)
        self.identity = identity(config, condition, seed, self.setup, self.search)
        #: with ``search``: the judge's re-walks of the search's best, once the last
        #: generation is done (generation, index, the judge's r_GP and status of each)
        self.judged: list[dict[str, Any]] | None = None
        self.state: EvolutionState = initial_state(config, self.amputated, seed)
        self.rows: dict[str, list[float]] = {c: [] for c in COLUMNS}
        self.progress: list[dict[str, Any]] = []
        self.resumed_from: int | None = None
        self.directory = RunDirectory(self.out, CHECKPOINT, FORMAT, "evolution", self.identity)
        #: the final best's reward terms by its phases: walked once, however often asked
        self._terms: dict[tuple[float | None, ...], dict | None] = {}

    # -- checkpoint ---------------------------------------------------------------------
    def _load(self, saved: dict[str, Any] | None) -> None:
        if saved is not None:
            data = checked_checkpoint(self.checkpoint_path, saved)
            self.state = data["state"]
            self.rows = data["individuals"]
            self.progress = data["progress"]
            self.resumed_from = self.state.generation
            if self.search is not None:
                self.judged = _judged(self.checkpoint_path, saved.get("judged"))

    def _save(self) -> None:
        logs.write_columns(self.out / INDIVIDUALS, self._individuals())
        logs.write_sidecar(self.out / SIDECAR, FORMAT, **self.sidecar())
        data: dict[str, Any] = {
            "state": state_to_json(self.state),
            "individuals": {c: [_none(v) for v in vals] for c, vals in self.rows.items()},
            "progress": self.progress,
        }
        if self.search is not None:
            data["judged"] = self.judged
        self.directory.save(data)

    def _individuals(self) -> dict[str, np.ndarray]:
        """individuals.csv's columns. Searched on other settings, the search's r_GP is
        ``search_r_gp`` and ``r_gp`` is the judge's, known for the re-walked best only."""
        cols = {c: np.array(v) for c, v in self.rows.items()}
        if self.search is None:
            return cols
        judge = np.full(len(cols["r_gp"]), np.nan)
        if self.judged:
            at = {(int(g), int(i)): j for j, (g, i) in enumerate(zip(*self._keys(), strict=True))}
            for entry in self.judged:
                j = at.get((entry["generation"], entry["index"]))
                if j is not None and entry["r_gp"] is not None:
                    judge[j] = entry["r_gp"]
        out: dict[str, np.ndarray] = {}
        for c, v in cols.items():
            if c == "r_gp":
                out["r_gp"] = judge
                out["search_r_gp"] = v
            else:
                out[c] = v
        return out

    def _keys(self) -> tuple[np.ndarray, np.ndarray]:
        """Each row's generation and index, of its simulated (not elite-copy) rows only;
        an elite copy's row gets a key no entry has."""
        g = np.array(self.rows["generation"], dtype=int)
        i = np.array(self.rows["index"], dtype=int)
        copy = np.array(self.rows["elite"]) != 0
        return np.where(copy, -1, g), i

    # -- evolving (``run``, one generation a step) ------------------------------------------
    @property
    def done(self) -> bool:
        return self.state.done and (self.search is None or self.judged is not None)

    def _worker(self) -> Callable[[list[Any]], list[Evaluation]]:
        if self._base_search is not None:
            return partial(
                score_two,
                self._base_search,
                self._base_setup,
                self.condition,
                self.config.swing,
            )
        return partial(score_batch, self._base_setup, self.condition, self.config.swing)

    def _step(self, evaluate: Callable[[list[Any]], list[Any]]) -> None:
        if self.state.done:  # searched on other settings: the search's best, judged
            self._judge(evaluate)
            return
        cands = ask(self.state)
        phases = [tuple(map(float, p)) for p in phases_of(cands.to_evaluate, self.amputated)]
        evals = evaluate(phases if self.search is None else [(SEARCH, p) for p in phases])
        self.state, _ = tell(self.state, cands, [e.r_gp for e in evals])
        self._record(cands, evals)

    def _judge(self, evaluate: Callable[[list[Any]], list[Any]]) -> None:
        """The search's ``TOP`` best walked again on the judge (``setup``)."""
        top = self._search_top(TOP)
        items = [(JUDGE, tuple(0.0 if p is None else p for p in t["phases"])) for t in top]
        evals = evaluate(items)
        self.judged = [
            {
                "generation": t["generation"],
                "index": t["index"],
                "r_gp": e.r_gp,
                "status": e.status,
                "steps": e.steps,
            }
            for t, e in zip(top, evals, strict=True)
        ]
        r = [e.r_gp for e in evals if e.r_gp is not None]
        self.progress.append(
            {
                "generation": self.state.generation,
                "judged": len(evals),
                "failed": len(evals) - len(r),
                "best": max(r) if r else None,
                "mean": float(np.mean(r)) if r else None,
                "best_so_far": max(r) if r else None,
            }
        )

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
        top = self._search_top(1)
        entry = {
            "generation": g,
            "size": len(st.genes),
            "evaluated": len(evals),
            "failed": int(np.isnan(st.rewards[cands.pending]).sum()),
            "sigma": cands.sigma,
            "best": float(r.max()) if len(r) else None,
            "mean": float(r.mean()) if len(r) else None,
            "best_so_far": top[0]["r_gp"] if top else None,
        }
        if self.search is not None:  # the search's numbers, named so
            entry = {f"search_{k}" if k in _SEARCH_KEYS else k: v for k, v in entry.items()}
        self.progress.append(entry)

    def _statuses(self, generation: int) -> dict[int, int]:
        g = np.array(self.rows["generation"])
        sel = g == generation
        idx = np.array(self.rows["index"])[sel].astype(int)
        status = np.array(self.rows["status"])[sel].astype(int)
        return dict(zip(idx.tolist(), status.tolist(), strict=True))

    # -- results ----------------------------------------------------------------------------
    def top(self, count: int = TOP) -> list[dict[str, Any]]:
        """The ``count`` best individuals of the whole run, best first.

        Searched on the judge's settings: the best simulated individuals (elite copies are
        not counted again), ties to the earlier one. Searched on other settings: the
        search's ``TOP`` best by the judge's r_GP of their re-walk (failed ones last, ties in
        the search's order), each with its ``search_r_gp``; before the re-walk their
        ``r_gp`` is None."""
        top = self._search_top(TOP if self.search is not None else count)
        if self.search is None:
            return top
        for t in top:
            t["search_r_gp"] = t["r_gp"]
            t["r_gp"] = None
        if self.judged is not None:
            for t, j in zip(top, self.judged, strict=True):
                t["r_gp"] = j["r_gp"]
            order = sorted(
                range(len(top)),
                key=lambda k: (top[k]["r_gp"] is None, -(top[k]["r_gp"] or 0.0), k),
            )
            top = [top[k] for k in order]
        return [
            {"r_gp": t["r_gp"], "search_r_gp": t["search_r_gp"]}
            | {k: v for k, v in t.items() if k not in ("r_gp", "search_r_gp")}
            for t in top[:count]
        ]

    def _search_top(self, count: int) -> list[dict[str, Any]]:
        """The ``count`` best simulated individuals by the r_GP the search gave them."""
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
        if best is not None and best["r_gp"] is None:
            best = None  # searched on other settings: no judged best yet, or none walked
        if best is not None and self.done:  # the final best, walked once more for its terms
            best = {**best, "reward_terms": self._best_terms(tuple(best["phases"]))}
        steps = int(np.array(rows["steps"]).sum())
        judged: dict[str, Any] = {}
        if self.search is not None:
            judged = {
                "judge_evaluations": len(self.judged or ()),
                "judge_physics_steps": sum(j["steps"] for j in self.judged or ()),
            }
        return {
            "best": best,
            "top": top,
            "generations": st.generation,
            "evaluations": int(simulated.sum()),
            "failed_evaluations": int(failed.sum()),
            "physics_steps": steps,
            **judged,
            "finished": self.done,
            "amputated": list(self.amputated),
            "damage": self.damage.spec if self.damage else "intact",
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
            "environment": self._environment(),
            "progress": self.progress,
            "files": {"individuals": INDIVIDUALS, "checkpoint": CHECKPOINT},
            "status_codes": STATUS_CODES,
        }

    def _environment(self) -> dict[str, str]:
        env = environment(self.setup.sim.engine)
        if self.search is not None:
            env |= environment(self.search.sim.engine)
        return env

    def _best_terms(self, phases: tuple[float | None, ...]) -> dict | None:
        """The reward terms of the gait with ``phases``, walked once more (once per run)."""
        if phases not in self._terms:
            self._terms[phases] = rhythm_reward_terms(
                phases, self.config.swing, self.condition, self._base_setup
            )
        return self._terms[phases]


def run_evolution(
    config: EvolutionConfig,
    condition: Condition,
    seed: int,
    setup: Setup,
    out: Path,
    executor,
    *,
    on_generation: Callable[[dict[str, Any]], None] | None = None,
    search: Setup | None = None,
    **options: Any,
) -> dict[str, Any]:
    """Run (or with ``resume`` continue) one evolution into ``out``; returns the summary.

    ``condition``: the robot's damage and the legs it treats as lost (``EvolutionRun``);
    ``on_generation(entry)`` hears each generation's progress entry; ``search``: the setup
    the generations run on, ``setup`` judging their best (``EvolutionRun``); ``options`` are
    ``infra.resume.run_resumable``'s (``resume``, ``batch_size``, ``on_batch``, ``note``)."""
    run = EvolutionRun(config, condition, seed, setup, out, search)
    return run_resumable(run, executor, on_step=on_generation, **options)


def fresh_note(dirs: Sequence[Path]) -> str:
    """The one line that says a resume found nothing to resume."""
    return _fresh_note(list(dirs), "evolution")
