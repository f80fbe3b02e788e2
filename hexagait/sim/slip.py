"""How much the stance feet slide over the ground, measured and explained.

``slip_ratio`` is the sliding of the stance feet over the ground divided by the body's travel
during those stances: summed over every foot and every control iteration in which that foot
touched the ground at both ends, the path of its contact point over the path of the body
(both on the ground plane). A foot that holds its place while the body walks over it gives 0;
a foot that skates along with the body gives 1.

Part of the sliding is inherent to the controller. In joint space each leg's foot moves on an
arc around its BC axis, and during a stance every foot on the ground implies a motion of the
body; the arcs of different legs generally imply different motions, so no rigid motion of the
body keeps all of them in place. ``kinematic_slip_ratio`` measures that disagreement from the
commanded joint angles alone (no physics): per iteration it fits the planar body motion
(translation and yaw) that best keeps the stance feet in place, in the least-squares sense,
and counts what the fit cannot explain as sliding. What the simulation measures beyond it
comes from the contact model and the servos' compliance (docs/fidelity.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hexagait.model import N_LEGS, Morphology
from hexagait.sim.recording import Recording


@dataclass(frozen=True)
class Slip:
    """Summed stance sliding and body travel (metres) and their ratio."""

    sliding: float
    travel: float

    @property
    def ratio(self) -> float | None:
        return self.sliding / self.travel if self.travel > 0 else None


def _stance_pairs(contacts: np.ndarray, functional: np.ndarray) -> np.ndarray:
    """(n-1, 6) bool: the foot touched the ground after iterations k-1 and k."""
    on = np.asarray(contacts, bool) & np.asarray(functional, bool)
    return on[1:] & on[:-1]


def measured_slip(rec: Recording, functional: np.ndarray, start: int = 0) -> Slip:
    """Contact-point sliding of the stance feet against the body's travel, from ``start``."""
    if rec.contacts is None or rec.foot_contact_xy is None:
        raise ValueError("slip needs full sensing (foot contacts), not a lean recording")
    functional = np.broadcast_to(functional, rec.contacts.shape)[start:]
    both = _stance_pairs(rec.contacts[start:], functional)
    xy = rec.foot_contact_xy[start:]
    slide = np.linalg.norm(np.diff(xy, axis=0), axis=2)  # (n-1, 6)
    # body position row k + 1 is the state after iteration k
    body = rec.position[start + 1 :, :2]
    step = np.linalg.norm(np.diff(body, axis=0), axis=1)  # (n-1,)
    ok = both & np.isfinite(slide)
    return Slip(float(slide[ok].sum()), float((step[:, None] * ok).sum()))


def foot_positions(joint_angles: np.ndarray, morphology: Morphology) -> np.ndarray:
    """Ground-plane foot positions in the body frame, shape (n, 6, 2), from joint angles
    (n, 18) by forward kinematics of the model (the foot sphere's centre)."""
    q = np.asarray(joint_angles, dtype=float).reshape(-1, N_LEGS, 3)
    m = morphology
    reach = np.array([m.tibia_length(leg) - m.foot_radius for leg in range(N_LEGS)])
    radial = m.coxa + m.femur * np.cos(q[..., 1]) + reach * np.cos(q[..., 1] + q[..., 2])
    pivots = np.array([m.pivot(leg) for leg in range(N_LEGS)])  # (6, 3): x, y, yaw
    angle = pivots[:, 2] + q[..., 0]
    return np.stack(
        [pivots[:, 0] + radial * np.cos(angle), pivots[:, 1] + radial * np.sin(angle)], axis=-1
    )


def kinematic_slip(
    targets: np.ndarray,
    contacts: np.ndarray,
    functional: np.ndarray,
    morphology: Morphology,
    start: int = 0,
) -> Slip:
    """Sliding that no rigid planar body motion can avoid, from the commanded joint angles.

    For each iteration, the stance feet's body-frame displacements d_i are fitted by a body
    motion (dx, dy, dyaw) with d_i = -(dx, dy) - dyaw * z x p_i in the least-squares sense; the
    residuals are the inherent sliding, the fitted translation the body's travel.
    """
    contacts = np.asarray(contacts, bool)
    feet = foot_positions(np.asarray(targets)[start : len(contacts)], morphology)
    functional = np.broadcast_to(functional, contacts.shape)[start:]
    both = _stance_pairs(contacts[start:], functional)
    disp = np.diff(feet, axis=0)  # (n-1, 6, 2)
    mid = 0.5 * (feet[1:] + feet[:-1])
    sliding = travel = 0.0
    for k in np.flatnonzero(both.sum(axis=1) >= 2):
        legs = np.flatnonzero(both[k])
        p, d = mid[k, legs], disp[k, legs]
        a = np.zeros((2 * len(legs), 3))
        a[0::2, 0] = -1.0
        a[1::2, 1] = -1.0
        a[0::2, 2] = p[:, 1]
        a[1::2, 2] = -p[:, 0]
        b = d.reshape(-1)
        x, *_ = np.linalg.lstsq(a, b, rcond=None)
        residual = (b - a @ x).reshape(-1, 2)
        sliding += float(np.linalg.norm(residual, axis=1).sum())
        travel += float(math.hypot(x[0], x[1]) * len(legs))
    return Slip(sliding, travel)


def stance(rec: Recording, swinging: np.ndarray) -> np.ndarray:
    """Feet in stance: on the ground while their controller holds them in stance (the
    touch-down and lift-off scuffs of a swing are not stance)."""
    if rec.contacts is None:
        raise ValueError("slip needs full sensing (foot contacts), not a lean recording")
    return rec.contacts & ~np.asarray(swinging, bool)[: rec.n]


def slip_ratios(
    rec: Recording,
    swinging: np.ndarray,
    amputated: np.ndarray,
    morphology: Morphology,
    start: int,
) -> dict[str, float | None]:
    """``slip_ratio`` (measured) and ``slip_ratio_kinematic`` (inherent to the commanded
    joint angles) of the stance feet from iteration ``start`` on; None when nothing moved or
    the recording is lean."""
    if rec.contacts is None or rec.foot_contact_xy is None or rec.n < 2:
        return {"slip_ratio": None, "slip_ratio_kinematic": None}
    feet = stance(rec, swinging)
    functional = ~np.asarray(amputated, bool)[: rec.n]
    measured = measured_slip(_with_contacts(rec, feet), functional, start)
    inherent = kinematic_slip(rec.targets, feet, functional, morphology, start)
    return {"slip_ratio": measured.ratio, "slip_ratio_kinematic": inherent.ratio}


def _with_contacts(rec: Recording, contacts: np.ndarray) -> Recording:
    return replace(rec, contacts=contacts)
