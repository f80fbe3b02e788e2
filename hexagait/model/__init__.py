"""The robot and its gaits, with no physics: legs, damage, the robot model, rhythms, rules."""

from hexagait.model.damage import Damage, parse_ladder
from hexagait.model.legs import LEG_NAMES, N_LEGS, free_legs, parse_legs, reference_leg
from hexagait.model.rhythm import REFERENCE_GAITS, RIPPLE, TRIPOD, WAVE, GaitRhythm
from hexagait.model.robot import Morphology, Servo
from hexagait.model.rules import check_walkable, relations
from hexagait.model.scenario import Scenario
from hexagait.model.trajectory import Trajectory

__all__ = [
    "LEG_NAMES",
    "N_LEGS",
    "REFERENCE_GAITS",
    "RIPPLE",
    "TRIPOD",
    "WAVE",
    "Damage",
    "GaitRhythm",
    "Morphology",
    "Scenario",
    "Servo",
    "Trajectory",
    "check_walkable",
    "free_legs",
    "parse_ladder",
    "parse_legs",
    "reference_leg",
    "relations",
]
