import json

import numpy as np
import pytest

from hexagait.checks.calibration import beta_for, calibrate
from hexagait.infra import logs
from hexagait.sim.recording import Recording
from hexagait.sim.reward import (
    ALPHA,
    CALIBRATED_BETA,
    TERM_NAMES,
    THESIS_BETA,
    RewardWeights,
    load_weights,
    r1_forward,
    r2_acceleration,
    r3_effort,
    r4_heading_change,
    r5_unwanted,
    r_gp,
    reward_terms,
    term_contributions,
    total_reward,
    weighted_terms,
)


def _recording(pos, yaw, tau=None):
    n = len(pos) - 1
    quat = np.stack([np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2), np.cos(yaw / 2)], 1)
    return Recording(
        position=np.asarray(pos, float),
        quaternion=quat,
        cf_torque=np.zeros((n, 6)) if tau is None else tau,
        contacts=np.zeros((n, 6), bool),
        body_contact=np.zeros(n, bool),
        targets=np.zeros((n, 18)),
    )


def test_straight_constant_walk_only_earns_forward_reward():
    n = 50
    pos = np.stack([0.001 * np.arange(n + 1), np.zeros(n + 1), np.full(n + 1, 0.13)], 1)
    terms = reward_terms(_recording(pos, np.zeros(n + 1)), np.ones(6, bool))
    assert terms[:, 0] == pytest.approx(0.001)
    assert np.abs(terms[:, [1, 3, 4]]).max() < 1e-15


def test_walking_backwards_or_sideways_is_not_rewarded():
    n = 20
    back = np.stack([-0.001 * np.arange(n + 1), np.zeros(n + 1), np.zeros(n + 1)], 1)
    side = np.stack([np.zeros(n + 1), 0.001 * np.arange(n + 1), np.zeros(n + 1)], 1)
    o = np.tile([1.0, 0.0], (n + 1, 1))
    assert r1_forward(np.diff(back, axis=0), o) == pytest.approx(-0.001)
    assert r1_forward(np.diff(side, axis=0), o) == pytest.approx(0.0)
    assert r5_unwanted(np.diff(side, axis=0), o) == pytest.approx(0.001)


def test_heading_change_and_acceleration_terms():
    yaw = np.linspace(0, 0.1, 11)
    o = np.stack([np.cos(yaw), np.sin(yaw)], 1)
    assert r4_heading_change(o) == pytest.approx(2 * np.sin(0.005))
    v = np.array([[0.0, 0, 0], [0.001, 0, 0], [0.001, 0.001, 0]])
    assert r2_acceleration(v) == pytest.approx([0.0, 0.001, 0.001])
    assert r2_acceleration(v, v_before=np.array([0.001, 0, 0]))[0] == pytest.approx(0.001)


def test_effort_counts_only_functional_legs():
    tau = np.array([[1.0, -2.0, 0.5, 0.5, -1.0, 3.0]])
    assert r3_effort(tau, np.ones(6, bool)) == pytest.approx([8.0])
    functional = np.array([False, True, True, True, True, True])
    assert r3_effort(tau, functional) == pytest.approx([7.0])


def test_r_gp_is_the_mean_cumulative_reward_of_the_fifth_mc():
    mc = 222
    r = np.ones(5 * mc)
    # cumulative sums over the fifth MC run from 4*mc + 1 to 5*mc
    assert r_gp(r) == pytest.approx(np.mean(np.arange(4 * mc + 1, 5 * mc + 1)))
    r2 = np.concatenate([np.full(mc, 100.0), r])  # earlier iterations do not count
    assert r_gp(r2) == pytest.approx(r_gp(r))
    with pytest.raises(ValueError):
        r_gp(np.ones(4 * mc))


def test_weights_and_selectable_thesis_betas(tmp_path):
    assert load_weights("thesis").beta == THESIS_BETA
    assert load_weights(None).beta == CALIBRATED_BETA
    f = tmp_path / "w.json"
    f.write_text(json.dumps({"beta": [1, 2, 3, 4, 5]}))
    assert load_weights(str(f)).beta == (1, 2, 3, 4, 5)
    with pytest.raises(ValueError):
        load_weights(str(tmp_path / "missing.json"))
    assert RewardWeights().alpha == ALPHA == (5.0, -0.2, -0.5, -1.0, -0.5)


def test_beta_rule_brings_terms_into_a_decade_below_one():
    for m in (3.7e-5, 1e-4, 0.0006, 1.63, 99.0):
        assert 0.1 < beta_for(m) * m <= 1.0


def test_logged_total_equals_weighted_sum_of_logged_terms_exactly(scored, tmp_path):
    run = scored("ripple", (4,))
    path = logs.write_columns(
        tmp_path / "log.csv", __import__("hexagait.sim.episode").sim.episode.log_columns(run, 0.005)
    )
    cols = logs.read_columns(path)
    w = np.stack([cols[f"w_{name}"] for name in TERM_NAMES], 1)
    raw = np.stack([cols[f"r_{name}"] for name in TERM_NAMES], 1)
    assert (cols["r"] == total_reward(w)).all()
    assert (w == weighted_terms(raw, run.weights)).all()
    assert (w == raw * run.weights.weights).all()
    assert r_gp(cols["r"]) == run.r_gp


def test_calibration_reproduces_the_shipped_betas_and_all_reference_gaits_score_positive():
    cal = calibrate()
    assert tuple(cal["beta"]) == CALIBRATED_BETA
    for gait in ("tripod", "ripple", "wave"):
        assert cal["r_gp"][gait] > 0, gait


def test_reference_gaits_rank_by_speed(scored):
    r = {g: scored(g).r_gp for g in ("tripod", "ripple", "wave")}
    assert r["tripod"] > r["ripple"] > 0 and r["tripod"] > r["wave"] > 0


def assert_terms_add_up(terms, r):
    """The JSON's ``reward_terms``: the five names in order r1..r5, adding up to r_GP."""
    assert tuple(terms) == TERM_NAMES
    assert abs(sum(terms.values()) - r) < 1e-9


def test_term_contributions_add_up_to_r_gp(scored):
    for gait, amp in (("tripod", ()), ("wave", (4,))):
        result = scored(gait, amp)
        terms = term_contributions(result.weighted)
        assert_terms_add_up(terms, result.r_gp)
        assert terms["forward"] > 0 > terms["effort"]  # speed earns, torque costs
        # each is r_GP of its own weighted term
        assert terms["heading"] == r_gp(result.weighted[:, 3])
    rng = np.random.default_rng(0)
    w = rng.normal(0, 50, (2000, 5))
    assert_terms_add_up(term_contributions(w), r_gp(total_reward(w)))
