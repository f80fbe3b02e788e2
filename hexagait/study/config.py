"""What a study runs (thesis 5.5): its configuration and every run's seed."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.methods.adapt import AdaptParams
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.evolution.run import TOP
from hexagait.methods.ite.mboa import IteParams
from hexagait.methods.miguel import DEFAULT_CYCLES as MIGUEL_CYCLES
from hexagait.methods.miguel import MiguelParams
from hexagait.model.rules import check_walkable
from hexagait.sim.episode import check_cycles

#: The study's methods. The order fixes every run's seed (``run_seed``): append, never insert.
METHODS = ("adapt", "miguel", "evolve", "ite")
#: The methods a study runs when none are named: the thesis's three (ite needs a map).
THESIS_METHODS = ("adapt", "miguel", "evolve")


@dataclass(frozen=True)
class StudyConfig:
    """What the study runs. The defaults are the thesis's protocol."""

    scenarios: tuple[tuple[int, ...], ...] = ((0,), (4,), (2,))
    runs: int = 30
    methods: tuple[str, ...] = THESIS_METHODS
    seed: int = 0
    top: int = TOP
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    adapt: AdaptParams = field(default_factory=AdaptParams)
    miguel_cycles: int = MIGUEL_CYCLES
    miguel: MiguelParams = field(default_factory=MiguelParams)
    #: ite: the behaviour map (map.csv of ``hexagait map``, or its directory) and M-BOA's
    #: parameters; every ite run of the study adapts from this one map
    map: Path | None = None
    ite: IteParams = field(default_factory=IteParams)

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise ValueError("scenarios: needs at least one scenario")
        for s in self.scenarios:
            if not s:
                raise ValueError("scenarios: every scenario needs an amputated leg")
            check_walkable(s)
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown or not self.methods:
            raise ValueError(
                f"methods: must be among {', '.join(METHODS)}, got {unknown or 'none'}"
            )
        if "ite" in self.methods and self.map is None:
            raise ValueError("methods: ite needs --map FILE (a map.csv from `hexagait map`)")
        if self.runs < 1:
            raise ValueError(f"runs: must be at least 1, got {self.runs}")
        if not 1 <= self.top:
            raise ValueError(f"top: the evolution's top must be at least 1, got {self.top}")
        check_cycles(self.miguel_cycles, "miguel_cycles")

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["scenarios"] = [list(s) for s in self.scenarios]
        d["map"] = None if self.map is None else str(self.map)
        return d


def run_seed(root: int, method: str, legs: Sequence[int], run: int) -> int:
    """The seed of one run: independent streams per method, scenario and run index."""
    code = sum((leg + 1) * 7**i for i, leg in enumerate(sorted(legs)))
    ss = np.random.SeedSequence(root, spawn_key=(METHODS.index(method), code, run))
    return int(ss.generate_state(1, np.uint32)[0])
