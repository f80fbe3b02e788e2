"""The evolution algorithm (thesis 5.4): a pure ask/tell optimiser and its run over executors."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.methods.evolution.optimiser import (
        EvolutionConfig,
        EvolutionState,
        GenerationMetrics,
        ask,
        initial_state,
        rhythm_of,
        tell,
    )
    from hexagait.methods.evolution.run import (
        COLUMNS,
        FORMAT,
        TOP,
        EvolutionRun,
        fresh_note,
        run_evolution,
    )

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "COLUMNS": "hexagait.methods.evolution.run",
    "EvolutionConfig": "hexagait.methods.evolution.optimiser",
    "EvolutionRun": "hexagait.methods.evolution.run",
    "EvolutionState": "hexagait.methods.evolution.optimiser",
    "FORMAT": "hexagait.methods.evolution.run",
    "GenerationMetrics": "hexagait.methods.evolution.optimiser",
    "TOP": "hexagait.methods.evolution.run",
    "ask": "hexagait.methods.evolution.optimiser",
    "fresh_note": "hexagait.methods.evolution.run",
    "initial_state": "hexagait.methods.evolution.optimiser",
    "rhythm_of": "hexagait.methods.evolution.optimiser",
    "run_evolution": "hexagait.methods.evolution.run",
    "tell": "hexagait.methods.evolution.optimiser",
}

__all__ = [
    "COLUMNS",
    "EvolutionConfig",
    "EvolutionRun",
    "EvolutionState",
    "FORMAT",
    "GenerationMetrics",
    "TOP",
    "ask",
    "fresh_note",
    "initial_state",
    "rhythm_of",
    "run_evolution",
    "tell",
]

__getattr__ = lazy_names(__name__, _OWNERS)
