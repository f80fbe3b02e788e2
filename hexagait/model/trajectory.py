"""From a gait rhythm (fixed or changing over time) to per-iteration joint targets.

A :class:`Trajectory` is everything the controller side decided, iteration by iteration:
the MC phase, the swing starts and swing duration in force, the swing indicators, the
relative amplitudes and the joint targets. Rhythm-driven controllers (fixed rhythms and the
coordination-rule method) read no sensor, so their whole trajectory is computed before the
physics runs; the simulation then only plays it back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexagait.model.legs import N_LEGS
from hexagait.model.primitives import JointMapping, PrimitiveState, primitive_trajectory
from hexagait.model.rhythm import (
    DT,
    ITERATIONS_PER_MC,
    GaitRhythm,
    swing_from_phase,
    swing_indicators,
)


@dataclass
class Trajectory:
    """Per-iteration controller output, all arrays indexed by control iteration."""

    phi_mc: np.ndarray  # (n,) MC phase
    phases: np.ndarray  # (n, 6) swing starts in force
    swing: np.ndarray  # (n,) swing duration in force
    s_sw: np.ndarray  # (n, 6) swing indicators (amputated legs count as swinging)
    amputated: np.ndarray  # (n, 6) damage vector in force
    bc: np.ndarray  # (n, 6) BC relative amplitude
    cf: np.ndarray  # (n, 6) CF relative amplitude
    targets: np.ndarray  # (n, 18) joint targets before the servo speed limit

    @property
    def n(self) -> int:
        return len(self.phi_mc)


def mc_phases(n: int, start: int = 0) -> np.ndarray:
    """MC phase of iterations start..start+n-1; iteration k sits at phase (k mod 222) * DT."""
    return (np.arange(start, start + n) % ITERATIONS_PER_MC) * DT


def build(
    phi_mc: np.ndarray,
    phases: np.ndarray,
    swing: np.ndarray | float,
    s_sw: np.ndarray,
    amputated: np.ndarray,
    init: PrimitiveState,
    mapping: JointMapping,
) -> Trajectory:
    """Motion primitives and joint mapping over a rhythm sequence."""
    n = len(phi_mc)
    phases = np.array(np.broadcast_to(phases, (n, N_LEGS)))
    swing = np.array(np.broadcast_to(np.asarray(swing, dtype=float), (n,)))
    amputated = np.array(np.broadcast_to(amputated, (n, N_LEGS)))
    s_sw = s_sw | amputated
    bc, cf = primitive_trajectory(phi_mc, phases, swing, s_sw, init)
    targets = mapping.joint_targets(bc, cf, amputated)
    return Trajectory(phi_mc, phases, swing, s_sw, amputated, bc, cf, targets)


def fixed_rhythm(
    rhythm: GaitRhythm,
    n: int,
    amputated: np.ndarray,
    mapping: JointMapping,
) -> Trajectory:
    """Trajectory of a rhythm walked unchanged for ``n`` iterations from MC phase 0."""
    phi = mc_phases(n)
    phases = rhythm.array
    init = PrimitiveState.at_phase(phi[0] - DT, phases, rhythm.swing)
    s0 = swing_from_phase(phi[0] - DT, phases, rhythm.swing)
    s_sw = swing_indicators(phi, phases, rhythm.swing, s0)
    return build(phi, phases, rhythm.swing, s_sw, np.asarray(amputated, bool), init, mapping)
