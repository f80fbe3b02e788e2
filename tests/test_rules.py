import numpy as np
import pytest

from hexagait.model.legs import MIRROR
from hexagait.model.rhythm import ITERATIONS_PER_MC, REFERENCE_GAITS, swing_from_phase
from hexagait.model.rules import (
    NotWalkable,
    check_walkable,
    danger,
    in_violation,
    over_safe,
    relations,
)
from hexagait.model.trajectory import mc_phases


def test_intact_relations_are_the_coordination_rules():
    rel = relations(())
    assert rel.contralateral == (1, 0, 3, 2, 5, 4)
    # chains hind -> middle -> front: 2 -> 4 -> 0 and 3 -> 5 -> 1
    assert rel.consecutive == (None, None, 4, 5, 0, 1)
    assert rel.predecessor == (4, 5, None, None, 2, 3)


def test_front_left_amputated_fig3_appendix_b1():
    rel = relations([0])
    # CCAR 1: front-most functional legs 4 and 1 become contralateral, which cancels 4-5
    assert rel.contralateral[1] == 4 and rel.contralateral[4] == 1
    assert rel.contralateral[2] == 3 and rel.contralateral[5] is None
    # the left chain ends at 4; the right chain is unchanged
    assert rel.consecutive[2] == 4 and rel.consecutive[4] is None
    assert rel.consecutive[3] == 5 and rel.consecutive[5] == 1


def test_middle_left_amputated_fig3_appendix_b2():
    rel = relations([4])
    assert rel.contralateral[0] == 1 and rel.contralateral[2] == 3
    assert rel.contralateral[5] is None  # its partner is gone, nothing replaces it
    assert rel.consecutive[2] == 0  # CCAR 4: the chain skips the lost middle leg


def test_hind_left_amputated_fig3_appendix_b3():
    rel = relations([2])
    # CCAR 2: hind-most functional legs 4 and 3 become contralateral, cancelling 4-5
    assert rel.contralateral[4] == 3 and rel.contralateral[3] == 4
    assert rel.contralateral[0] == 1 and rel.contralateral[5] is None
    assert rel.consecutive[4] == 0 and rel.consecutive[3] == 5


@pytest.mark.parametrize(
    "amputated", [(0,), (1,), (2,), (3,), (4,), (5,), (0, 1), (0, 3), (4, 5), (2, 3), (0, 5)]
)
def test_relations_mirror_with_the_robot(amputated):
    rel, mir = relations(amputated), relations(sorted(MIRROR[leg] for leg in amputated))
    for leg in range(6):
        m = MIRROR[leg]
        c, n = rel.contralateral[leg], rel.consecutive[leg]
        assert mir.contralateral[m] == (None if c is None else MIRROR[c])
        assert mir.consecutive[m] == (None if n is None else MIRROR[n])


def test_two_legs_lost_on_opposite_corners():
    rel = relations([0, 3])
    assert rel.contralateral[4] == 1 and rel.contralateral[2] == 5
    assert rel.consecutive[2] == 4 and rel.consecutive[5] == 1


@pytest.mark.parametrize("amputated", [(0, 4), (0, 2), (2, 4), (1, 3), (0, 1, 3), tuple(range(6))])
def test_unwalkable_sets_are_refused_with_a_reason(amputated):
    with pytest.raises(NotWalkable) as e:
        check_walkable(amputated)
    assert "side" in str(e.value) or "functional" in str(e.value) or "all legs" in str(e.value)


@pytest.mark.parametrize("gait", ["tripod", "ripple", "wave"])
def test_reference_gaits_never_violate_the_rules_on_the_intact_robot(gait):
    g = REFERENCE_GAITS[gait]
    rel = relations(())
    phi = mc_phases(ITERATIONS_PER_MC) + 0.01
    sw = np.array([swing_from_phase(p, g.array, g.swing) for p in phi])
    assert not in_violation(sw, rel).any()


def test_tripod_after_losing_a_leg_violates_and_wave_does_not():
    rel = relations([0])
    phi = mc_phases(ITERATIONS_PER_MC) + 0.01
    for name, expect in (("tripod", True), ("wave", False)):
        g = REFERENCE_GAITS[name]
        sw = (
            np.array([swing_from_phase(p, g.array, g.swing) for p in phi])
            | np.eye(6, dtype=bool)[0]
        )
        assert in_violation(sw, rel).any() == expect


def test_violation_cases_and_over_safe_state():
    rel = relations(())
    s = np.zeros(6, bool)
    assert over_safe(s, rel) and not danger(s, rel).any()
    s[[0, 1]] = True  # contralateral pair swings together
    assert in_violation(s, rel)[[0, 1]].all()
    s = np.zeros(6, bool)
    s[[2, 4]] = True  # 4 is consecutive to 2: leg 4 is in violation, not leg 2
    v = in_violation(s, rel)
    assert v[4] and not v[2]
    s = np.zeros(6, bool)
    s[[0, 3, 5]] = True  # three legs swing: none of the others could lift
    assert danger(s, rel)[[1, 2, 4]].all()
    # the amputated leg swings for ever but is never in violation nor blocks OSS
    rel0 = relations([0])
    s = np.zeros(6, bool)
    s[0] = True
    assert over_safe(s, rel0) and not in_violation(s, rel0).any()
    assert danger(np.zeros((7, 6), bool), rel0).shape == (7, 6)


# -- the reference leg --------------------------------------------------------------------------
def test_one_reference_leg_for_every_module():
    from hexagait.analysis import expected
    from hexagait.methods.evolution import optimiser as evolution
    from hexagait.model import rhythm
    from hexagait.model.legs import FIXED_LEG_ORDER, reference_leg

    assert reference_leg(()) == 3 and reference_leg((0,)) == 3 and reference_leg((3,)) == 2
    assert reference_leg((2, 3)) == 5 and reference_leg((3, 2, 5)) == 4
    assert rhythm.reference_leg is reference_leg
    for amp in ((), (0,), (3,), (2, 3), (1, 3)):
        assert evolution.free_legs(amp) == tuple(
            leg for leg in range(6) if leg not in amp and leg != reference_leg(amp)
        )
        assert reference_leg(amp) not in amp
        assert reference_leg(amp) == next(leg for leg in FIXED_LEG_ORDER if leg not in amp)
    assert not hasattr(expected, "FIXED_LEG")
    # both hind legs lost: the alignment is to a functional leg
    phases = np.array([0.5, 1.0, 0.0, 0.0, 2.0, 3.0])
    out = rhythm.aligned(phases, (2, 3))
    assert out[5] == 0.0 and out[0] == pytest.approx(np.mod(0.5 - 3.0, 2 * np.pi))


def test_alignment_of_many_rhythms_is_the_alignment_of_each():
    from hexagait.model import rhythm
    from hexagait.model.legs import reference_leg

    rng = np.random.default_rng(3)
    rows = rng.uniform(0, 2 * np.pi, (7, 6))
    rows[:, 2] = np.nan  # a lost leg stays lost
    out = rhythm.aligned(rows, (2,))
    for row, got in zip(rows, out, strict=True):
        assert np.array_equal(got, rhythm.aligned(row, (2,)), equal_nan=True)
    assert (out[:, reference_leg((2,))] == 0).all() and np.isnan(out[:, 2]).all()
