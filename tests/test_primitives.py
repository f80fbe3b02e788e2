import numpy as np
import pytest

from hexagait.model.legs import SIDE
from hexagait.model.primitives import (
    CHI_PRIME,
    JointMapping,
    PrimitiveState,
    bc_swing,
    cf_swing,
    primitive_step,
    primitive_trajectory,
)
from hexagait.model.rhythm import (
    DT,
    ITERATIONS_PER_MC,
    REFERENCE_GAITS,
    P,
    rbf_activations,
    swing_from_phase,
    update_swing_indicator,
)
from hexagait.model.trajectory import fixed_rhythm, mc_phases


def test_chi_prime_from_eqs_25_26():
    assert CHI_PRIME == pytest.approx(4.62, abs=0.01)


def test_cf_bump_spans_the_swing_exactly():
    assert cf_swing(np.array(0.0)) == pytest.approx(-1.0, abs=1e-3)
    assert cf_swing(np.array(0.5)) == pytest.approx(1.0)
    assert cf_swing(np.array(1.0)) == pytest.approx(-1.0, abs=1e-3)
    x = np.linspace(0, 1, 101)
    y = cf_swing(x)
    assert (np.diff(y[:51]) > 0).all() and (np.diff(y[50:]) < 0).all()


def test_bc_swing_goes_from_lift_off_value_to_front():
    lift = np.array([-1.0, -0.8])
    assert bc_swing(np.array([0.0, 0.0]), lift) == pytest.approx(lift)
    assert bc_swing(np.array([1.0, 1.0]), lift) == pytest.approx([1.0, 1.0])


@pytest.mark.parametrize("gait", ["tripod", "ripple", "wave"])
def test_primitive_shapes_over_a_cycle(gait, setup):
    g = REFERENCE_GAITS[gait]
    tr = fixed_rhythm(g, 2 * ITERATIONS_PER_MC, np.zeros(6, bool), setup.mapping)
    cyc = slice(ITERATIONS_PER_MC, 2 * ITERATIONS_PER_MC)
    bc, cf, sw = tr.bc[cyc], tr.cf[cyc], tr.s_sw[cyc]
    assert (cf[~sw] == -1).all()  # CF down in stance
    assert cf.max() == pytest.approx(1.0, abs=0.01)  # full lift at mid-swing
    assert bc.min() == pytest.approx(-1.0, abs=0.05) and bc.max() == pytest.approx(1.0, abs=0.01)
    # stance: BC falls linearly at 2 / (P - swing) per unit time
    stance_steps = np.diff(bc, axis=0)[(~sw[1:]) & (~sw[:-1]) & (bc[1:] > -1)]
    assert stance_steps == pytest.approx(-2 * DT / (P - g.swing))


@pytest.mark.parametrize("gait", ["tripod", "ripple", "wave"])
def test_vectorised_primitives_equal_the_per_step_update(gait):
    g = REFERENCE_GAITS[gait]
    n = 3 * ITERATIONS_PER_MC
    phi = mc_phases(n)
    state = PrimitiveState.at_phase(-DT, g.array, g.swing)
    init = PrimitiveState(state.bc.copy(), state.bc_lift.copy(), state.swinging.copy())
    s = swing_from_phase(-DT, g.array, g.swing)
    sws, bcs, cfs = [], [], []
    for k in range(n):
        s = update_swing_indicator(s, rbf_activations(phi[k], g.array, g.swing))
        bc, cf = primitive_step(state, phi[k], g.array, g.swing, s)
        sws.append(s), bcs.append(bc), cfs.append(cf)
    bc_v, cf_v = primitive_trajectory(phi, g.array, np.full(n, g.swing), np.array(sws), init)
    np.testing.assert_allclose(bc_v, np.array(bcs), atol=1e-12)
    np.testing.assert_allclose(cf_v, np.array(cfs), atol=1e-12)


def test_joint_mapping_mirrors_bc_so_plus_one_is_forward():
    m = JointMapping()
    fwd = m.bc_angle(np.ones(6))
    back = m.bc_angle(-np.ones(6))
    # our URDF turns left legs backward for positive angles: forward is negative there
    assert (np.sign(fwd - back) == -SIDE).all()
    # left and right legs of a pair get mirror-image angles
    assert fwd[0] == pytest.approx(-fwd[1]) and fwd[4] == pytest.approx(-fwd[5])


def test_joint_mapping_ranges_follow_eqs_43_45():
    m = JointMapping()
    assert m.cf_angle(-1.0) == pytest.approx(m.cf_rest + m.cf_min)
    assert m.cf_angle(1.0) == pytest.approx(m.cf_rest + m.cf_max)
    rest = m.bc_rest
    assert list(rest) == [-0.25, -0.25, 0.25, 0.25, 0.0, 0.0]
    span = np.abs(m.bc_angle(np.ones(6)) - m.bc_angle(-np.ones(6)))
    assert span == pytest.approx(np.full(6, 0.64))
    t = m.joint_targets(np.zeros(6), -np.ones(6), np.array([1, 0, 0, 0, 0, 0], bool))
    assert t.shape == (18,) and t[1] == m.amputated_cf
