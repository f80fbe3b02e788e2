"""The methods that find a gait for the damaged robot.

``adapt`` (the coordination-rule method, thesis ch. 4), ``miguel`` (the sensory-feedback
competitor, Miguel-Blanco & Manoonpong 2020), ``evolution`` (the upper bound, thesis 5.4),
``ite`` (Intelligent Trial and Error, Cully et al. 2015; needs the ``ite`` extra) and
``scoring`` (a fixed rhythm walked and scored).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.methods.adapt import AdaptParams, run_adapt, validate
    from hexagait.methods.adapt_detect import run_detect, run_told_late
    from hexagait.methods.miguel import MiguelParams, run_miguel
    from hexagait.methods.scoring import (
        reward_terms_json,
        rhythm_from_options,
        score_rhythm,
        score_rhythms,
        summary,
    )

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "AdaptParams": "hexagait.methods.adapt",
    "MiguelParams": "hexagait.methods.miguel",
    "reward_terms_json": "hexagait.methods.scoring",
    "rhythm_from_options": "hexagait.methods.scoring",
    "run_adapt": "hexagait.methods.adapt",
    "run_detect": "hexagait.methods.adapt_detect",
    "run_told_late": "hexagait.methods.adapt_detect",
    "run_miguel": "hexagait.methods.miguel",
    "score_rhythm": "hexagait.methods.scoring",
    "score_rhythms": "hexagait.methods.scoring",
    "summary": "hexagait.methods.scoring",
    "validate": "hexagait.methods.adapt",
}

__all__ = [
    "AdaptParams",
    "MiguelParams",
    "reward_terms_json",
    "rhythm_from_options",
    "run_adapt",
    "run_detect",
    "run_told_late",
    "run_miguel",
    "score_rhythm",
    "score_rhythms",
    "summary",
    "validate",
]

__getattr__ = lazy_names(__name__, _OWNERS)
