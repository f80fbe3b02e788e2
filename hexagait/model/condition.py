"""A method's condition: what is wrong with the robot, what the method does about it, and how
it knows.

A :class:`Condition` is the one value every method takes in place of loose amputated legs, a
damage and a policy:

* ``damage``: every injury (``model.damage``), the lost legs included: an amputated leg J is
  folded in as ``lost:J`` (``Condition.of``);
* ``policy``: what the method does with a damaged leg: walk on with it (``keep``), give it up
  as a lost one (``drop``), or, the rule method only, limp on it or give it up as
  ``model.limp`` decides (``limp``);
* ``knowing``: how the method knows the damage. ``told``: it is told (an oracle, as in the
  thesis, which leaves damage identification out of its scope, 2.2.2.2); ``diagnosed``: the
  damage is what the method's diagnoser found from the robot's own sensing
  (``methods.diagnosis``), and the condition holds the diagnosis, not the truth.

``told()`` is **the** derivation of the legs the method treats as lost, checked walkable once,
when the condition is made (``model.rules.check_walkable``: its message is the user's error).
A condition whose damage only loses legs is an amputation (``is_amputation``): it is named
and recorded as one (``Scenario.of_condition``; ``spec`` 'intact', as the amputation
scenarios' runs always were), so the damage lost:0 and the amputated leg 0 are one condition
(docs/deviations.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from hexagait.model.damage import Damage, Injury
from hexagait.model.legs import parse_legs
from hexagait.model.limp import LIMP, RULE_POLICIES, given_up
from hexagait.model.rules import check_walkable

#: How a method knows the damage: it is told (an oracle), or its own diagnoser found it from
#: what the robot senses (``methods.diagnosis``; the rules' ``adapt --detect``).
TOLD = "told"
DIAGNOSED = "diagnosed"
KNOWING = (TOLD, DIAGNOSED)


@dataclass(frozen=True)
class Condition:
    """The robot's damage, the method's policy and how it knows (``told``)."""

    damage: Damage = Damage()
    policy: str = "keep"
    knowing: str = TOLD
    _told: tuple[int, ...] = field(init=False, repr=False, compare=False, default=())

    def __post_init__(self) -> None:
        if self.policy not in RULE_POLICIES:
            raise ValueError(
                f"policy: must be one of {', '.join(RULE_POLICIES)}, got {self.policy!r}"
            )
        if self.knowing not in KNOWING:
            raise ValueError(f"knowing: must be one of {', '.join(KNOWING)}, got {self.knowing!r}")
        legs = set(self.damage.lost)
        if self.policy == "drop":
            legs |= set(self.damage.damaged_legs)
        elif self.policy == LIMP:
            legs |= set(given_up(self.damage))
        object.__setattr__(self, "_told", check_walkable(legs))

    @classmethod
    def of(
        cls, legs: Iterable[int] = (), damage: Damage | None = None, policy: str = "keep"
    ) -> Condition:
        """The command line's pieces as one condition: the amputated ``legs`` folded into
        ``damage`` as ``lost:J`` (a leg label that is not a leg raises ValueError)."""
        injuries = list(damage.injuries) if damage is not None else []
        lost = {i.leg for i in injuries if i.kind == "lost"}
        injuries += [Injury("lost", leg) for leg in parse_legs(legs) if leg not in lost]
        return cls(Damage.of(injuries), policy)

    def told(self) -> tuple[int, ...]:
        """The legs the method treats as lost, sorted: the lost ones, under drop every damaged
        leg too (lifted to the amputation pose and given up), under limp the ones limp gives
        up (``model.limp.given_up``). Walkable (checked when the condition was made)."""
        return self._told

    @property
    def is_amputation(self) -> bool:
        """The damage only loses legs (or none): an amputation scenario."""
        return all(i.kind == "lost" for i in self.damage.injuries)

    @property
    def injury(self) -> Damage | None:
        """The damage the engine and the method apply: None for an amputation (lost legs are
        the controller's business, in the trajectory), else the whole damage."""
        return None if self.is_amputation else self.damage

    @property
    def injured(self) -> bool:
        """Some damage other than a lost leg strikes (an identity one included: the first point
        of a severity ladder), so a method may run without a lost leg."""
        return not self.is_amputation

    @property
    def spec(self) -> str:
        """The damage as runs record it: its canonical spec, 'intact' for an amputation."""
        return "intact" if self.is_amputation else self.damage.spec


#: The intact robot (nothing lost, nothing damaged).
NO_DAMAGE = Condition()
