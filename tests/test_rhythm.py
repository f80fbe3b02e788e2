import math

import numpy as np
import pytest

from hexagait.model.rhythm import (
    DT,
    ITERATIONS_PER_MC,
    REFERENCE_GAITS,
    RIPPLE,
    TRIPOD,
    WAVE,
    GaitRhythm,
    P,
    ominus,
    rbf_activations,
    swing_from_phase,
    swing_indicators,
    update_swing_indicator,
)
from hexagait.model.trajectory import mc_phases


def test_one_mc_is_222_iterations_of_cpg_time():
    assert ITERATIONS_PER_MC == 222
    assert DT * ITERATIONS_PER_MC == pytest.approx(2 * math.pi)


def test_reference_gaits_match_the_thesis():
    # tripod: {3, 1, 4} at 0 and {2, 0, 5} at pi
    assert TRIPOD.phases == (math.pi, 0, math.pi, 0, 0, math.pi) and TRIPOD.swing == math.pi
    # ripple pairs (3, 4), (5, 0), (1, 2) offset by 2pi/3
    r = RIPPLE.phases
    assert r[3] == r[4] == 0 and r[5] == r[0] == pytest.approx(P / 3)
    assert r[1] == r[2] == pytest.approx(2 * P / 3) and RIPPLE.swing == pytest.approx(P / 3)
    # wave: 3, 5, 1, 2, 4, 0 one after another, pi/3 apart
    order = np.argsort(WAVE.phases)
    assert list(order) == [3, 5, 1, 2, 4, 0] and WAVE.swing == pytest.approx(P / 6)


@pytest.mark.parametrize("name,in_swing", [("tripod", 3), ("ripple", 2), ("wave", 1)])
def test_reference_gaits_swing_the_expected_number_of_legs(name, in_swing):
    g = REFERENCE_GAITS[name]
    phi = np.linspace(0, P, 1000, endpoint=False) + 1e-3
    counts = [swing_from_phase(p, g.array, g.swing).sum() for p in phi]
    assert set(counts) == {in_swing}


def test_wrapped_phase_arithmetic():
    assert ominus(0.1, P - 0.1) == pytest.approx(0.2)
    assert ominus(P - 0.1, 0.1) == pytest.approx(-0.2)
    assert abs(ominus(math.pi + 0.01, 0.0)) <= math.pi


def test_rbf_neurons_peak_at_swing_start_middle_and_end():
    phases = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    swing = 2.0
    for row, offset in enumerate((0.0, 1.0, 2.0)):
        act = rbf_activations(1.0 + offset, phases, swing)
        assert act[row, 1] == pytest.approx(1.0)
        assert act[row, 0] < 1e-3  # other legs far away
    # threshold gamma = 0.5 is passed within about 0.058 rad of the centre (alpha = 12)
    assert rbf_activations(0.05, phases, swing)[0, 0] > 0.5
    assert rbf_activations(0.07, phases, swing)[0, 0] < 0.5


def test_rhythm_validation():
    with pytest.raises(ValueError, match="P/6, P/2"):
        GaitRhythm((0,) * 6, 0.5)
    with pytest.raises(ValueError, match="6 swing starts"):
        GaitRhythm((0,) * 5, 1.5)
    assert GaitRhythm((7.0, 0, 0, 0, 0, -1.0), 2.0).phases[0] == pytest.approx(7.0 - P)


@pytest.mark.parametrize("gait", ["tripod", "ripple", "wave"])
def test_vectorised_latch_equals_the_per_step_latch(gait):
    g = REFERENCE_GAITS[gait]
    n = 3 * ITERATIONS_PER_MC
    phi = mc_phases(n)
    s0 = swing_from_phase(phi[0] - DT, g.array, g.swing)
    fast = swing_indicators(phi, g.array, g.swing, s0)
    s = s0.copy()
    for k in range(n):
        s = update_swing_indicator(s, rbf_activations(phi[k], g.array, g.swing))
        assert (s == fast[k]).all(), k


def test_latch_switches_within_a_few_iterations_of_the_rhythm():
    g = RIPPLE
    phi = mc_phases(ITERATIONS_PER_MC)
    s = swing_indicators(phi, g.array, g.swing, swing_from_phase(-DT, g.array, g.swing))
    exact = np.array([swing_from_phase(p, g.array, g.swing) for p in phi])
    # the neurons fire ~2 iterations before their centre; nothing else may differ
    assert (s != exact).sum(axis=0).max() <= 6


def test_rbf_activation_is_eq_10_with_the_cpg_state_and_the_centres():
    """exp(-alpha |y - w|) with y = (cos, sin) of the MC phase (eqs. 5-6), w of eqs. 7-9."""
    phases = np.array([0.3, 1.9, 2.7, 4.0, 5.5, 6.1])
    swing, phi = 2.0, 1.3
    y = np.array([math.cos(phi), math.sin(phi)])
    act = rbf_activations(phi, phases, swing)
    for row, offset in enumerate((0.0, swing / 2, swing)):
        w = np.stack([np.cos(phases + offset), np.sin(phases + offset)], axis=1)
        np.testing.assert_allclose(act[row], np.exp(-12.0 * np.linalg.norm(y - w, axis=1)))
