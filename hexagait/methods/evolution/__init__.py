"""The evolution algorithm (thesis 5.4): a pure ask/tell optimiser and its run over executors."""

from hexagait.methods.evolution.optimiser import (
    EvolutionConfig,
    EvolutionState,
    GenerationMetrics,
    ask,
    initial_state,
    rhythm_of,
    tell,
)
from hexagait.methods.evolution.run import run_evolution

__all__ = [
    "EvolutionConfig",
    "EvolutionState",
    "GenerationMetrics",
    "ask",
    "initial_state",
    "rhythm_of",
    "run_evolution",
    "tell",
]
