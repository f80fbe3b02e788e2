"""Leg labels and the fixed facts about which leg is where.

The labels follow the thesis (Fig. 1) and are used everywhere: CLI, CSV columns, plots.

    0 front-left    1 front-right
    4 middle-left   5 middle-right
    2 hind-left     3 hind-right
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

N_LEGS = 6
LEGS = tuple(range(N_LEGS))

LEG_NAMES = (
    "front-left",
    "front-right",
    "hind-left",
    "hind-right",
    "middle-left",
    "middle-right",
)
SHORT_NAMES = ("FL", "FR", "HL", "HR", "ML", "MR")

#: +1 for a left leg, -1 for a right leg.
SIDE = np.array([1, -1, 1, -1, 1, -1])
#: Position along the body: 0 front, 1 middle, 2 hind.
ROW = np.array([0, 0, 2, 2, 1, 1])

#: Each side's legs from hind to front: the direction of the consecutive chain.
LEFT_CHAIN = (2, 4, 0)
RIGHT_CHAIN = (3, 5, 1)

#: The leg in the same place on the other side (left-right mirror image).
MIRROR = (1, 0, 3, 2, 5, 4)

#: Joint names, per leg: body-coxa, coxa-femur, femur-tibia.
JOINTS = ("bc", "cf", "ft")

#: Preference order of the reference leg: hind-right, its mirror hind-left, then middle and
#: front legs, right before left (thesis 5.3.1 for the single losses; docs/deviations.md).
FIXED_LEG_ORDER = (3, 2, 5, 4, 1, 0)


def parse_legs(values: Iterable[int | str]) -> tuple[int, ...]:
    """Validate leg labels and return them sorted and without duplicates.

    Raises ValueError with a message meant for a user.
    """
    legs: set[int] = set()
    for v in values:
        try:
            leg = int(v)
        except (TypeError, ValueError):
            raise ValueError(f"leg {v!r} is not a leg label; use 0..5") from None
        if leg not in LEGS:
            raise ValueError(f"leg {leg} does not exist; legs are labelled 0..5")
        legs.add(leg)
    return tuple(sorted(legs))


def reference_leg(amputated: Iterable[int]) -> int:
    """The leg whose swing start is fixed at 0 to remove the phase-shift symmetry.

    The first functional leg of :data:`FIXED_LEG_ORDER`: leg 3, leg 2 when 3 is lost, leg 5
    when both hind legs are lost, and so on. The one definition for every method, the study
    and the plots.
    """
    amp = {int(leg) for leg in amputated}
    for leg in FIXED_LEG_ORDER:
        if leg not in amp:
            return leg
    raise ValueError("every leg is amputated")


def free_legs(amputated: Iterable[int]) -> tuple[int, ...]:
    """The legs whose swing starts vary: neither amputated nor the reference leg, ascending."""
    amp = {int(leg) for leg in amputated}
    ref = reference_leg(amp)
    return tuple(leg for leg in LEGS if leg not in amp and leg != ref)


def damage_vector(amputated: Iterable[int]) -> np.ndarray:
    """Boolean vector s_dmg: True where the leg is amputated."""
    s = np.zeros(N_LEGS, dtype=bool)
    s[list(amputated)] = True
    return s


def mirror_phases(phases: np.ndarray) -> np.ndarray:
    """Swing starts of the mirrored rhythm: leg i takes the value of its mirror leg."""
    phases = np.asarray(phases, dtype=float)
    return phases[list(MIRROR)]
