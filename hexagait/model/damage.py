"""Leg damage beyond amputation: what can go wrong with a leg, parsed from a spec string.

The kinds follow the damage vocabulary of damage-recovery work on hexapods (Cully et al.
2015; the ResiBots hexapod simulator: leg removal, leg shortening, a blocked joint, a free
joint), plus the servo's own failure modes:

==============================  ===========================================================
``lost:J``                      the leg is amputated (lifted clear and never commanded)
``weak:J=F``                    every servo of leg J keeps a fraction F of its stall torque
``slow:J=F``                    the servos' no-load speed becomes a fraction F of normal
``locked:J.JOINT=ANGLE``        joint bc, cf or ft of leg J is held at ANGLE radians
``free:J.JOINT``                the joint is unpowered and swings passively
``short:J=F``                   the tibia is a fraction F of its length, its mass scaled to
                                match (a new ``Morphology``)
==============================  ===========================================================

with 0 < F <= 1 and J a leg label 0..5. Several specs combine (``Damage.parse`` takes a list);
an identity damage (``weak:J=1``, ``short:J=1``) changes nothing. ``parse_ladder`` reads a
severity ladder, ``weak:4=1.0,0.8,0.6``, as one damage per severity.

This module only describes damage; the simulation and the methods apply it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hexagait.model.legs import JOINTS, LEGS, N_LEGS

KINDS = ("lost", "weak", "slow", "locked", "free", "short")
#: What a method told of damage does with a damaged leg: walk on with it, or give it up.
POLICIES = ("keep", "drop")
#: Kinds that take a fraction F in (0, 1].
FRACTION_KINDS = ("weak", "slow", "short")
#: The joint-angle range a locked joint may be held at (the URDF's joint limits).
LOCK_RANGE = 2.6
#: The shortest tibia (fraction of its length) that still carries its 10 mm foot sphere.
SHORTEST = 0.2

VALID_FORMS = (
    "lost:J, weak:J=F, slow:J=F, short:J=F (0 < F <= 1), locked:J.JOINT=ANGLE, free:J.JOINT "
    "(J a leg 0..5, JOINT bc|cf|ft, ANGLE in radians)"
)


class DamageError(ValueError):
    """A damage spec that cannot be read; the message names the valid forms."""


def _fail(spec: str, why: str) -> DamageError:
    return DamageError(f"damage: {spec!r}: {why}; valid forms: {VALID_FORMS}")


@dataclass(frozen=True)
class Injury:
    """One damaged leg (or joint of a leg)."""

    kind: str
    leg: int
    joint: str | None = None  # for locked and free
    value: float | None = None  # the fraction F, or the locked angle

    @property
    def spec(self) -> str:
        """The canonical spec string, e.g. 'weak:4=0.5' or 'locked:2.cf=0.3'."""
        where = f"{self.leg}" if self.joint is None else f"{self.leg}.{self.joint}"
        return f"{self.kind}:{where}" + ("" if self.value is None else f"={self.value:g}")

    @property
    def is_identity(self) -> bool:
        return self.kind in FRACTION_KINDS and self.value == 1.0

    @property
    def joint_index(self) -> int | None:
        """The joint's index 3*leg + k in the engines' joint order (None: a whole leg)."""
        return None if self.joint is None else 3 * self.leg + JOINTS.index(self.joint)


def _number(spec: str, text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise _fail(spec, f"{what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise _fail(spec, f"{what} {text!r} is not finite")
    return value


def _leg(spec: str, text: str) -> int:
    try:
        leg = int(text)
    except ValueError:
        raise _fail(spec, f"leg {text!r} is not a leg label") from None
    if leg not in LEGS:
        raise _fail(spec, f"leg {leg} does not exist")
    return leg


def parse_injury(spec: str) -> Injury:
    """One spec string; raises DamageError with a one-line message."""
    text = str(spec).strip()
    kind, colon, rest = text.partition(":")
    kind = kind.strip().lower()
    if not colon or kind not in KINDS:
        raise _fail(text, f"unknown kind {kind!r}" if colon else "expected KIND:LEG")
    where, eq, value_text = rest.partition("=")
    leg_text, dot, joint_text = where.strip().partition(".")
    leg = _leg(text, leg_text.strip())
    joint = joint_text.strip().lower() or None
    if kind in ("locked", "free"):
        if not dot or joint not in JOINTS:
            raise _fail(text, f"{kind} needs a joint: {kind}:{leg}.bc, .cf or .ft")
    elif dot:
        raise _fail(text, f"{kind} applies to a whole leg, not to a joint")
    if kind in ("lost", "free"):
        if eq:
            raise _fail(text, f"{kind} takes no value")
        return Injury(kind, leg, joint)
    if not eq:
        raise _fail(text, f"{kind} needs a value")
    if kind == "locked":
        angle = _number(text, value_text.strip(), "angle")
        if abs(angle) > LOCK_RANGE:
            raise _fail(text, f"angle {angle:g} is outside the joint range ±{LOCK_RANGE}")
        return Injury(kind, leg, joint, angle)
    fraction = _number(text, value_text.strip(), "fraction")
    if not 0.0 < fraction <= 1.0:
        raise _fail(text, f"fraction {fraction:g} is outside (0, 1]")
    if kind == "short" and fraction < SHORTEST:
        raise _fail(text, f"a tibia shorter than {SHORTEST:g} of its length cannot hold its foot")
    return Injury(kind, leg, None, fraction)


@dataclass(frozen=True)
class Damage:
    """A set of injuries; the intact robot has none."""

    injuries: tuple[Injury, ...] = ()

    @classmethod
    def parse(cls, specs: Iterable[str]) -> Damage:
        """Several specs (each may also hold several joined with '+'), checked together."""
        return cls.of(parse_injury(s) for spec in specs for s in str(spec).split("+") if s.strip())

    @classmethod
    def of(cls, injuries: Iterable[Injury]) -> Damage:
        """Injuries checked together (no two on one slot, nothing on a lost leg), sorted."""
        items = list(injuries)
        seen: dict[tuple[int, str | None, str], Injury] = {}
        for item in items:
            slot = (item.leg, item.joint, "joint" if item.joint else item.kind)
            if slot in seen:
                raise _fail(item.spec, f"clashes with {seen[slot].spec}")
            seen[slot] = item
        lost = {i.leg for i in items if i.kind == "lost"}
        for item in items:
            if item.kind != "lost" and item.leg in lost:
                raise _fail(item.spec, f"leg {item.leg} is lost; it cannot also be {item.kind}")
        return cls(tuple(sorted(items, key=lambda i: (i.leg, KINDS.index(i.kind), i.joint or ""))))

    @property
    def spec(self) -> str:
        """The canonical spec ('intact' when nothing is damaged)."""
        return "+".join(i.spec for i in self.injuries) or "intact"

    @property
    def file_tag(self) -> str:
        """The spec as a file-name part, without colons: 'weak4=0.6', 'locked2.cf=0.3'."""
        return self.spec.replace(":", "")

    @classmethod
    def from_file_tag(cls, text: str) -> Damage:
        """``file_tag`` read back ('weak4=0.6' -> weak:4=0.6); DamageError if it is none."""
        return cls.parse(re.sub(r"^([a-z]*)", r"\1:", part, count=1) for part in text.split("+"))

    @property
    def site(self) -> str:
        """Where the damage is, without how bad: 'weak:4', 'locked:2.cf' ('intact' if none).

        Every point of a severity ladder has the same site (the study pairs them by it)."""
        return "+".join(i.spec.partition("=")[0] for i in self.injuries) or "intact"

    @property
    def severity(self) -> float | None:
        """The one injury's value (its fraction F or locked angle); None for several or none."""
        return self.injuries[0].value if len(self.injuries) == 1 else None

    @property
    def lost(self) -> tuple[int, ...]:
        return tuple(sorted(i.leg for i in self.injuries if i.kind == "lost"))

    @property
    def damaged_legs(self) -> tuple[int, ...]:
        """Legs with any injury that is not an identity, lost legs included."""
        return tuple(sorted({i.leg for i in self.injuries if not i.is_identity}))

    @property
    def is_identity(self) -> bool:
        return all(i.is_identity for i in self.injuries)

    @property
    def changes_geometry(self) -> bool:
        """A shortened leg needs a new robot model (it is applied from the start)."""
        return any(i.kind == "short" and not i.is_identity for i in self.injuries)

    def _fractions(self, kind: str) -> np.ndarray:
        """Per-joint factor (18,) for weak or slow: each injury scales its leg's servos."""
        out = np.ones(3 * N_LEGS)
        for i in self.injuries:
            if i.kind == kind and i.value is not None:
                out[3 * i.leg : 3 * i.leg + 3] *= i.value
        return out

    def stall_torque_scale(self) -> np.ndarray:
        return self._fractions("weak")

    def no_load_speed_scale(self) -> np.ndarray:
        return self._fractions("slow")

    def powered(self) -> np.ndarray:
        """(18,) bool: False for the free (unpowered) joints."""
        out = np.ones(3 * N_LEGS, bool)
        for i in self.injuries:
            if i.kind == "free" and i.joint_index is not None:
                out[i.joint_index] = False
        return out

    def locked(self) -> dict[int, float]:
        """{joint index: held angle} of the locked joints."""
        return {
            i.joint_index: float(i.value)
            for i in self.injuries
            if i.kind == "locked" and i.joint_index is not None and i.value is not None
        }

    def tibia_scale(self) -> tuple[float, ...]:
        """Per-leg tibia length factor (1 = whole)."""
        out = [1.0] * N_LEGS
        for i in self.injuries:
            if i.kind == "short" and i.value is not None:
                out[i.leg] = i.value
        return tuple(out)


def parse_ladder(spec: str) -> tuple[Damage, ...]:
    """A severity ladder: 'weak:4=1.0,0.8,0.6' -> three damages; a plain spec -> one."""
    text = str(spec).strip()
    head, eq, values = text.partition("=")
    if not eq or "," not in values:
        return (Damage.parse([text]),)
    out = []
    for value in values.split(","):
        if not value.strip():
            raise _fail(text, "empty severity in the ladder")
        out.append(Damage.parse([f"{head}={value.strip()}"]))
    return tuple(out)
