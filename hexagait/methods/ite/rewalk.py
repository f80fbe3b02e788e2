"""A map's elites re-walked on a damaged robot: the best gait any search over the map can
find for that damage, the bound on what M-BOA can reach (docs/ite.md).

``rewalk_elites`` walks the elites (all, or a seeded sample of them) with the scenario's legs lost,
through an executor in batches (``genome.evaluate_gaits``: one batched call per task on an
engine that batches), and returns each scenario's best elite. A sample gives a lower bound of
the map's best.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from hexagait.infra import map_batches
from hexagait.methods.ite.genome import evaluate_gaits
from hexagait.methods.ite.map_file import BehaviourMap
from hexagait.model import check_walkable
from hexagait.sim import Setup


@dataclass(frozen=True)
class Rewalked:
    """One scenario's re-walk: how many elites, the best of them and its row in the map."""

    legs: tuple[int, ...]
    walked: int
    failed: int
    best_r_gp: float | None  # None: every walked elite failed
    best_row: int | None
    best_intact_r_gp: float | None  # that elite's r_GP in the map (the intact robot)


def elite_sample(bmap: BehaviourMap, sample: int | None, seed: int) -> np.ndarray:
    """The map rows to walk: all (``sample`` None or at least the map's size), else ``sample``
    rows drawn without replacement by a generator seeded with ``seed``, in map order."""
    n = len(bmap)
    if sample is None or sample >= n:
        return np.arange(n)
    if sample < 1:
        raise ValueError(f"sample: must be at least 1, got {sample}")
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    return np.sort(rng.choice(n, size=sample, replace=False))


def rewalk_elites(
    bmap: BehaviourMap,
    scenarios: Sequence[Sequence[int]],
    setup: Setup,
    executor,
    *,
    sample: int | None = None,
    seed: int = 0,
    batch_size: int | None = None,
    on_batch: Callable[[int], None] | None = None,
) -> list[Rewalked]:
    """Each scenario's best elite of ``bmap`` walked with its legs lost (the same rows for
    every scenario, ``elite_sample``)."""
    rows = elite_sample(bmap, sample, seed)
    gaits = [bmap.gaits[j] for j in rows]
    out = []
    for legs in scenarios:
        legs = check_walkable(tuple(legs))
        fn = partial(evaluate_gaits, setup, legs)
        evals = map_batches(executor, fn, gaits, batch_size, on_batch)
        r = np.array([np.nan if e.r_gp is None else e.r_gp for e in evals])
        ok = np.isfinite(r)
        if ok.any():
            k = int(np.nanargmax(r))
            best, row = float(r[k]), int(rows[k])
            intact: float | None = float(bmap.r_gp[row])
        else:
            best, row, intact = None, None, None
        out.append(Rewalked(legs, len(rows), int((~ok).sum()), best, row, intact))
    return out
