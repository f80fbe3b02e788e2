"""**The** registry of the study's methods: name -> its facts as data, and its runner.

As ``sim.engines.ENGINES`` holds the engines, ``METHODS`` holds every method the study, its
tables, its figures and the benchmark know: the label and colour figures draw it with, whether
it adapts online (while walking, no trial on the damaged robot) or by trials, whether it
adapts from the study's behaviour map, the policies it runs under at a damage point, the seed
stream its runs draw from, and its runner (``module:function``, imported only when a run
needs it, so this module imports no method). Adding a method is one module with its runner
and one entry here (docs/architecture.md, "Adding a method"); ``tests/test_methods.py`` holds
every entry to the contract.

A runner is ``runner(setup, params, task) -> MethodResult``: the one result every method's
run gives the study (the scored episode and its summary, plain data).

The registry lives in ``study``: its runners take the study's ``Task`` and its parameters,
and the layers that read it (figures, gym's benchmark, the command line) are above ``study``.
The order of ``METHODS`` is the seed order (``config.run_seed``): append, never insert.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from hexagait.model.damage import POLICIES
from hexagait.model.limp import RULE_POLICIES
from hexagait.sim.episode import RunResult


@dataclass(frozen=True)
class MethodResult:
    """What one run of any method gives the study: the scored episode that stands for the run
    (its r_GP, reward terms and path) and its summary (plain data, the run's record; its
    ``trials``: the trials it spent on the damaged robot)."""

    episode: RunResult
    summary: Mapping[str, Any]


@dataclass(frozen=True)
class MethodEntry:
    """One method's facts."""

    name: str
    label: str  # in every figure and table
    colour: str  # in every figure
    #: adapts while it walks (no trial on the damaged robot; 0 trials), else by trials
    online: bool
    #: runner(setup, params, task) -> MethodResult, as "module:function" (imported when a run
    #: needs it) or the function itself
    runner: str | Callable[..., MethodResult]
    #: its Table 1 row's position (smaller first)
    rank: int
    #: its runs are whole evolutions whose best are walked again (``study.runner``), not
    #: tasks of their own; its runner re-walks one of them
    evolution: bool = False
    needs_map: bool = False  # adapts from the study's behaviour map (``--map``)
    policies: tuple[str, ...] = POLICIES  # at a damage point
    seed_stream: str = ""  # the method whose seed stream its runs take ('' : its own)
    #: what makes two of its runs differ: 'seed' (its runs draw at random), or 'map' (given its
    #: map it is deterministic, the seed only breaking exact ties, so runs on one map are one
    #: result): the study then makes one run per map, at most ``--runs`` (``runs_of``)
    varies_by: str = "seed"
    thesis: bool = False  # one of the thesis's methods (a study's default)

    def __post_init__(self) -> None:
        if self.varies_by not in VARIES_BY:
            raise ValueError(f"varies_by: must be one of {', '.join(VARIES_BY)}")
        if self.varies_by == "map" and not self.needs_map:
            raise ValueError(f"{self.name}: varies_by 'map' needs a map (needs_map)")

    def runs_of(self, runs: int, maps: int) -> int:
        """How many of ``runs`` asked-for runs per scenario are independent results: all of
        them, or for a method that varies by map one per map (``maps`` of them)."""
        return min(runs, maps) if self.varies_by == "map" else runs

    @property
    def stream(self) -> str:
        return self.seed_stream or self.name

    @property
    def task_kind(self) -> str:
        """The kind of its study tasks: its name, or 'rescore' for an evolution's re-walks."""
        return "rescore" if self.evolution else self.name

    def load(self) -> Callable[..., MethodResult]:
        """The runner (imported now)."""
        if callable(self.runner):
            return self.runner
        module, _, name = self.runner.partition(":")
        fn: Callable[..., MethodResult] = getattr(importlib.import_module(module), name)
        return fn


_TASKS = "hexagait.study.tasks"
#: MethodEntry.varies_by's choices.
VARIES_BY = ("seed", "map")

#: Every method, in seed order. The thesis's colours: Miguel orange, the proposed method green,
#: the evolution blue.
METHODS: dict[str, MethodEntry] = {
    e.name: e
    for e in (
        MethodEntry(
            "adapt",
            "proposed (rules)",
            "#2ca02c",
            online=True,
            runner=f"{_TASKS}:run_rules",
            rank=1,
            policies=RULE_POLICIES,
            thesis=True,
        ),
        MethodEntry(
            "miguel",
            "Miguel",
            "#ff7f0e",
            online=True,
            runner=f"{_TASKS}:run_competitor",
            rank=0,
            thesis=True,
        ),
        MethodEntry(
            "evolve",
            "evolution",
            "#1f77b4",
            online=False,
            runner=f"{_TASKS}:rescore",
            rank=2,
            evolution=True,
            thesis=True,
        ),
        MethodEntry(
            "ite",
            "IT&E",
            "#9467bd",
            online=False,
            runner=f"{_TASKS}:run_ite_task",
            rank=4,
            needs_map=True,
            varies_by="map",  # M-BOA on one map and damage is deterministic (docs/ite.md)
        ),
        MethodEntry(
            "ite+rules",
            "rules + IT&E",
            "#e377c2",
            online=False,
            runner=f"{_TASKS}:run_hybrid_task",
            rank=5,
            needs_map=True,
            seed_stream="adapt",  # run r starts from the rule method's run r: paired with it
        ),
    )
}


def entry(method: str) -> MethodEntry:
    """A method's entry; ValueError naming the known ones."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; known: {', '.join(METHODS)}")
    return METHODS[method]


def names(predicate: Callable[[MethodEntry], bool] = lambda e: True) -> tuple[str, ...]:
    """The methods (in seed order) whose entry satisfies ``predicate``."""
    return tuple(name for name, e in METHODS.items() if predicate(e))


def table_order() -> tuple[str, ...]:
    """The methods in Table 1's order (``rank``; equal ranks in seed order)."""
    return tuple(sorted(METHODS, key=lambda name: METHODS[name].rank))
