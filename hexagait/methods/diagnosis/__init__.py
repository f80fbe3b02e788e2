"""Damage diagnosis from proprioception (docs/diagnosis.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.methods.diagnosis.episodes import untold_walk
    from hexagait.methods.diagnosis.observation import observations
    from hexagait.methods.diagnosis.offline import Diagnoser, diagnose, diagnose_log

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "Diagnoser": "hexagait.methods.diagnosis.offline",
    "diagnose": "hexagait.methods.diagnosis.offline",
    "diagnose_log": "hexagait.methods.diagnosis.offline",
    "observations": "hexagait.methods.diagnosis.observation",
    "untold_walk": "hexagait.methods.diagnosis.episodes",
}

__all__ = [
    "Diagnoser",
    "diagnose",
    "diagnose_log",
    "observations",
    "untold_walk",
]

__getattr__ = lazy_names(__name__, _OWNERS)
