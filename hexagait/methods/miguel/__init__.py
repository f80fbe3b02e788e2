"""The sensory-feedback competitor: Miguel-Blanco & Manoonpong (2020), as adapted in thesis 5.2.

Split by job, as ``methods.evolution`` is: ``dynamics`` (the per-leg SO(2) oscillators, the
load feedback, the forward model and the dual-rate learners: pure state updates),
``rhythm`` (the effective rhythm estimated from the feet, and the oscillator phase of the
primitives ablation) and ``run`` (the closed-loop episode, ``run_miguel``). This face names
the method's nouns; its update functions are imported from their modules.
"""

from hexagait.methods.miguel.dynamics import (
    DEFAULT_CYCLES,
    DRIVES,
    LEARNERS,
    MiguelParams,
    MiguelState,
    step,
)
from hexagait.methods.miguel.rhythm import DerivedRhythm, derive_rhythm
from hexagait.methods.miguel.run import config, run_miguel

__all__ = [
    "DEFAULT_CYCLES",
    "DRIVES",
    "LEARNERS",
    "DerivedRhythm",
    "MiguelParams",
    "MiguelState",
    "config",
    "derive_rhythm",
    "run_miguel",
    "step",
]
