"""Damage that strikes a robot whose controller is told nothing.

A lost leg is, in this project, a leg lifted clear and never commanded again
(``model.damage``); when the controller is told, its own trajectory lifts it. Untold, the
body does it: from the strike on, the lost leg's servos take the amputation pose whatever
the controller commands, and the controller's swing indicators and swing starts go on as
before. Joint damage (weak, slow, locked, free) strikes in the simulation at the instant
(``episode.play``); a shortened leg is another robot, from the start.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hexagait.model import ITERATIONS_PER_MC, N_LEGS, Damage, GaitRhythm, Trajectory, fixed_rhythm
from hexagait.sim import RunResult, Setup, damaged_setup, play, score


def joint_damage(damage: Damage | None) -> Damage | None:
    """What of ``damage`` the simulation applies (everything but lost legs)."""
    if damage is None:
        return None
    rest = tuple(i for i in damage.injuries if i.kind != "lost")
    return Damage(rest) if rest else None


def strike(trajectory: Trajectory, damage: Damage | None, at: int, setup: Setup) -> Trajectory:
    """``trajectory`` as the body plays it: ``damage``'s lost legs in the amputation pose
    from iteration ``at`` on (the controller's swing indicators and rhythm unchanged)."""
    if damage is None or not damage.lost:
        return trajectory
    lifted = np.zeros((trajectory.n, N_LEGS), bool)
    lifted[at:, list(damage.lost)] = True
    pose = setup.mapping.joint_targets(trajectory.bc, trajectory.cf, lifted | trajectory.amputated)
    targets = trajectory.targets.copy()
    targets[at:] = np.where(np.repeat(lifted[at:], 3, axis=1), pose[at:], targets[at:])
    return replace(trajectory, targets=targets)


def play_untold(trajectory: Trajectory, setup: Setup, damage: Damage | None, at: int) -> RunResult:
    """The controller's ``trajectory`` played on a robot that ``damage`` strikes before
    iteration ``at`` (a shortened leg from the start), scored; fully sensed."""
    robot = damaged_setup(setup, damage)
    body = strike(trajectory, damage, at, setup)
    joints = joint_damage(damage)
    recording = play(body, robot, True, joints, at if joints is not None else 0)
    return score(trajectory, recording, robot)


def untold_walk(
    rhythm: GaitRhythm, damage: Damage | None, at: int, cycles: int, setup: Setup | None = None
) -> RunResult:
    """``rhythm`` walked unchanged for ``cycles`` MCs; ``damage`` strikes at ``at``."""
    setup = setup or Setup()
    tr = fixed_rhythm(rhythm, cycles * ITERATIONS_PER_MC, np.zeros(N_LEGS, bool), setup.mapping)
    return play_untold(tr, setup, damage, at)
