"""What a study runs (thesis 5.5): its configuration and every run's seed.

Beyond the thesis, a severity study (``damage``): each ladder (``weak:4=1.0,0.8,0.6``) is
expanded into its damage points (``damage_points``), and at each point every method runs
under both policies (keep, drop; ``model.damage.POLICIES``) and the rule method also under
limp (``policies``, ``model.limp``).
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.methods import AdaptParams
from hexagait.methods.evolution import TOP, EvolutionConfig
from hexagait.methods.ite import DEFAULT_ENTRY, ENTRIES, IteParams
from hexagait.methods.miguel import DEFAULT_CYCLES as MIGUEL_CYCLES
from hexagait.methods.miguel import MiguelParams
from hexagait.model import THESIS_SCENARIOS, Damage, check_walkable, parse_ladder
from hexagait.sim import check_cycles
from hexagait.study.methods import METHODS as REGISTRY
from hexagait.study.methods import RULES, by_role, entry, names

#: The methods that adapt from the study's behaviour map (``map``): IT&E and the hybrid of
#: the rules and IT&E (``methods.ite.hybrid``).
MAP_METHODS = names(lambda e: e.needs_map)
#: The methods a study runs when none are named: the thesis's three (ite needs a map).
THESIS_METHODS = names(lambda e: e.thesis)
#: The evolution at every damage point and policy of a severity study: a smaller one than
#: the thesis's (docs/damage.md).
DAMAGE_EVOLUTION = EvolutionConfig(generations=12, population=40, min_population=10)


@dataclass(frozen=True)
class StudyConfig:
    """What the study runs. The defaults are the thesis's protocol."""

    scenarios: tuple[tuple[int, ...], ...] = THESIS_SCENARIOS
    runs: int = param(30, "Seeded runs per online method and scenario.", low=1)
    methods: tuple[str, ...] = THESIS_METHODS
    seed: int = param(0, "Root seed: every run's seed derives from it.")
    top: int = TOP
    #: Independent evolutions per amputation scenario (distinct seeds, the same budget): the
    #: first is the thesis's (its ``top`` best are the evolution's row), the bests of all form
    #: the spread of the upper bound
    replicates: int = param(
        1,
        "Evolution: independent evolutions per scenario (distinct seeds, the same budget). "
        "The first is the thesis's, whose 30 best are the evolution's row; the best of each "
        "forms the row of the upper bound's spread. Resuming a finished study with more "
        "replicates runs only the new evolutions.",
        low=1,
    )
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    adapt: AdaptParams = field(default_factory=AdaptParams)
    miguel_cycles: int = MIGUEL_CYCLES
    miguel: MiguelParams = field(default_factory=MiguelParams)
    #: The severity study: damage specs or ladders ('weak:4=1.0,0.8,0.6'), in their order.
    damage: tuple[str, ...] = ()
    #: Per damage point and policy: runs of adapt and of miguel, evolutions (each gives its
    #: ``top`` best, re-walked) and the evolutions' settings.
    damage_runs: int = param(10, "Damage: runs of adapt and miguel per point and policy.", low=1)
    #: Runs of adapt per damage point and policy (None: ``damage_runs``); adapt's runs are
    #: cheap, so its three policies can be given more runs than the competitor's two.
    damage_adapt_runs: int | None = param(
        None, "Damage: runs of adapt per point and policy.", low=1, default_text="`damage_runs`"
    )
    damage_evolutions: int = param(1, "Damage: evolutions per point and policy.", low=1)
    damage_evolution: EvolutionConfig = DAMAGE_EVOLUTION
    #: ite: the behaviour maps (map.csv of ``hexagait map``, or its directory) and M-BOA's
    #: parameters; ite run r of a scenario adapts from map r mod len(maps)
    maps: tuple[Path, ...] = ()
    ite: IteParams = field(default_factory=IteParams)
    #: ite+rules: how the rule method's gait enters M-BOA (``methods.ite.hybrid``)
    hybrid_entry: str = param(
        DEFAULT_ENTRY,
        "ite+rules: the rule gait enters M-BOA as an observation (its own run, zero trials), "
        "as the first trial, or as an observation that guides the search without ending it "
        "(guide).",
        choices=ENTRIES,
    )

    def __post_init__(self) -> None:
        if not self.scenarios and not self.damage:
            raise ValueError("scenarios: needs at least one scenario or damage ladder")
        for s in self.scenarios:
            if not s:
                raise ValueError("scenarios: every scenario needs an amputated leg")
            check_walkable(s)
        unknown = [m for m in self.methods if m not in REGISTRY]
        if unknown or not self.methods:
            raise ValueError(
                f"methods: must be among {', '.join(REGISTRY)}, got {unknown or 'none'}"
            )
        object.__setattr__(self, "maps", tuple(Path(m) for m in self.maps))
        for method in self.map_methods:
            if not self.maps:
                raise ValueError(f"methods: {method} needs a `map` (a map.csv from `hexagait map`)")
        check_ranges(self)
        if not 1 <= self.top:
            raise ValueError(f"top: the evolution's top must be at least 1, got {self.top}")
        check_cycles(self.miguel_cycles, "miguel_cycles")
        self.damage_points()  # a bad spec is one error before anything runs

    @property
    def map_methods(self) -> tuple[str, ...]:
        """The study's methods that adapt from its map (``MAP_METHODS``)."""
        return tuple(m for m in self.methods if entry(m).needs_map)

    def runs_at_damage(self, method: str) -> int:
        """Runs of ``method`` per damage point and policy."""
        if method == by_role(RULES) and self.damage_adapt_runs is not None:
            return self.damage_adapt_runs
        return self.damage_runs

    def damage_points(self) -> list[tuple[Damage, ...]]:
        """Each ladder's damage points, in the given order (a plain spec is one point)."""
        ladders = [parse_ladder(spec) for spec in self.damage]
        for ladder in ladders:
            if len({d.site for d in ladder}) != 1 or any(not d.injuries for d in ladder):
                raise ValueError(f"damage: {ladder[0].spec!r}: a ladder damages one site")
        sites = [ladder[0].site for ladder in ladders]
        if len(set(sites)) != len(sites):
            raise ValueError(f"`damage`: a site given twice ({', '.join(sites)})")
        return ladders

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scenarios"] = [list(s) for s in self.scenarios]
        if not any(entry(m).combines for m in self.methods):  # without a hybrid: as before
            d.pop("hybrid_entry")
        maps = [str(m) for m in d.pop("maps")]
        if self.map_methods:  # one map: the manifest as before several were possible
            d["map"] = maps[0] if len(maps) == 1 else maps
        else:  # a study without ite keeps its manifest as before
            d.pop("ite")
        if self.replicates == 1:  # a study of one evolution keeps its manifest as before
            d.pop("replicates")
        if self.damage_adapt_runs is None:  # as before the option existed
            d.pop("damage_adapt_runs")
        if not self.damage:  # a study without damage keeps its manifest as before
            for key in ("damage", "damage_runs", "damage_evolutions", "damage_evolution"):
                d.pop(key)
        return d


def task_methods() -> tuple[str, ...]:
    """The methods whose runs are the study's tasks directly (an evolution's are its
    re-walks), in seed order."""
    return names(lambda e: not e.evolution)


def seed_method(method: str) -> str:
    """The method whose seed stream a method's runs take (``MethodEntry.seed_stream``): the
    hybrid's run r starts from the rule method's run r (the same seed, so the same amputation
    instant and rule gait: paired with adapt's row), every other method its own."""
    return entry(method).stream


def policies(method: str) -> tuple[str, ...]:
    """The policies ``method`` runs under at a damage point (``MethodEntry.policies``): limp
    is the rule method's alone (the competitor and the evolution keep their two)."""
    return entry(method).policies


def run_seed(root: int, method: str, legs: Sequence[int], run: int, site: str = "") -> int:
    """The seed of one run: independent streams per method, scenario and run index.

    A damage point adds its site (``Damage.site``, 'weak:4'): its own streams, the thesis's
    seeds unchanged. The severity and the policy are not in it, so the points of a ladder and
    both policies run the same seeds (paired: common random numbers)."""
    code = sum((leg + 1) * 7**i for i, leg in enumerate(sorted(legs)))
    key: tuple[int, ...] = (list(REGISTRY).index(method), code, run)
    if site:
        key += (zlib.crc32(site.encode()),)
    ss = np.random.SeedSequence(root, spawn_key=key)
    return int(ss.generate_state(1, np.uint32)[0])
