"""A scenario: which legs the robot has lost, and the one way to name it.

Every file, figure and table names a scenario through :class:`Scenario`, so its spellings
cannot drift apart: ``tag`` in ``results.csv`` ('0', '0+3', '' for the intact robot),
``file_tag`` in file and directory names ('leg0', 'leg0+3', 'intact'), ``title`` in figures.
The reference leg and the free legs come from :mod:`hexagait.model.legs`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from hexagait.model.legs import LEG_NAMES, damage_vector, free_legs, parse_legs, reference_leg

INTACT = "intact"


@dataclass(frozen=True)
class Scenario:
    """The amputated legs, sorted and without duplicates (``Scenario.of``)."""

    lost: tuple[int, ...] = ()

    @classmethod
    def of(cls, legs: Iterable[int | str]) -> Scenario:
        return cls(parse_legs(legs))

    @classmethod
    def from_tag(cls, text: str) -> Scenario:
        """'0+3' -> legs 0 and 3; '' -> intact. Raises ValueError naming the text."""
        text = text.strip()
        if not text:
            return cls()
        try:
            return cls.of(text.split("+"))
        except ValueError as e:
            raise ValueError(f"legs {text!r}: {e}") from None

    @classmethod
    def from_file_tag(cls, name: str) -> Scenario | None:
        """'leg0+3' (or the older 'leg0-3') and 'intact'; None for a name not of this form."""
        if name == INTACT:
            return cls()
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
        """How file and directory names carry it: 'leg0', 'leg0+3', 'intact'."""
        return "leg" + self.tag if self.lost else INTACT

    @property
    def title(self) -> str:
        """'leg 0 (front-left) lost', 'legs 0+3 (front-left, hind-right) lost'."""
        if not self.lost:
            return "intact robot"
        names = ", ".join(LEG_NAMES[leg] for leg in self.lost)
        word = "leg" if len(self.lost) == 1 else "legs"
        return f"{word} {self.tag} ({names}) lost"

    @property
    def table_label(self) -> str:
        """Table 1's first column: 'front-left (0)', or 'intact'."""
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
