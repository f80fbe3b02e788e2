"""Limping: how the coordination-rule method walks on a damaged leg it is told of.

The third policy, ``limp`` (after keep and drop, ``model.damage.POLICIES``), is told the damage
(kind, leg, severity), as drop is told the lost leg, and fits the leg's motion and the rhythm
to what the leg can still do (docs/damage.md, "Limping"):

* **posture**: the damaged leg's foot follows the intact leg's foot path in the leg's
  vertical plane with the joints it still has: a shortened tibia with CF and FT (two-link
  inverse kinematics), a CF joint locked at an angle with FT alone, an FT joint locked with CF
  alone. A foot point out of reach gets the foot as near to it as the leg allows;
* **capability** c in [0, 1]: the share of its intact support the leg still gives: the torque
  (weak) or speed (slow) fraction F, times how much of the stance plane its foot still
  reaches (a foot that stays more than its own radius above it carries nothing); an
  unpowered CF or FT joint gives none;
* **given up or walked on**: in the tripod the leg carries a share s of its tripod's load
  (statics of the three feet about the body's centre: a middle leg half, a front or hind leg
  a quarter). The load the leg fails to carry, (1 - c) s, falls on its two partners; when it
  exceeds ``GIVE_UP`` of the robot's weight the leg is given up and the rhythm adapts as for a
  loss, as under drop; otherwise the rhythm stays keep's and the leg walks on with its posture.

Pure functions of the damage and the robot's design (``Morphology``, ``JointMapping``).
Whether a leg is given up is decided on the nominal design (``Morphology()``,
``JointMapping()``), so that a damage point's scenario (``Scenario.damaged``) names the same
legs in every study; the posture is solved on the robot that walks.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hexagait.model.damage import POLICIES, Damage, Injury
from hexagait.model.legs import N_LEGS
from hexagait.model.posture import foot, two_link
from hexagait.model.primitives import JointMapping
from hexagait.model.rhythm import TRIPOD
from hexagait.model.robot import Morphology

LIMP = "limp"
#: Every policy of the rule method: keep and drop (which every method knows) and limp.
RULE_POLICIES = (*POLICIES, LIMP)
#: A leg is given up when the load it fails to carry exceeds this fraction of the robot's
#: weight (docs/deviations.md: placed between the measured keep/drop crossings).
GIVE_UP = 0.3


@dataclass(frozen=True)
class LegLimp:
    """What limp does with one damaged leg."""

    leg: int
    capability: float  # c in [0, 1]
    share: float  # s: its share of its tripod's load
    tibia: float  # its tibia's length (m), for which the posture is solved
    locked_cf: float | None = None  # the CF angle it is held at, if locked
    locked_ft: float | None = None  # the FT angle it is held at, if locked
    posture: bool = False  # its CF/FT targets are re-solved (``posture_targets``)

    @property
    def given_up(self) -> bool:
        """Coordinated and lifted as a lost leg: its partners cannot take what it fails to carry."""
        return (1.0 - self.capability) * self.share > GIVE_UP


def ft_only(femur: float, cf: float, target: np.ndarray) -> np.ndarray:
    """The FT angle that points the tibia of a leg held at CF angle ``cf`` at ``target``."""
    er, ez = femur * math.cos(cf), femur * math.sin(cf)
    return np.arctan2(target[..., 1] - ez, target[..., 0] - er) - cf


def cf_only(femur: float, tibia: float, ft: float, target: np.ndarray) -> np.ndarray:
    """The CF angle that points the foot of a leg held at FT angle ``ft`` at ``target``."""
    return np.arctan2(target[..., 1], target[..., 0]) - math.atan2(
        tibia * math.sin(ft), femur + tibia * math.cos(ft)
    )


def solve_posture(
    femur: float,
    tibia: float,
    path: np.ndarray,
    locked_cf: float | None = None,
    locked_ft: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(cf, ft) joint angles that bring a leg's foot to the points ``path`` (..., 2)."""
    if locked_cf is not None:
        return np.full(path.shape[:-1], locked_cf), ft_only(femur, locked_cf, path)
    if locked_ft is not None:
        return cf_only(femur, tibia, locked_ft, path), np.full(path.shape[:-1], locked_ft)
    return two_link(femur, tibia, path)


def stance_foot(morphology: Morphology, mapping: JointMapping) -> np.ndarray:
    """The intact foot's stance point (r, z) from the CF joint."""
    cf = mapping.cf_angle(np.array(-1.0))
    return foot(morphology.femur, morphology.tibia, cf, mapping.ft_angle())


def tripod_share(leg: int, morphology: Morphology, mapping: JointMapping) -> float:
    """The share of the body's weight ``leg`` carries when its tripod stands alone (statics of
    the three feet at mid-stance about the body's centre)."""
    r = morphology.coxa + float(stance_foot(morphology, mapping)[0])
    bc = mapping.bc_angle(np.zeros(N_LEGS))
    phases = TRIPOD.array
    tripod = [j for j in range(N_LEGS) if phases[j] == phases[leg]]
    a = np.ones((3, 3))
    for k, j in enumerate(tripod):
        x, y, yaw = morphology.pivot(j)
        a[1, k] = x + r * math.cos(yaw + bc[j])
        a[2, k] = y + r * math.sin(yaw + bc[j])
    shares = np.linalg.solve(a, np.array([1.0, 0.0, 0.0]))
    return float(shares[tripod.index(leg)])


def leg_limps(damage: Damage, morphology: Morphology, mapping: JointMapping) -> tuple[LegLimp, ...]:
    """What limp does with each damaged leg (a lost leg stays lost; identity damage: nothing)."""
    by_leg: dict[int, list[Injury]] = {}
    for injury in damage.injuries:
        if not injury.is_identity and injury.kind != "lost":
            by_leg.setdefault(injury.leg, []).append(injury)
    stance = stance_foot(morphology, mapping)
    out = []
    for leg, injuries in sorted(by_leg.items()):
        tibia = morphology.tibia_length(leg) * _value(injuries, "short")
        locked_cf, locked_ft = _locked(injuries, "cf"), _locked(injuries, "ft")
        free = {i.joint for i in injuries if i.kind == "free"}
        c = _value(injuries, "weak") * _value(injuries, "slow")
        if free & {"cf", "ft"}:
            c = 0.0  # an unpowered CF or FT joint folds under the body's weight
        reshaped = tibia != morphology.tibia_length(leg) or locked_cf is not None
        posture = (reshaped or locked_ft is not None) and not free
        if posture:
            cf, ft = solve_posture(morphology.femur, tibia, stance, locked_cf, locked_ft)
            above = float(foot(morphology.femur, tibia, cf, ft)[1] - stance[1])
            c *= min(1.0, max(0.0, 1.0 - above / morphology.foot_radius))
        share = tripod_share(leg, morphology, mapping)
        out.append(LegLimp(leg, c, share, tibia, locked_cf, locked_ft, posture))
    return tuple(out)


def _value(injuries: list[Injury], kind: str) -> float:
    """The fraction F of the leg's injury of ``kind`` (1 without one)."""
    return next((i.value for i in injuries if i.kind == kind and i.value is not None), 1.0)


def _locked(injuries: list[Injury], joint: str) -> float | None:
    return next((i.value for i in injuries if i.kind == "locked" and i.joint == joint), None)


@functools.cache
def _nominal(damage: Damage) -> tuple[LegLimp, ...]:
    return leg_limps(damage, Morphology(), JointMapping())


def given_up(damage: Damage | None) -> tuple[int, ...]:
    """The damaged legs limp gives up (decided on the nominal design)."""
    if damage is None:
        return ()
    return tuple(limp.leg for limp in _nominal(damage) if limp.given_up)


def posture_targets(
    targets: np.ndarray, limps: Iterable[LegLimp], morphology: Morphology
) -> np.ndarray:
    """Joint targets (n, 18) with each walked-on posture leg's CF and FT re-solved so that its
    foot follows the path the intact leg's targets give it (a new array)."""
    out = np.array(targets, dtype=float)
    for limp in limps:
        if not limp.posture or limp.given_up:
            continue
        j = 3 * limp.leg
        path = foot(morphology.femur, morphology.tibia, out[:, j + 1], out[:, j + 2])
        out[:, j + 1], out[:, j + 2] = solve_posture(
            morphology.femur, limp.tibia, path, limp.locked_cf, limp.locked_ft
        )
    return out
