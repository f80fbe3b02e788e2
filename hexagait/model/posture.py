"""A posture for lost legs: the remaining legs' stance re-centred under the centre of mass.

The joint mapping (``model.primitives.JointMapping``) puts every leg's stance where the intact
six-legged robot wants it: the feet's centroid sits under the centre of mass (COM), by the
robot's symmetry. Lose legs and the remaining feet keep those places, so their centroid moves
away from the COM, toward the legs that are left: losing both front legs leaves the COM on the
line of the middle feet at mid-stance (support margin 1.4 mm, ``docs/damage.md``), and the
robot pitches onto its nose whenever the middle feet sweep behind it.

Posture ``recentre`` translates every remaining leg's stance foot by one horizontal vector,
the COM minus the remaining feet's centroid (the intact robot's relation restored), solved
leg by leg with the joints it has:

* the foot's new direction from the BC pivot is a shift of the BC angle (the whole sweep,
  swing and stance, turned by it: the sweep keeps its width);
* its new distance from the pivot is reached with CF and FT (two-link inverse kinematics in
  the leg's vertical plane, at the intact stance height), an offset added to every CF and FT
  target of the leg (its swing lift unchanged);
* within the limits ``MAX_BC_SHIFT`` (a sweep may turn by at most its own width, so it still
  overlaps where it was and stays clear of its neighbours' sweeps, checked in the tests) and
  ``MIN_KNEE`` (the knee stays bent, away from the stretched leg's singularity); a foot
  beyond them stops at them.

The COM counts the body and each link at its centre (as the URDF places their masses), the
lost legs raised in their amputated pose; it moves with the posture, so the translation is
solved again from the new COM a few times (``ITERATIONS``), a fixed point to well under a
millimetre where no limit binds (with both front or both hind legs lost the BC limit leaves
the centroid 7 mm from the COM). The intact robot and a single loss keep their posture
exactly (``MIN_LOST``: the five feet left by one loss already hold the COM, and re-centring
them cost the rules half their r_GP, docs/damage.md); so the posture is the four-legged
robot's, after two losses.

Pure functions of the lost legs, the ``Morphology`` and the joint mapping's angles; the
mapping applies the result (``JointMapping.posture``, docs/deviations.md).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hexagait.model.legs import N_LEGS
from hexagait.model.robot import Morphology

NONE = "none"
RECENTRE = "recentre"
#: Every posture the joint mapping knows; ``none`` is the thesis's mapping, unchanged.
POSTURES = (NONE, RECENTRE)
#: Largest turn of a leg's BC sweep (rad): its own width, 2 x 0.32 rad of the thesis's mapping.
MAX_BC_SHIFT = 0.64
#: The knee (FT) stays bent by at least this (rad) below the stretched leg.
MIN_KNEE = 0.2
#: Rounds of the fixed point COM -> translation -> COM.
ITERATIONS = 6
#: The posture acts from this many lost legs: with one lost, the five remaining feet hold the
#: COM by 102 mm at mid-stance and the rules walk 0.66-0.79 of the intact tripod's distance;
#: re-centred, their r_GP fell by half on a front or middle loss (docs/damage.md).
MIN_LOST = 2


class Mapping(Hashable, Protocol):
    """What the posture reads of ``JointMapping`` (which imports this module)."""

    def bc_angle(self, u: np.ndarray) -> np.ndarray: ...

    def cf_angle(self, u: np.ndarray) -> np.ndarray: ...

    def ft_angle(self) -> float: ...

    @property
    def amputated_cf(self) -> float: ...

    @property
    def amputated_ft(self) -> float: ...

    @property
    def bc_rest(self) -> np.ndarray: ...

    @property
    def forward_sign(self) -> np.ndarray: ...


@dataclass(frozen=True)
class Posture:
    """Per-leg offsets (rad) added to the mapping's joint targets; zero for a lost leg."""

    lost: tuple[int, ...]
    bc: tuple[float, ...] = (0.0,) * N_LEGS
    cf: tuple[float, ...] = (0.0,) * N_LEGS
    ft: tuple[float, ...] = (0.0,) * N_LEGS

    @property
    def is_identity(self) -> bool:
        return not any(self.bc) and not any(self.cf) and not any(self.ft)

    def offsets(self) -> np.ndarray:
        """(6, 3): each leg's (bc, cf, ft) offsets."""
        return np.array([self.bc, self.cf, self.ft], dtype=float).T


def foot(femur: float, tibia: float, cf: np.ndarray | float, ft: np.ndarray | float) -> np.ndarray:
    """Foot tip (r outward, z up) in the leg's vertical plane, from the CF joint: (..., 2)."""
    a = np.asarray(cf, dtype=float)
    b = a + np.asarray(ft, dtype=float)
    return np.stack(
        [femur * np.cos(a) + tibia * np.cos(b), femur * np.sin(a) + tibia * np.sin(b)], -1
    )


def two_link(femur: float, tibia: float, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cf, ft) that put the foot at ``target`` (..., 2) with the knee above the line from CF
    to foot, as the intact leg's is (ft < 0); a target out of reach gets the stretched leg
    pointed at it."""
    r, z = target[..., 0], target[..., 1]
    cos_ft = (r * r + z * z - femur * femur - tibia * tibia) / (2.0 * femur * tibia)
    ft = -np.arccos(np.clip(cos_ft, -1.0, 1.0))
    cf = np.arctan2(z, r) - np.arctan2(tibia * np.sin(ft), femur + tibia * np.cos(ft))
    return cf, ft


def leg_angles(
    lost: tuple[int, ...], mapping: Mapping, posture: Posture | None = None, u: float = 0.0
) -> np.ndarray:
    """(6, 3) joint angles (bc as a body-frame turn, cf, ft) of each leg at BC amplitude ``u``
    of its stance (CF at -1), a lost leg in its amputated pose; with ``posture``'s offsets."""
    bc = mapping.bc_angle(np.full(N_LEGS, u))
    cf = mapping.cf_angle(np.full(N_LEGS, -1.0))
    ft = np.full(N_LEGS, mapping.ft_angle())
    q = np.stack([bc, cf, ft], axis=-1)
    if posture is not None:
        q = q + posture.offsets()
    for leg in lost:
        q[leg] = (mapping.forward_sign[leg] * mapping.bc_rest[leg], mapping.amputated_cf,
                  mapping.amputated_ft)  # fmt: skip
    return q


def feet(morphology: Morphology, q: np.ndarray) -> np.ndarray:
    """(6, 3) foot tips (x, y, z) in the body frame (z from the BC pivot's plane)."""
    out = np.empty((N_LEGS, 3))
    for leg in range(N_LEGS):
        x, y, yaw = morphology.pivot(leg)
        r, z = foot(morphology.femur, morphology.tibia_length(leg), q[leg, 1], q[leg, 2])
        heading = yaw + q[leg, 0]
        reach = morphology.coxa + r
        out[leg] = (x + reach * math.cos(heading), y + reach * math.sin(heading), z)
    return out


def centre_of_mass(morphology: Morphology, q: np.ndarray) -> np.ndarray:
    """(x, y) of the robot's COM in the body frame: the body at its centre, each link at its
    centre (the URDF's inertials), legs at the angles ``q`` (6, 3)."""
    total = morphology.body_mass
    moment = np.zeros(2)
    for leg in range(N_LEGS):
        x, y, yaw = morphology.pivot(leg)
        heading = yaw + q[leg, 0]
        direction = np.array([math.cos(heading), math.sin(heading)])
        cf, ft = q[leg, 1], q[leg, 2]
        tibia = morphology.tibia_length(leg)
        knee = morphology.femur * math.cos(cf)
        links = (
            (morphology.coxa_mass, 0.5 * morphology.coxa),
            (morphology.femur_mass, morphology.coxa + 0.5 * knee),
            (
                morphology.tibia_mass_of(leg),
                morphology.coxa + knee + 0.5 * tibia * math.cos(cf + ft),
            ),
        )
        for mass, reach in links:
            moment += mass * (np.array([x, y]) + reach * direction)
            total += mass
    return moment / total


def hull(points: np.ndarray) -> np.ndarray:
    """The convex hull of 2-D ``points`` (n, 2), counter-clockwise (Andrew's monotone chain)."""
    pts = sorted({(float(p[0]), float(p[1])) for p in points})
    if len(pts) < 3:
        return np.array(pts)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def support_margin(points: np.ndarray, com: np.ndarray) -> float:
    """Signed distance (m) of ``com`` from the edges of the support polygon of ``points``
    (n, 2): its distance to the boundary when inside, negative when outside (the smallest
    signed distance to an edge's line); -inf for fewer than three points."""
    h = hull(points)
    if len(h) < 3:
        return -math.inf
    margins = []
    for a, b in zip(h, np.roll(h, -1, axis=0), strict=True):
        edge = b - a
        normal = np.array([-edge[1], edge[0]]) / float(np.hypot(*edge))  # inward (CCW)
        margins.append(float(normal @ (com - a)))
    return min(margins)


@dataclass(frozen=True)
class Support:
    """The support polygon of the remaining feet at mid-stance and the COM (metres)."""

    com: tuple[float, float]
    centroid: tuple[float, float]
    margin: float  # all remaining feet in stance
    lift_margins: tuple[float, ...]  # each remaining leg lifted in turn, the others in stance


def support(lost: tuple[int, ...], morphology: Morphology, mapping: Mapping,
            posture: Posture | None = None) -> Support:  # fmt: skip
    """The remaining feet's support at mid-stance (BC amplitude 0) under ``posture``."""
    q = leg_angles(lost, mapping, posture)
    f = feet(morphology, q)[:, :2]
    com = centre_of_mass(morphology, q)
    left = [leg for leg in range(N_LEGS) if leg not in lost]
    lifts = tuple(support_margin(f[[j for j in left if j != k]], com) for k in left)
    centroid = f[left].mean(axis=0)
    return Support(
        (float(com[0]), float(com[1])),
        (float(centroid[0]), float(centroid[1])),
        support_margin(f[left], com),
        lifts,
    )


def stance_loads(
    lost: tuple[int, ...],
    morphology: Morphology,
    mapping: Mapping,
    posture: Posture | None = None,
    lifted: tuple[int, ...] = (),
    gravity: float = 9.81,
) -> tuple[np.ndarray, np.ndarray]:
    """The static vertical load (N) on each foot and the CF torque (N m) it asks of its servo
    (load x the foot's horizontal distance from the CF axis), each (6,), at mid-stance with
    the remaining legs but ``lifted`` on the ground: the forces and moments about the COM
    balanced, the least-squares (minimum-norm) share among four or more feet. A negative
    load is a foot that would have to pull: the robot tips about the others."""
    q = leg_angles(lost, mapping, posture)
    f = feet(morphology, q)
    com = centre_of_mass(morphology, q)
    ground = [leg for leg in range(N_LEGS) if leg not in lost and leg not in lifted]
    a = np.vstack([np.ones(len(ground)), f[ground, 0] - com[0], f[ground, 1] - com[1]])
    weight = morphology.total_mass * gravity
    share = np.linalg.pinv(a) @ np.array([weight, 0.0, 0.0])
    loads = np.zeros(N_LEGS)
    loads[ground] = share
    lever = np.array(
        [
            float(foot(morphology.femur, morphology.tibia_length(leg), q[leg, 1], q[leg, 2])[0])
            for leg in range(N_LEGS)
        ]
    )
    return loads, loads * lever


@functools.cache
def recentre(lost: tuple[int, ...], morphology: Morphology, mapping: Mapping) -> Posture:
    """**The** posture ``recentre`` for the ``lost`` legs: the offsets that move every
    remaining stance foot by the COM minus the remaining feet's centroid (module docstring);
    fewer than ``MIN_LOST`` lost (the intact robot, a single loss), nothing moved."""
    lost = tuple(sorted(set(lost)))
    if len(lost) < MIN_LOST:
        return Posture(lost)
    left = [leg for leg in range(N_LEGS) if leg not in lost]
    base = leg_angles(lost, mapping)
    home = feet(morphology, base)
    shift = np.zeros(2)
    posture = Posture(lost)
    for _ in range(ITERATIONS):
        q = leg_angles(lost, mapping, posture)
        f = feet(morphology, q)
        shift = shift + centre_of_mass(morphology, q) - f[left, :2].mean(axis=0)
        offsets = np.zeros((N_LEGS, 3))
        for leg in left:
            offsets[leg] = _reach(leg, home[leg], shift, base[leg], morphology)
        posture = Posture(lost, *(tuple(float(v) for v in offsets[:, k]) for k in range(3)))
    return posture


def _reach(
    leg: int, home: np.ndarray, shift: np.ndarray, q: np.ndarray, morphology: Morphology
) -> np.ndarray:
    """(bc, cf, ft) offsets that bring ``leg``'s foot from ``home`` (x, y, z) toward
    ``home + shift`` at the same height, within ``MAX_BC_SHIFT`` and ``MIN_KNEE``."""
    x, y, yaw = morphology.pivot(leg)
    target = home[:2] + shift
    heading = math.atan2(target[1] - y, target[0] - x)
    now = yaw + q[0]
    turn = (heading - now + math.pi) % (2 * math.pi) - math.pi
    turn = max(-MAX_BC_SHIFT, min(MAX_BC_SHIFT, turn))
    femur, tibia = morphology.femur, morphology.tibia_length(leg)
    longest = float(np.hypot(*foot(femur, tibia, 0.0, -MIN_KNEE)))
    height = float(home[2])
    radial = float(np.hypot(target[0] - x, target[1] - y)) - morphology.coxa
    limit = math.sqrt(max(0.0, longest**2 - height**2))  # the knee's bound at this height
    radial = min(radial, limit)
    cf, ft = two_link(femur, tibia, np.array([radial, height]))
    return np.array([turn, float(cf) - q[1], float(ft) - q[2]])


def posture_of(
    name: str, lost: tuple[int, ...], morphology: Morphology, mapping: Mapping
) -> Posture:
    """The posture ``name`` (one of ``POSTURES``) for the ``lost`` legs."""
    if name == NONE:
        return Posture(tuple(sorted(set(lost))))
    if name == RECENTRE:
        return recentre(tuple(sorted(set(lost))), morphology, mapping)
    raise ValueError(f"posture: must be one of {', '.join(POSTURES)}, got {name!r}")


def offsets_for(
    name: str, amputated: np.ndarray, morphology: Morphology, mapping: Mapping
) -> np.ndarray:
    """(..., 6, 3) offsets of posture ``name`` for each row of the damage vectors
    ``amputated`` (..., 6): rows alike share one solve."""
    amp = np.asarray(amputated, dtype=bool)
    flat = amp.reshape(-1, N_LEGS)
    rows, inverse = np.unique(flat, axis=0, return_inverse=True)
    table = np.stack(
        [
            posture_of(
                name, tuple(int(j) for j in np.flatnonzero(r)), morphology, mapping
            ).offsets()
            for r in rows
        ]
    )
    return table[np.asarray(inverse).reshape(-1)].reshape(*amp.shape, 3)
