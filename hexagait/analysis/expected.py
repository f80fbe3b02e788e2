"""Reward expected from the coordination rules: the corollaries of thesis Appendix B.

For each thesis scenario (leg 0, 4 or 2 lost) and each pair (i, k) of the four free legs (the
reference leg 3 is fixed at phi_3 = 0), Appendix B states a few *corollaries*: phase offsets
that the coordination rules and their amputation extension (CCARs) expect between two legs'
swing starts. Every corollary here names two legs a, b and a target offset in [0, pi]; the
offset is unsigned (the thesis speaks of "the phase offset between" two legs and notes that
its maps have "unnecessary symmetries"), so

    closeness(a, b) = 1 - | |phi_a (-) phi_b| - target | / pi        in [0, 1],

with (-) the shortest signed difference of ``rhythm.ominus``. The expected value of a pair map
at (phi_i, phi_k) is the mean of its corollaries' closeness (each weighs 1/n, thesis 7.2).
It is 1 only where every corollary is met.

The table keeps Appendix B as printed, including where it contradicts itself:

* B.1 (leg 0 lost), pair (1, 4): the text says leg 1 should start 2pi/3 "after the leg 0",
  which is the amputated leg; by "the same reasoning as in the pair" (1, 2) it is leg 3, so the
  corollary is off(1, 3) = 2pi/3. With off(4, 3) = 0 that makes off(1, 4) = 2pi/3, not the
  stated pi: the three cannot all hold (the map's maximum is below 1).
* B.1, pair (4, 5): phi_4 ~ 0 and phi_5 ~ 2pi/3 are stated, and then phi_4 ~ phi_5, which the
  two contradict.
* B.2 (leg 4 lost), pair (0, 2): "the previous paragraph also explains phi_0 ~ pi", but the
  previous paragraph explains phi_0 ~ phi_3 = 0; we follow the previous paragraph.
* B.2, pair (0, 1): the text says leg 2 is contralateral "to leg 0"; with leg 4 lost, leg 2 is
  contralateral to leg 3 (CCAR 2), which is what the corollary off(0, 3) = 0 uses. phi_0 ~ 0 and
  phi_1 ~ 2pi/3 also give off(0, 1) = 2pi/3, not the stated pi (the same holds in B.3, (0, 1)).
* B.2, pair (0, 5), and B.3, pair (0, 5): phi_0 ~ 0 and phi_5 ~ 2pi/3 are "combined" into an
  offset of pi/3; they give 2pi/3.
* B.2, pair (1, 2): leg 1's offset is said to be "with leg 0", while the corollary it repeats
  ("applies again", from pair (0, 1)) is with leg 3; encoded as off(1, 3) = 2pi/3. Its third
  corollary, phi_1 ~ phi_2, is the thesis's "weak" one and disagrees with the first two
  (which give an offset of pi/3).
* B.2, pair (1, 5): "leg 5 is consecutive to leg 0, and leg 0 starts its movement after leg 1"
  is garbled; the paragraph concludes with the chain 3, 5, 1, which is what is encoded.

Only the three thesis scenarios have corollaries; other amputations have no expected map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexagait.model import P, ominus, reference_leg

PI = math.pi
THIRD = 2 * math.pi / 3  # P/3, the offset of consecutive legs in a three-leg chain
SIXTH = math.pi / 3


@dataclass(frozen=True)
class Corollary:
    """Legs a and b should swing with an unsigned phase offset ``target`` (radians)."""

    a: int
    b: int
    target: float

    def closeness(self, phases: dict[int, np.ndarray]) -> np.ndarray:
        """1 where the offset equals the target, falling linearly to 0 at pi away."""
        offset = np.abs(ominus(phases[self.a], phases[self.b]))
        return 1.0 - np.abs(offset - self.target) / PI


def _c(a: int, b: int, target: float) -> Corollary:
    return Corollary(a, b, target)


#: Appendix B: lost leg -> pair (i, k) -> its corollaries, in the order the thesis gives them.
COROLLARIES: dict[int, dict[tuple[int, int], tuple[Corollary, ...]]] = {
    0: {  # B.1, front-left leg lost
        (1, 2): (_c(2, 3, PI), _c(1, 3, THIRD), _c(1, 2, SIXTH)),
        (1, 4): (_c(1, 4, PI), _c(4, 3, 0.0), _c(1, 3, THIRD)),
        (1, 5): (_c(5, 3, THIRD), _c(1, 5, THIRD)),
        (2, 4): (_c(2, 4, PI), _c(2, 3, PI), _c(4, 3, 0.0)),
        (2, 5): (_c(5, 3, THIRD), _c(2, 3, PI), _c(2, 5, SIXTH)),
        (4, 5): (_c(4, 3, 0.0), _c(5, 3, THIRD), _c(4, 5, 0.0)),
    },
    4: {  # B.2, middle-left leg lost
        (0, 1): (_c(0, 1, PI), _c(0, 3, 0.0), _c(1, 3, THIRD)),
        (0, 2): (_c(0, 2, PI), _c(0, 3, 0.0), _c(2, 3, PI)),
        (0, 5): (_c(0, 3, 0.0), _c(5, 3, THIRD), _c(0, 5, SIXTH)),
        (1, 2): (_c(1, 3, THIRD), _c(2, 3, PI), _c(1, 2, 0.0)),
        (1, 5): (_c(1, 5, THIRD), _c(5, 3, THIRD), _c(1, 3, THIRD)),
        (2, 5): (_c(2, 3, PI), _c(5, 3, THIRD), _c(2, 5, SIXTH)),
    },
    2: {  # B.3, hind-left leg lost
        (0, 1): (_c(0, 1, PI), _c(0, 3, 0.0), _c(1, 3, THIRD)),
        (0, 4): (_c(0, 4, PI), _c(4, 3, PI), _c(0, 3, 0.0)),
        (0, 5): (_c(5, 3, THIRD), _c(0, 3, 0.0), _c(0, 5, SIXTH)),
        (1, 4): (_c(1, 3, THIRD), _c(4, 3, PI), _c(1, 4, SIXTH)),
        (1, 5): (_c(5, 3, THIRD), _c(1, 5, THIRD), _c(1, 3, THIRD)),
        (4, 5): (_c(5, 3, THIRD), _c(4, 3, PI), _c(4, 5, SIXTH)),
    },
}


def has_expected(amputated: tuple[int, ...] | list[int]) -> bool:
    """Whether Appendix B covers this amputation (exactly one of legs 0, 4, 2)."""
    return len(amputated) == 1 and int(amputated[0]) in COROLLARIES


def pairs(lost: int) -> list[tuple[int, int]]:
    """The pairs of free legs Appendix B treats for ``lost``, in the thesis's order."""
    _check_lost(lost)
    return list(COROLLARIES[lost])


def _check_lost(lost: int) -> None:
    if lost not in COROLLARIES:
        raise ValueError(
            f"Appendix B has corollaries only for losing leg 0, 4 or 2, not leg {lost}"
        )


def expected_value(
    lost: int, pair: tuple[int, int], phi_i: ArrayLike, phi_k: ArrayLike
) -> np.ndarray:
    """Expected reward of the pair map (i, k) at swing starts phi_i, phi_k (phi_3 = 0).

    ``phi_i`` and ``phi_k`` broadcast against each other; the result is in [0, 1].
    """
    _check_lost(lost)
    pair = (int(pair[0]), int(pair[1]))
    table = COROLLARIES[lost]
    if pair not in table:
        raise ValueError(
            f"no corollaries for legs {pair} with leg {lost} lost; pairs: {list(table)}"
        )
    phi_i, phi_k = np.broadcast_arrays(np.asarray(phi_i, float), np.asarray(phi_k, float))
    phases = {pair[0]: phi_i, pair[1]: phi_k, reference_leg((lost,)): np.zeros_like(phi_i)}
    terms = [c.closeness(phases) for c in table[pair]]
    return np.mean(terms, axis=0)


def expected_map(lost: int, pair: tuple[int, int], n: int = 181) -> tuple[np.ndarray, np.ndarray]:
    """The map on an n x n grid over [0, P]^2: (grid, values[k_index, i_index]).

    Rows follow phi_k (the y axis) and columns phi_i (the x axis), as ``imshow`` wants them.
    """
    grid = np.linspace(0.0, P, n)
    values = expected_value(lost, pair, grid[None, :], grid[:, None])
    return grid, values
