"""Gymnasium environments of the damaged hexapod (the optional extra ``[gym]``).

Importing this package registers ``hexagait/Hexapod-v0`` (joint-level control, one control
iteration per step: ``hexagait.gym.hexapod``) and ``hexagait/HexapodRhythm-v0`` (one 5-MC
trial of a gait rhythm per step: ``hexagait.gym.rhythm``). Both drive the project's own
simulation and reward; damage comes through ``reset(options={"damage": [...]})``.
The benchmark protocol of docs/benchmark.md runs over them: ``hexagait.benchmark``.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError:  # pragma: no cover - the extra is missing
    raise ImportError("hexagait.gym needs the gym extra: pip install 'hexagait[gym]'") from None

from hexagait.gym.base import HexapodBase, make_setup, parse_damage
from hexagait.gym.hexapod import HexapodEnv
from hexagait.gym.rhythm import HexapodRhythmEnv

HEXAPOD_ID = "hexagait/Hexapod-v0"
RHYTHM_ID = "hexagait/HexapodRhythm-v0"

if HEXAPOD_ID not in gymnasium.registry:
    gymnasium.register(HEXAPOD_ID, entry_point="hexagait.gym.hexapod:HexapodEnv")
if RHYTHM_ID not in gymnasium.registry:
    gymnasium.register(RHYTHM_ID, entry_point="hexagait.gym.rhythm:HexapodRhythmEnv")

__all__ = [
    "HEXAPOD_ID",
    "RHYTHM_ID",
    "HexapodBase",
    "HexapodEnv",
    "HexapodRhythmEnv",
    "make_setup",
    "parse_damage",
]
