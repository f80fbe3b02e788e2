"""Coordination rules (CRs) and their amputation extension (CCARs), thesis 2.1.3-2.1.4.

Relations are *derived from the rules* for any set of amputated legs that leaves the robot
statically walkable:

* consecutive chains run hind -> middle -> front on each side; a chain skips a
  non-functional leg (CCAR 4);
* contralateral pairs start as (0, 1), (4, 5), (2, 3) among functional legs; the most-front
  functional legs of the two sides become contralateral (CCAR 1), so do the most-hind ones
  (CCAR 2), and such a new pairing cancels the earlier pairings of both legs (CCAR 3).

A leg is *in violation* when it swings while its contralateral leg swings, or the leg it is
consecutive to swings, or its swing leaves fewer than three functional legs in stance. The
*over-safe state* is every functional leg in stance at once.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hexagait.model.legs import LEFT_CHAIN, LEG_NAMES, N_LEGS, RIGHT_CHAIN, parse_legs

BASE_CONTRALATERAL = ((0, 1), (4, 5), (2, 3))
MIN_STANCE = 3


class NotWalkable(ValueError):
    """The amputated set leaves no statically stable way to walk."""


def check_walkable(amputated: Iterable[int]) -> tuple[int, ...]:
    """Validate an amputated set and return it sorted; raise NotWalkable with the reason.

    Static walking needs three legs in stance while another swings, so at least four
    functional legs; and each side needs two, because a side's only leg could never lift
    without the support polygon collapsing onto one side.
    """
    amp = parse_legs(amputated)
    functional = [leg for leg in range(N_LEGS) if leg not in amp]
    if not functional:
        raise NotWalkable("all legs are amputated; nothing is left to walk with")
    if len(functional) < MIN_STANCE + 1:
        raise NotWalkable(
            f"only {len(functional)} functional legs left ({_names(functional)}); static "
            f"walking needs {MIN_STANCE} in stance while one swings, so at least four"
        )
    for side, chain in (("left", LEFT_CHAIN), ("right", RIGHT_CHAIN)):
        left = [leg for leg in chain if leg not in amp]
        if len(left) < 2:
            raise NotWalkable(
                f"the {side} side keeps {len(left)} functional leg(s); a side needs two, "
                "otherwise its leg can never swing without the body falling to that side"
            )
    return amp


def _names(legs: Iterable[int]) -> str:
    return ", ".join(f"{leg} {LEG_NAMES[leg]}" for leg in legs)


@dataclass(frozen=True)
class Relations:
    """Leg relations after applying the CRs and CCARs to an amputated set."""

    amputated: tuple[int, ...]
    contralateral: tuple[int | None, ...]  # partner of each leg, None if it has none
    consecutive: tuple[int | None, ...]  # next leg in the chain (towards the front)

    @functools.cached_property
    def functional(self) -> np.ndarray:
        f = np.ones(N_LEGS, dtype=bool)
        f[list(self.amputated)] = False
        f.flags.writeable = False
        return f

    @property
    def predecessor(self) -> tuple[int | None, ...]:
        """The leg each leg is consecutive to (previous in its chain), None if first."""
        pred: list[int | None] = [None] * N_LEGS
        for leg, nxt in enumerate(self.consecutive):
            if nxt is not None:
                pred[nxt] = leg
        return tuple(pred)

    def conflict_pairs(self) -> list[tuple[int, int]]:
        """Unordered pairs that must not swing together (contralateral or consecutive)."""
        pairs = set()
        for leg in range(N_LEGS):
            for other in (self.contralateral[leg], self.consecutive[leg]):
                if other is not None:
                    pairs.add((min(leg, other), max(leg, other)))
        return sorted(pairs)

    def as_json(self) -> dict:
        f = [leg for leg in range(N_LEGS) if leg not in self.amputated]
        return {
            "amputated": list(self.amputated),
            "contralateral": {str(leg): self.contralateral[leg] for leg in f},
            "consecutive": {str(leg): self.consecutive[leg] for leg in f},
        }

    # index arrays for vectorised predicates: a missing partner points at a column of zeros
    @functools.cached_property
    def _contra_idx(self) -> np.ndarray:
        return np.array([N_LEGS if c is None else c for c in self.contralateral])

    @functools.cached_property
    def _pred_idx(self) -> np.ndarray:
        return np.array([N_LEGS if c is None else c for c in self.predecessor])


def relations(amputated: Iterable[int] = ()) -> Relations:
    """Apply the CRs and CCARs to an amputated set (which must be walkable)."""
    amp = check_walkable(amputated)
    functional = [leg not in amp for leg in range(N_LEGS)]

    consecutive: list[int | None] = [None] * N_LEGS
    sides = []
    for chain in (LEFT_CHAIN, RIGHT_CHAIN):
        alive = [leg for leg in chain if functional[leg]]  # CCAR 4: skip lost legs
        for hind, front in zip(alive, alive[1:], strict=False):
            consecutive[hind] = front
        sides.append(alive)

    contra: list[int | None] = [None] * N_LEGS
    for a, b in BASE_CONTRALATERAL:
        if functional[a] and functional[b]:
            contra[a], contra[b] = b, a
    left, right = sides
    for a, b in ((left[-1], right[-1]), (left[0], right[0])):  # CCAR 1 (front), CCAR 2 (hind)
        if contra[a] == b:
            continue
        for leg in (a, b):  # CCAR 3: the new pairing cancels the old ones
            old = contra[leg]
            if old is not None:
                contra[old] = None
        contra[a], contra[b] = b, a
    return Relations(amp, tuple(contra), tuple(consecutive))


def danger(s_sw: np.ndarray, rel: Relations) -> np.ndarray:
    """d_i: leg i would violate the rules if it swung now. Works on (6,) or (n, 6)."""
    s = np.asarray(s_sw, dtype=bool)
    functional = rel.functional
    s_f = s & functional
    ext = np.concatenate([s_f, np.zeros(s.shape[:-1] + (1,), bool)], axis=-1)
    contra = ext[..., rel._contra_idx]
    pred = ext[..., rel._pred_idx]
    stance = (~s) & functional
    stance_others = stance.sum(axis=-1, keepdims=True) - stance
    return (contra | pred | (stance_others < MIN_STANCE)) & functional


def in_violation(s_sw: np.ndarray, rel: Relations) -> np.ndarray:
    """Legs that swing while in danger (the rules-violation state, per leg)."""
    s = np.asarray(s_sw, dtype=bool)
    return s & danger(s, rel)


def over_safe(s_sw: np.ndarray, rel: Relations) -> np.ndarray:
    """True where every functional leg is in stance (the over-safe state)."""
    s = np.asarray(s_sw, dtype=bool)
    return ~np.any(s & rel.functional, axis=-1)
