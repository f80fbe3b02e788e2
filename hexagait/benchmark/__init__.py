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

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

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
    from hexagait.benchmark.run import (
        DIAGNOSES,
        REFERENCES,
        RUNNER_METHODS,
        SCORES,
        TABLE,
        damages_of,
        evaluate,
        load_agent,
        needs_map,
        reference_agent,
        run_benchmark,
        summary_table,
    )

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "BenchmarkConfig": "hexagait.benchmark.protocol",
    "DIAGNOSES": "hexagait.benchmark.run",
    "REFERENCES": "hexagait.benchmark.run",
    "RUNNER_METHODS": "hexagait.benchmark.run",
    "SCORES": "hexagait.benchmark.run",
    "SPLITS": "hexagait.benchmark.protocol",
    "SPLIT_GROUNDS": "hexagait.benchmark.protocol",
    "TABLE": "hexagait.benchmark.run",
    "TEST_DAMAGES": "hexagait.benchmark.protocol",
    "TRAIN_DAMAGES": "hexagait.benchmark.protocol",
    "cmaes": "hexagait.benchmark.agents",
    "damages_of": "hexagait.benchmark.run",
    "evaluate": "hexagait.benchmark.run",
    "load_agent": "hexagait.benchmark.run",
    "make_ite": "hexagait.benchmark.agents",
    "needs_map": "hexagait.benchmark.run",
    "reference_agent": "hexagait.benchmark.run",
    "run_benchmark": "hexagait.benchmark.run",
    "split_setup": "hexagait.benchmark.protocol",
    "summary_table": "hexagait.benchmark.run",
}

__all__ = [
    "BenchmarkConfig",
    "DIAGNOSES",
    "REFERENCES",
    "RUNNER_METHODS",
    "SCORES",
    "SPLITS",
    "SPLIT_GROUNDS",
    "TABLE",
    "TEST_DAMAGES",
    "TRAIN_DAMAGES",
    "cmaes",
    "damages_of",
    "evaluate",
    "load_agent",
    "make_ite",
    "needs_map",
    "reference_agent",
    "run_benchmark",
    "split_setup",
    "summary_table",
]

__getattr__ = lazy_names(__name__, _OWNERS)
