"""Motion primitives (thesis 5.1) and the joint mapping (thesis eqs. 43-45).

Primitives produce relative amplitudes in [-1, 1] for the BC joint (-1 most posterior,
+1 most anterior) and the CF joint (-1 foot down, +1 highest lift). The FT joint is held.
The joint mapping turns relative amplitudes into joint angles of our URDF.

The shapes follow the text of thesis 5.1, correcting typesetting slips of eqs. 23-24
(docs/deviations.md):

* BC in swing: a half cosine from the value at lift-off to +1 at swing end;
  BC in stance: linear from +1 towards -1 over the stance duration P - dphi.
* CF in swing: the tanh^2 bump 1 - chi*tanh^2(x - chi'/2) with x scaled so the bump spans the
  swing exactly (-1 at lift-off, +1 at mid-swing, -1 at touch-down); CF in stance: -1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from hexagait.model.legs import N_LEGS, ROW, SIDE
from hexagait.model.posture import NONE, POSTURES, offsets_for
from hexagait.model.rhythm import DT, RBF_WINDOW, P, leg_phase
from hexagait.model.robot import Morphology

CHI = 2.08


def chi_prime(chi: float = CHI) -> float:
    """Width of the tanh^2 bump whose ends reach exactly -1 (eqs. 25-26)."""
    chi2 = 2.0 * (1.0 + 2.0 / chi) / (1.0 - 2.0 / chi)
    return math.log((chi2 + math.sqrt(chi2 * chi2 - 4.0)) / 2.0)


CHI_PRIME = chi_prime()


def swing_progress(
    phi_mc: float | np.ndarray, phases: np.ndarray, swing: float | np.ndarray
) -> np.ndarray:
    """Fraction of the swing done, in [0, 1].

    The swing indicator is switched by the neurons, which fire RBF_WINDOW before their
    centres, so a swing lasts from phi_i - w to phi_i + dphi - w. Progress is measured over
    that interval: the primitives then span exactly the swing the indicator reports.
    """
    lp = leg_phase(phi_mc + RBF_WINDOW, phases)
    lp = np.where(lp > 0.5 * (P + swing), lp - P, lp)
    return np.clip(lp / swing, 0.0, 1.0)


def cf_swing(x: np.ndarray, chi: float = CHI) -> np.ndarray:
    """CF relative amplitude over the swing, x in [0, 1]: -1, up to +1 at x = 0.5, back to -1."""
    cp = chi_prime(chi)
    return 1.0 - chi * np.tanh(x * cp - 0.5 * cp) ** 2


def bc_swing(x: np.ndarray, u_lift: np.ndarray) -> np.ndarray:
    """BC over the swing: half cosine from the lift-off value to +1."""
    return u_lift + (1.0 - u_lift) * 0.5 * (1.0 - np.cos(math.pi * x))


@dataclass
class PrimitiveState:
    """Per-leg primitive state carried between control iterations."""

    bc: np.ndarray  # current BC relative amplitude
    bc_lift: np.ndarray  # BC value at the last lift-off
    swinging: np.ndarray  # swing indicator of the previous iteration

    @classmethod
    def at_phase(cls, phi_mc: float, phases: np.ndarray, swing: float) -> PrimitiveState:
        """State of a leg that has been walking this rhythm for ever (closed form)."""
        lp = leg_phase(phi_mc + RBF_WINDOW, phases)
        swinging = lp < swing
        lift = -np.ones(N_LEGS)
        x = np.clip(lp / swing, 0.0, 1.0)
        bc = np.where(swinging, bc_swing(x, lift), 1.0 - 2.0 * (lp - swing) / (P - swing))
        return cls(bc=bc, bc_lift=lift, swinging=swinging.copy())


def primitive_step(
    state: PrimitiveState,
    phi_mc: float,
    phases: np.ndarray,
    swing: float,
    s_sw: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance the primitives by one control iteration; returns (bc, cf) relative amplitudes.

    ``s_sw`` is the swing indicator of this iteration. ``state`` is updated in place.
    """
    lifted = s_sw & ~state.swinging
    state.bc_lift = np.where(lifted, state.bc, state.bc_lift)
    x = swing_progress(phi_mc, phases, swing)
    stance_bc = np.maximum(state.bc - 2.0 * DT / (P - swing), -1.0)
    bc = np.where(s_sw, bc_swing(x, state.bc_lift), stance_bc)
    cf = np.where(s_sw, cf_swing(x), -1.0)
    state.bc = bc
    state.swinging = s_sw.copy()
    return bc, cf


def primitive_trajectory(
    phi_mc: np.ndarray,
    phases: np.ndarray,
    swing: np.ndarray,
    s_sw: np.ndarray,
    init: PrimitiveState,
) -> tuple[np.ndarray, np.ndarray]:
    """``primitive_step`` applied over a whole sequence of iterations, vectorised over time.

    ``phi_mc`` (n,), ``phases`` (n, 6) or (6,), ``swing`` (n,) or scalar, ``s_sw`` (n, 6).
    BC is the only recursive quantity; it is rebuilt run by run (one NumPy expression per
    swing or stance run of each leg), which gives the same numbers as the per-iteration update
    (to rounding; a test holds them equal) at a fraction of the cost.
    """
    n = len(phi_mc)
    phases = np.broadcast_to(phases, (n, N_LEGS))
    swing = np.broadcast_to(np.asarray(swing, dtype=float), (n,))
    x = swing_progress(phi_mc[:, None], phases, swing[:, None])
    cf = np.where(s_sw, cf_swing(x), -1.0)
    bc = np.empty((n, N_LEGS))
    rate = 2.0 * DT / (P - swing)
    for leg in range(N_LEGS):
        s = s_sw[:, leg]
        bounds = np.flatnonzero(s[1:] != s[:-1]) + 1
        starts = np.concatenate([[0], bounds])
        ends = np.concatenate([bounds, [n]])
        prev_bc, lift, prev_sw = init.bc[leg], init.bc_lift[leg], bool(init.swinging[leg])
        for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
            if s[a]:
                if not prev_sw:
                    lift = prev_bc
                bc[a:b, leg] = bc_swing(x[a:b, leg], lift)
            else:
                bc[a:b, leg] = np.maximum(prev_bc - np.cumsum(rate[a:b]), -1.0)
            prev_bc, prev_sw = bc[b - 1, leg], bool(s[a])
    return bc, cf


@dataclass(frozen=True)
class JointMapping:
    """Relative amplitudes -> joint angles of our URDF (eqs. 43-45).

    angle = rest + (max + min)/2 + (max - min)/2 * u, per joint; ``min``/``max`` are offsets
    from rest as in the thesis. BC angles are multiplied by each leg's forward sign so that +1
    is always forward (our URDF turns left legs backward for positive BC).
    """

    bc_rest_front: float = -0.25
    bc_rest_middle: float = 0.0
    bc_rest_hind: float = 0.25
    bc_min: float = -0.32
    bc_max: float = 0.32
    cf_rest: float = 0.0
    cf_min: float = -0.05
    cf_max: float = 0.35
    ft_rest: float = -1.37
    ft_min: float = -0.2
    ft_max: float = 0.3
    #: Pose of an amputated leg: BC at rest, femur raised high, tibia folded, clear of all.
    amputated_cf: float = 1.45
    amputated_ft: float = -1.0
    #: The remaining legs' posture after a loss (``model.posture``): ``none``, the thesis's
    #: mapping, or ``recentre``, their stance re-centred under the centre of mass.
    posture: str = NONE
    #: The robot the posture is solved for (``sim.episode.Setup`` binds its morphology; None:
    #: the nominal design). Not a setting: left out of ``as_dict``.
    design: Morphology | None = None

    def __post_init__(self) -> None:
        if self.posture not in POSTURES:
            raise ValueError(f"posture: must be one of {', '.join(POSTURES)}, got {self.posture!r}")

    def as_dict(self) -> dict:
        """The settings; ``posture`` only when it is not ``none`` (the thesis's mapping
        records what it always recorded)."""
        skip = ("design",) if self.posture != NONE else ("design", "posture")
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}

    @property
    def bc_rest(self) -> np.ndarray:
        return np.array([self.bc_rest_front, self.bc_rest_middle, self.bc_rest_hind])[ROW]

    @property
    def forward_sign(self) -> np.ndarray:
        """Joint-angle sign of a forward BC rotation: right legs +1, left legs -1."""
        return -SIDE.astype(float)

    def bc_angle(self, u: np.ndarray) -> np.ndarray:
        mid, half = 0.5 * (self.bc_max + self.bc_min), 0.5 * (self.bc_max - self.bc_min)
        return self.forward_sign * (self.bc_rest + mid + half * u)

    def cf_angle(self, u: np.ndarray) -> np.ndarray:
        mid, half = 0.5 * (self.cf_max + self.cf_min), 0.5 * (self.cf_max - self.cf_min)
        return self.cf_rest + mid + half * np.asarray(u)

    def ft_angle(self) -> float:
        return self.ft_rest + 0.5 * (self.ft_max + self.ft_min)

    def joint_ranges(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest target of each joint, shape (18,) each, in URDF joint order:
        the angles of relative amplitudes -1 and +1 (FT: rest + min and rest + max)."""
        ends = [self.bc_angle(np.full(N_LEGS, u)) for u in (-1.0, 1.0)]
        bc_lo, bc_hi = np.minimum(*ends), np.maximum(*ends)
        cf_lo = self.cf_angle(np.full(N_LEGS, -1.0))
        cf_hi = self.cf_angle(np.full(N_LEGS, 1.0))
        ft_lo = np.full(N_LEGS, self.ft_rest + self.ft_min)
        ft_hi = np.full(N_LEGS, self.ft_rest + self.ft_max)
        low = np.stack([bc_lo, cf_lo, ft_lo], axis=-1).reshape(3 * N_LEGS)
        high = np.stack([bc_hi, cf_hi, ft_hi], axis=-1).reshape(3 * N_LEGS)
        return low, high

    def joint_targets(self, bc: np.ndarray, cf: np.ndarray, amputated: np.ndarray) -> np.ndarray:
        """Joint angles, shape (..., 18) in URDF joint order (leg-major: bc, cf, ft)."""
        bc_q = self.bc_angle(bc)
        cf_q = self.cf_angle(cf)
        ft_q = np.full(np.shape(bc_q), self.ft_angle())
        amp = np.asarray(amputated, dtype=bool)
        if self.posture != NONE:
            design = self.design or Morphology()
            shape = np.broadcast_shapes(np.shape(bc_q), amp.shape)
            off = offsets_for(self.posture, np.broadcast_to(amp, shape), design, self)
            bc_q, cf_q, ft_q = bc_q + off[..., 0], cf_q + off[..., 1], ft_q + off[..., 2]
        bc_q = np.where(amp, self.forward_sign * self.bc_rest, bc_q)
        cf_q = np.where(amp, self.amputated_cf, cf_q)
        ft_q = np.where(amp, self.amputated_ft, ft_q)
        return np.stack([bc_q, cf_q, ft_q], axis=-1).reshape(*np.shape(bc_q)[:-1], 3 * N_LEGS)
