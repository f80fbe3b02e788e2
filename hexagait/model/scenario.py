"""A scenario: which legs the robot has lost, and the one way to name it.

Every file, figure and table names a scenario through :class:`Scenario`, so its spellings
cannot drift apart: ``tag`` in ``results.csv`` ('0', '0+3', '' for the intact robot),
``file_tag`` in file and directory names ('leg0', 'leg0+3', 'intact'), ``title`` in figures.
The reference leg and the free legs come from :mod:`hexagait.model.legs`.

A damage point of the severity study (``Scenario.damaged``) is a scenario too: its damage
(the canonical spec, :mod:`hexagait.model.damage`) and the policy the method follows (keep,
drop or limp). Its ``lost`` legs are those the controller treats as lost (``Condition.told``:
under drop the damaged leg too, under limp a leg limp gives up), so phases, the reference leg
and the free legs follow as for an amputation; its ``file_tag`` is 'weak4=0.6-keep',
'locked2.cf=0.3-drop'. A scenario and a method's :class:`~hexagait.model.condition.Condition`
convert both ways (``Scenario.of_condition``, ``Scenario.condition``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hexagait.model.condition import Condition
from hexagait.model.damage import Damage
from hexagait.model.legs import LEG_NAMES, damage_vector, free_legs, parse_legs, reference_leg
from hexagait.model.limp import RULE_POLICIES

INTACT = "intact"
#: The thesis's scenarios in its order (5.5; Table 1, Figs. 7-21): losing the front-left (0),
#: the middle-left (4) or the hind-left leg (2); the right side mirrors them. The study's
#: default and the order of its tables.
THESIS_SCENARIOS: tuple[tuple[int, ...], ...] = ((0,), (4,), (2,))
#: Mailer, Nitschke & Raw (GECCO 2021)'s failure classes on this robot, by name: one
#: leg lost (S1) and two, counted around the body (0, 4, 2, 3, 5, 1), separated by two legs
#: (S2), by one (S3) or adjacent (S4). The same front-left leg is lost in every class, so
#: they differ only in the second leg. ``--legs S2`` names them; their order is the tables'.
FAILURE_CLASSES: dict[str, tuple[int, ...]] = {
    "S1": (0,),
    "S2": (0, 3),
    "S3": (0, 5),
    "S4": (0, 1),
}


@dataclass(frozen=True)
class Scenario:
    """The amputated legs, sorted and without duplicates (``Scenario.of``); for a damage
    point also its damage and policy (``Scenario.damaged``), else None and ''."""

    lost: tuple[int, ...] = ()
    damage: Damage | None = None  # a damage point's damage; None for an amputation
    policy: str = ""  # keep, drop or limp with a damage; ''

    @classmethod
    def of(cls, legs: Iterable[int | str]) -> Scenario:
        return cls(parse_legs(legs))

    @classmethod
    def damaged(cls, damage: Damage, policy: str) -> Scenario:
        """A damage point: the robot with ``damage``, its method following ``policy``."""
        return cls(Condition(damage, policy).told(), damage, policy)

    @classmethod
    def of_condition(cls, condition: Condition) -> Scenario:
        """A method's condition as a scenario: an amputation's legs, or a damage point."""
        if condition.is_amputation:
            return cls(condition.told())
        return cls(condition.told(), condition.damage, condition.policy)

    @property
    def condition(self) -> Condition:
        """The condition a method runs under in this scenario (told the damage)."""
        if self.damage is None:
            return Condition.of(self.lost)
        return Condition(self.damage, self.policy)

    @classmethod
    def from_tag(cls, text: str) -> Scenario:
        """'0+3' -> legs 0 and 3; a failure class's name 'S2' -> its legs
        (``FAILURE_CLASSES``); '' -> intact. Raises ValueError naming the text."""
        text = text.strip()
        if not text:
            return cls()
        if text.upper() in FAILURE_CLASSES:
            return cls(FAILURE_CLASSES[text.upper()])
        try:
            return cls.of(text.split("+"))
        except ValueError as e:
            raise ValueError(f"legs {text!r}: {e}") from None

    @classmethod
    def from_file_tag(cls, name: str) -> Scenario | None:
        """'leg0+3' (or the older 'leg0-3') and 'intact'; None for a name not of this form."""
        if name == INTACT:
            return cls()
        head, dash, policy = name.rpartition("-")
        if dash and policy in RULE_POLICIES and not name.startswith("leg"):
            try:
                return cls.damaged(Damage.from_file_tag(head), policy)
            except ValueError:
                return None
        if not name.startswith("leg"):
            return None
        try:
            return cls.of(name[3:].replace("-", "+").split("+"))
        except ValueError:
            return None

    @property
    def tag(self) -> str:
        """How results.csv and Table 1 name the scenario: '0', '0+3', '' when intact."""
        return "+".join(str(leg) for leg in self.lost)

    @property
    def file_tag(self) -> str:
        """How file and directory names carry it: 'leg0', 'leg0+3', 'intact'; a damage
        point 'weak4=0.6-keep' (no colon: file names stay portable)."""
        if self.damage is not None:
            return f"{self.damage.file_tag}-{self.policy}"
        return "leg" + self.tag if self.lost else INTACT

    @property
    def title(self) -> str:
        """'leg 0 (front-left) lost', 'legs 0+3 (front-left, hind-right) lost'; a damage
        point 'weak:4=0.6, leg kept'."""
        if self.damage is not None:
            how = {"keep": "kept", "drop": "dropped", "limp": "limped on"}[self.policy]
            return f"{self.damage.spec}, leg {how}"
        if not self.lost:
            return "intact robot"
        names = ", ".join(LEG_NAMES[leg] for leg in self.lost)
        word = "leg" if len(self.lost) == 1 else "legs"
        return f"{word} {self.tag} ({names}) lost"

    @property
    def failure_class(self) -> str:
        """The name of the failure class it is ('S2'; ``FAILURE_CLASSES``), else ''."""
        if self.damage is not None:
            return ""
        return next((k for k, legs in FAILURE_CLASSES.items() if legs == self.lost), "")

    @property
    def table_label(self) -> str:
        """Table 1's first column: 'front-left (0)', or 'intact' (a damage point's: the legs
        its policy gives up)."""
        return ", ".join(f"{LEG_NAMES[leg]} ({leg})" for leg in self.lost) or INTACT

    @property
    def reference_leg(self) -> int:
        return reference_leg(self.lost)

    @property
    def free_legs(self) -> tuple[int, ...]:
        return free_legs(self.lost)

    @property
    def leg_pairs(self) -> list[tuple[int, int]]:
        free = self.free_legs
        return [(a, b) for n, a in enumerate(free) for b in free[n + 1 :]]

    @property
    def damage_vector(self) -> np.ndarray:
        return damage_vector(self.lost)
