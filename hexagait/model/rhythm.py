"""Gait rhythm: the CPG phase, radial-basis neurons, swing indicators and the reference gaits.

A gait rhythm is six swing starts phi_i in [0, P) and one swing duration dphi shared by all
legs (thesis ch. 3). Time inside the controller is CPG time with omega = 1, so one motion
cycle (MC) lasts P = 2*pi time units and is split into ``ITERATIONS_PER_MC`` control
iterations of DT = P / 222.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hexagait.model.legs import N_LEGS, reference_leg

P = 2.0 * math.pi
ITERATIONS_PER_MC = 222
DT = P / ITERATIONS_PER_MC

#: RBF neuron sensitivity (eq. 10) and activation threshold gamma.
RBF_ALPHA = 12.0
RBF_GAMMA = 0.5

#: Half-width of the phase window in which a neuron's activation exceeds gamma: the start
#: and end neurons switch the swing indicator this much before their centres.
RBF_WINDOW = 2.0 * math.asin(math.log(1.0 / RBF_GAMMA) / (2.0 * RBF_ALPHA))

SWING_MIN = P / 6
SWING_MAX = P / 2


def wrap(phi: np.ndarray | float) -> np.ndarray | float:
    """phi mod P, in [0, P)."""
    return np.mod(phi, P)


def ominus(a, b):
    """Shortest signed phase difference a - b, in (-P/2, P/2] (eq. 19).

    Eq. 19 keeps an exact half-cycle difference as it comes, so its sign would depend on where
    the cycle is cut (0 - pi vs. pi - 0). Mapping it to +P/2 always keeps the dynamics the same
    under a shift of every phase, which mirrored amputations rely on (docs/deviations.md).
    """
    d = np.subtract(a, b)
    return d - P * np.ceil(d / P - 0.5)


def leg_phase(phi_mc, phases):
    """phi_i^LMC = (phi_MC - phi_i) mod P (eq. 4)."""
    return np.mod(np.subtract(phi_mc, phases), P)


def rbf_activations(phi_mc: float, phases: np.ndarray, swing: float) -> np.ndarray:
    """Activations of the start, middle and end neurons of every leg (eqs. 7-10).

    Returns an array of shape (3, 6): rows are s^s, s^m, s^e. The distance between two points
    on the unit circle is the chord 2|sin(d/2)|, which avoids building the centre vectors.
    """
    offsets = np.array([0.0, 0.5, 1.0])[:, None] * swing
    d = phi_mc - (np.asarray(phases)[None, :] + offsets)
    return np.exp(-RBF_ALPHA * 2.0 * np.abs(np.sin(0.5 * d)))


def update_swing_indicator(s_sw: np.ndarray, act: np.ndarray) -> np.ndarray:
    """Latch: the start neuron switches a leg into swing, the end neuron back to stance."""
    on = act[0] > RBF_GAMMA
    off = act[2] > RBF_GAMMA
    return (s_sw | on) & ~off


def swing_indicators(
    phi_mc: np.ndarray, phases: np.ndarray, swing: np.ndarray | float, s0: np.ndarray
) -> np.ndarray:
    """``update_swing_indicator`` applied over a sequence of iterations, vectorised over time.

    ``phases`` is (n, 6) or (6,), ``swing`` (n,) or scalar, ``s0`` the latch before the first
    iteration. A leg swings at iteration k when its most recent start-neuron event is newer than
    its most recent end-neuron event (an end event wins a tie, as in the per-step latch).
    """
    n = len(phi_mc)
    phases = np.broadcast_to(phases, (n, N_LEGS))
    swing = np.broadcast_to(np.asarray(swing, dtype=float), (n,))
    d = phi_mc[:, None] - phases
    chord = 2.0 * RBF_ALPHA
    on = np.exp(-chord * np.abs(np.sin(0.5 * d))) > RBF_GAMMA
    off = np.exp(-chord * np.abs(np.sin(0.5 * (d - swing[:, None])))) > RBF_GAMMA
    k = np.arange(n)[:, None]
    last_on = np.maximum.accumulate(np.where(on, k, -1), axis=0)
    last_off = np.maximum.accumulate(np.where(off, k, -1), axis=0)
    no_event = (last_on < 0) & (last_off < 0)
    return np.where(no_event, s0, last_on > last_off)


def swing_from_phase(phi_mc: float, phases: np.ndarray, swing: float) -> np.ndarray:
    """What the latch reports for a rhythm walked unchanged.

    A leg swings on [phi_i - w, phi_i + dphi - w), w = RBF_WINDOW.
    """
    return leg_phase(phi_mc + RBF_WINDOW, phases) < swing


def aligned(phases: np.ndarray, amputated=()) -> np.ndarray:
    """Swing starts shifted so that the reference leg starts at 0 (comparable across methods):
    ``phases`` (..., 6), the last axis the legs (one rhythm, or one per row)."""
    phases = np.asarray(phases, dtype=float)
    return np.mod(phases - phases[..., reference_leg(amputated), None], P)


@dataclass(frozen=True)
class GaitRhythm:
    """Six swing starts (radians, swing-start phase within the MC) and one swing duration."""

    phases: tuple[float, ...]
    swing: float
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        if len(self.phases) != N_LEGS:
            raise ValueError(f"a rhythm needs {N_LEGS} swing starts, got {len(self.phases)}")
        if not all(math.isfinite(p) for p in self.phases):
            raise ValueError("swing starts must be finite numbers")
        if not (SWING_MIN - 1e-9 <= self.swing <= SWING_MAX + 1e-9):
            raise ValueError(
                f"swing duration {self.swing:.4g} is outside [P/6, P/2] = "
                f"[{SWING_MIN:.4f}, {SWING_MAX:.4f}]"
            )
        object.__setattr__(self, "phases", tuple(float(p % P) for p in self.phases))

    @property
    def array(self) -> np.ndarray:
        return np.array(self.phases)

    def mirrored(self) -> GaitRhythm:
        from hexagait.model.legs import mirror_phases

        return GaitRhythm(tuple(mirror_phases(self.array)), self.swing, f"{self.name}-mirrored")


def _rhythm(order: dict[int, float], swing: float, name: str) -> GaitRhythm:
    return GaitRhythm(tuple(order[i] for i in range(N_LEGS)), swing, name)


TRIPOD = _rhythm({3: 0, 1: 0, 4: 0, 2: math.pi, 0: math.pi, 5: math.pi}, math.pi, "tripod")
RIPPLE = _rhythm({3: 0, 4: 0, 5: P / 3, 0: P / 3, 1: 2 * P / 3, 2: 2 * P / 3}, P / 3, "ripple")
WAVE = _rhythm({leg: k * P / 6 for k, leg in enumerate((3, 5, 1, 2, 4, 0))}, P / 6, "wave")
REFERENCE_GAITS = {"tripod": TRIPOD, "ripple": RIPPLE, "wave": WAVE}
