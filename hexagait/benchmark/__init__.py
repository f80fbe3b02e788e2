"""The benchmark protocol (docs/benchmark.md): its settings (``protocol``: the splits'
damages and grounds, the tracks, ``hexagait benchmark``'s options), its run (``run``: agents
under a ``Protocol`` wrapper on the held-out damages, the reference rows, ``scores.csv`` and
``table.md``) and the rhythm track's agents (``agents``).

Above ``hexagait.gym``, whose environments it runs, and ``hexagait.study``, whose runners
give its reference rows. ``protocol`` needs no extra; ``run`` and ``agents`` need the gym
extra. The names load on first use (PEP 562), so the command's options are made without
importing gymnasium.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hexagait.benchmark.agents import cmaes, make_ite
    from hexagait.benchmark.protocol import (
        SPLIT_GROUNDS,
        SPLITS,
        TEST_DAMAGES,
        TRAIN_DAMAGES,
        BenchmarkConfig,
        split_setup,
    )
    from hexagait.benchmark.run import evaluate, run_benchmark

#: Each public name and the module that owns it.
_OWNERS = {
    "BenchmarkConfig": "protocol",
    "SPLITS": "protocol",
    "SPLIT_GROUNDS": "protocol",
    "TEST_DAMAGES": "protocol",
    "TRAIN_DAMAGES": "protocol",
    "split_setup": "protocol",
    "evaluate": "run",
    "run_benchmark": "run",
    "cmaes": "agents",
    "make_ite": "agents",
}

__all__ = [
    "SPLITS",
    "SPLIT_GROUNDS",
    "TEST_DAMAGES",
    "TRAIN_DAMAGES",
    "BenchmarkConfig",
    "cmaes",
    "evaluate",
    "make_ite",
    "run_benchmark",
    "split_setup",
]


def __getattr__(name: str) -> Any:
    if name in _OWNERS:
        return getattr(import_module(f"hexagait.benchmark.{_OWNERS[name]}"), name)
    raise AttributeError(f"module 'hexagait.benchmark' has no attribute {name!r}")
