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
from dataclasses import dataclass, field
from typing import Any

from hexagait.model import POLICIES, RULE_POLICIES
from hexagait.sim import RunResult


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
    #: the part it plays in the thesis's findings and the study's reports (``ROLES``; one
    #: method per role, ``by_role``), '' for none
    role: str = ""
    #: the figure families that draw it (``drawn_in``): family -> its place (column, row or
    #: line) among the family's methods
    figures: Mapping[str, int] = field(default_factory=dict, compare=False)
    #: the methods it combines (a hybrid: run one after the other), each compared with it at
    #: every budget of trials (``study.budgets``)
    combines: tuple[str, ...] = ()
    #: the method that is this one told nothing (the damage diagnosed from the robot's own
    #: sensing, ``methods.diagnosis``): ``hexagait benchmark --detect`` runs it in this one's
    #: row; '' for none
    untold: str = ""

    def __post_init__(self) -> None:
        if self.role and self.role not in ROLES:
            raise ValueError(f"role: must be one of {', '.join(ROLES)}, got {self.role!r}")
        if self.varies_by not in VARIES_BY:
            raise ValueError(f"varies_by: must be one of {', '.join(VARIES_BY)}")
        if self.varies_by == "map" and not self.needs_map:
            raise ValueError(f"{self.name}: varies_by 'map' needs a map (needs_map)")

    def runs_of(self, runs: int, maps: int) -> int:
        """How many of ``runs`` asked-for runs per scenario are independent results: all of
        them, or for a method that varies by map one per map (``maps`` of them)."""
        return min(runs, maps) if self.varies_by == "map" else runs

    @property
    def by_trials(self) -> bool:
        """It adapts by trials on the damaged robot, each a record's history (the evolution's
        trials are its evaluations, held in its individuals instead)."""
        return not self.online and not self.evolution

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
#: The roles in the thesis's findings: the proposed method (the rules), the competitor it is
#: judged against, the evolution as the upper bound, the method that adapts by trials from a
#: behaviour map, and the two combined (``MethodEntry.role``).
RULES, COMPETITOR, UPPER_BOUND, BY_TRIALS, HYBRID = (
    "rules",
    "competitor",
    "upper bound",
    "by trials",
    "hybrid",
)
ROLES = (RULES, COMPETITOR, UPPER_BOUND, BY_TRIALS, HYBRID)
#: The figure families that draw chosen methods (``MethodEntry.figures``): the pair maps'
#: columns (Figs. 11-16), the gait diagrams' rows (Figs. 17-19), the best runs drawn over the
#: evolution's best per generation (Fig. 21), the adaptation's correlations (Fig. 10) and the
#: reward against trials on the damaged robot.
PAIR_MAPS, GAITS, BEST_PER_GENERATION, ADAPTATION, TRIALS = (
    "pair_maps",
    "gaits",
    "best_per_generation",
    "adaptation",
    "trials",
)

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
            role=RULES,
            figures={PAIR_MAPS: 2, GAITS: 0, BEST_PER_GENERATION: 0, ADAPTATION: 0},
            untold="adapt-detect",
        ),
        MethodEntry(
            "miguel",
            "Miguel",
            "#ff7f0e",
            online=True,
            runner=f"{_TASKS}:run_competitor",
            rank=0,
            thesis=True,
            role=COMPETITOR,
            figures={PAIR_MAPS: 1, GAITS: 1, BEST_PER_GENERATION: 1},
        ),
        MethodEntry(
            "evolve",
            "evolution",
            "#1f77b4",
            online=False,
            runner=f"{_TASKS}:rescore",
            rank=3,
            evolution=True,
            thesis=True,
            role=UPPER_BOUND,
            figures={PAIR_MAPS: 0, GAITS: 2, TRIALS: 0},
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
            role=BY_TRIALS,
            figures={TRIALS: 1},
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
            role=HYBRID,
            figures={TRIALS: 2},
            combines=("adapt", "ite"),
            untold="hybrid-detect",
        ),
        MethodEntry(
            "adapt-detect",
            "rules, told nothing",
            "#17becf",
            online=True,
            runner=f"{_TASKS}:run_rules_untold",
            rank=2,  # beside the told rules in Table 1
            policies=RULE_POLICIES,  # what the rules do with a diagnosed damage
            seed_stream="adapt",  # run r strikes at the told method's run r's instant
        ),
        MethodEntry(
            "hybrid-detect",
            "rules + IT&E, told nothing",
            "#bcbd22",
            online=False,
            runner=f"{_TASKS}:run_hybrid_untold",
            rank=6,  # after the told hybrid in Table 1
            needs_map=True,
            seed_stream="adapt",  # run r strikes at the told rule method's run r's instant
            combines=("adapt-detect", "ite"),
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


def by_role(role: str) -> str:
    """The method that plays ``role`` (``ROLES``); ValueError when none does."""
    found = [name for name, e in METHODS.items() if e.role == role]
    if role not in ROLES or not found:
        raise ValueError(f"no method plays the role {role!r}; roles: {', '.join(ROLES)}")
    return found[0]


def drawn_in(family: str) -> tuple[str, ...]:
    """The methods figure family ``family`` draws, in its order (their places in it)."""
    drawn = [name for name, e in METHODS.items() if family in e.figures]
    return tuple(sorted(drawn, key=lambda name: METHODS[name].figures[family]))


def evolution_bests(method: str) -> str:
    """The row of an evolution's replicates' bests (each independent evolution's best
    individual re-walked): not a method of results.csv, formed from ``method``'s rows."""
    return f"{method}_bests"
