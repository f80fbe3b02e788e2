"""The sensory-feedback competitor: oscillator, load signal, forward model, learners, episodes."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from test_reward import assert_terms_add_up

from hexagait.cli import main
from hexagait.methods.miguel import MiguelParams, derive_rhythm, run_miguel, step
from hexagait.methods.miguel.dynamics import (
    feedback_inputs,
    forward_model,
    initial_state,
    interpolate,
    learner_constants,
    learner_step,
    load_signal,
    measured_load,
    oscillator_period,
    oscillator_step,
    prediction_error,
)
from hexagait.methods.miguel.rhythm import (
    debounce,
    lift_phase,
    oscillator_phase,
    primitive_block,
    primitive_start,
    uniform_phase,
)
from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.legs import N_LEGS
from hexagait.model.primitives import JointMapping
from hexagait.model.rhythm import DT, ITERATIONS_PER_MC, RBF_WINDOW, TRIPOD, GaitRhythm, P
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim.config import SimConfig
from hexagait.sim.episode import Setup

PARAMS = MiguelParams()


@functools.cache
def _run(amputated: tuple[int, ...], seed: int, cycles: int):
    return run_miguel(Condition.of(amputated), seed, cycles)


# -- oscillator ---------------------------------------------------------------------------------
def test_oscillator_period_is_one_mc_for_the_chosen_mi_and_absent_for_mi_zero():
    period = oscillator_period(PARAMS)
    assert period is not None
    assert period * PARAMS.steps_per_cpg == pytest.approx(ITERATIONS_PER_MC, rel=0.01)
    assert oscillator_period(MiguelParams(mi=0.0)) is None
    # a larger MI is faster: the period really is set by MI
    assert oscillator_period(MiguelParams(mi=PARAMS.mi + 0.2)) < period


def test_mi_zero_settles_to_a_fixed_point():
    o = np.tanh(np.array([[0.9, -0.7]]))
    p = MiguelParams(mi=0.0)
    for _ in range(2000):
        o = np.tanh(o @ p.weights.T + p.bias)
    assert np.allclose(np.tanh(o @ p.weights.T + p.bias), o, atol=1e-9)


def test_feedback_inputs_follow_the_tegotae_form():
    a = np.array([[0.3, -1.1]] * N_LEGS)
    alpha = np.linspace(-0.1, 0.1, N_LEGS)
    load = np.full(N_LEGS, 3.0)  # N = (3 + 1) / 2 = 2
    inputs = feedback_inputs(alpha, load, a)
    assert np.allclose(inputs[:, 0], -alpha * 2.0 * math.cos(0.3))
    assert np.allclose(inputs[:, 1], -alpha * 2.0 * math.sin(-1.1))
    assert np.all(feedback_inputs(np.zeros(N_LEGS), load, a) == 0.0)


# -- load signal --------------------------------------------------------------------------------
def test_load_is_pressing_torque_times_three_averaged_with_zeros_before_the_start():
    torque = np.array([-0.5, 0.2, -0.1, 0.0, -1.0, 0.3])  # negative CF torque presses down
    assert np.allclose(measured_load(torque, PARAMS), [1.5, 0.0, 0.3, 0.0, 3.0, 0.0])
    state = initial_state(np.zeros((N_LEGS, 2)), PARAMS)
    sample = np.full(N_LEGS, 0.9)
    state, sig = step(state, sample, np.ones(N_LEGS, bool), PARAMS)
    # first step: mean of (0, 0, 0.9) = 0.3, then 4 * (1.5 * 0.3 - 0.5)
    assert np.allclose(sig.load, 4.0 * (1.5 * 0.3 - 0.5))
    state, sig = step(state, sample, np.ones(N_LEGS, bool), PARAMS)
    state, sig = step(state, sample, np.ones(N_LEGS, bool), PARAMS)
    assert np.allclose(sig.load, 4.0 * (1.5 * 0.9 - 0.5))
    assert np.allclose(load_signal(np.zeros((3, N_LEGS)), PARAMS), -2.0)


# -- forward model and error --------------------------------------------------------------------
def test_forward_model_expects_contact_while_the_cf_output_rises():
    fwd = np.zeros(1)
    for k in range(1, 6):  # rising: fwd -> 1 - 0.5^k
        fwd = forward_model(fwd, np.array([0.1 * k]), np.array([0.1 * (k - 1)]), PARAMS)
        assert fwd[0] == pytest.approx(1.0 - 0.5**k)
    for k in range(1, 6):  # falling: halves every step
        before = fwd[0]
        fwd = forward_model(fwd, np.array([-0.1 * k]), np.array([-0.1 * (k - 1)]), PARAMS)
        assert fwd[0] == pytest.approx(0.5 * before)
    held = forward_model(np.zeros(1), np.array([0.4]), np.array([0.4]), PARAMS)
    assert held[0] == 0.5  # equal counts as rising (G = 1 when sin o2(t) >= sin o2(t-1))


def test_error_is_clipped_load_minus_expectation():
    expected = np.array([0.25, 0.25, 0.25, 0.75])
    load = np.array([-2.0, 0.5, 4.0, 13.0])
    assert np.allclose(prediction_error(load, expected), [-0.25, 0.25, 0.75, 0.25])


# -- learners -----------------------------------------------------------------------------------
@pytest.mark.parametrize("learner", ["rescaled", "original"])
@pytest.mark.parametrize("error", [0.3, -0.45])
def test_constant_error_drives_alpha_to_the_dual_rate_steady_state(error, learner):
    p = MiguelParams(learner=learner)
    c = learner_constants(p)
    slow = fast = np.zeros(2)
    e = np.full(2, error)
    for _ in range(6000):  # 6000 >> 1 / (1 - A_s) = 357 steps
        slow, fast, alpha = learner_step(slow, fast, e, p)
    drive = abs(error) if learner == "rescaled" else error  # the rescaled learner rectifies
    slow_ss = c.b_slow * drive / (1.0 - c.a_slow)
    fast_ss = c.b_fast * drive / (1.0 - c.a_fast)
    assert np.allclose(slow, slow_ss, rtol=1e-6)
    assert np.allclose(fast, fast_ss, rtol=1e-6)
    assert np.allclose(alpha, slow_ss + fast_ss, rtol=1e-6)
    # the rescaling keeps each learner's steady-state gain B / (1 - A)
    assert c.b_slow / (1 - c.a_slow) == pytest.approx(p.b_slow / (1 - p.a_slow), rel=1e-12)
    assert c.b_fast / (1 - c.a_fast) == pytest.approx(p.b_fast / (1 - p.a_fast), rel=1e-12)


def test_rescaled_alpha_stays_in_zero_one_and_the_original_goes_negative():
    e = np.array([-1.0, 1.0])
    slow = fast = np.zeros(2)
    for _ in range(3000):
        slow, fast, alpha = learner_step(slow, fast, e, PARAMS)
    assert np.all(alpha >= 0.0) and np.all(alpha <= 1.0) and alpha[0] == alpha[1]
    big = MiguelParams(b_slow=0.05)  # a gain that would carry alpha past 1
    slow = fast = np.zeros(1)
    for _ in range(3000):
        slow, fast, alpha = learner_step(slow, fast, np.ones(1), big)
    assert alpha[0] == 1.0
    orig = MiguelParams(learner="original")
    slow = fast = np.zeros(1)
    for _ in range(100):
        slow, fast, alpha = learner_step(slow, fast, -np.ones(1), orig)
    assert alpha[0] < 0.0


def test_rescaled_time_constants_per_mc_match_the_originals_at_its_cpg_rate():
    c = learner_constants(PARAMS)
    n_ours = oscillator_period(PARAMS)
    n_orig = oscillator_period(MiguelParams(mi=PARAMS.original_mi))
    # derived, not copied: the original's MI = 0.1 gives about 45 CPG steps per period
    assert n_orig == pytest.approx(44.7, abs=0.3) and n_ours == pytest.approx(12.33, abs=0.05)
    assert c.rate_ratio == pytest.approx(n_orig / n_ours, rel=1e-12)
    for a, a_new in ((PARAMS.a_fast, c.a_fast), (PARAMS.a_slow, c.a_slow)):
        tau_orig = -1.0 / (n_orig * math.log(a))  # gait cycles to decay by 1/e
        tau_ours = -1.0 / (n_ours * math.log(a_new))
        assert tau_ours == pytest.approx(tau_orig, rel=0.05)
    # the literal constants at our rate are 3.6 times slower per MC: the slow one ~29 MCs
    slow_literal = -1.0 / (n_ours * math.log(PARAMS.a_slow))
    assert slow_literal == pytest.approx(29.0, abs=1.0)
    orig = learner_constants(MiguelParams(learner="original"))
    assert (orig.a_slow, orig.b_slow, orig.rectified) == (PARAMS.a_slow, PARAMS.b_slow, False)


def test_fast_learner_adapts_faster_and_forgets_faster_than_the_slow_one():
    p = MiguelParams(learner="original")
    slow = fast = np.zeros(1)
    for _ in range(5):  # a short burst of error
        slow, fast, _ = learner_step(slow, fast, np.ones(1), p)
    # the fast learner is near its steady state already, the slow one has barely started
    assert fast[0] / (p.b_fast / (1 - p.a_fast)) > 0.9
    assert slow[0] / (p.b_slow / (1 - p.a_slow)) < 0.05
    fast_peak, slow_peak = fast[0], slow[0]
    for _ in range(10):  # then none: the fast learner forgets, the slow one remembers
        slow, fast, _ = learner_step(slow, fast, np.zeros(1), p)
    assert fast[0] < 0.01 * fast_peak and slow[0] > 0.95 * slow_peak


def test_bad_learner_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="^learner: "):
        MiguelParams(learner="fast")


# -- commands -----------------------------------------------------------------------------------
def test_commands_average_two_outputs_and_are_interpolated_between_cpg_steps():
    state = initial_state(np.full((N_LEGS, 2), 0.4), PARAMS)
    assert np.allclose(state.command, np.tanh(0.4))  # no earlier output at the start
    before = state.command
    state, _ = step(state, np.zeros(N_LEGS), np.ones(N_LEGS, bool), PARAMS)
    assert np.allclose(state.command, 0.5 * (state.o + state.o_prev))
    block = interpolate(before, state.command, PARAMS.steps_per_cpg)
    assert block.shape == (PARAMS.steps_per_cpg, N_LEGS, 2)
    assert np.allclose(block[-1], state.command)
    steps = np.diff(np.concatenate([before[None], block]), axis=0)
    assert np.allclose(steps, steps[0])  # linear


def test_an_amputated_legs_controller_is_frozen():
    state = initial_state(np.random.default_rng(1).uniform(-1, 1, (N_LEGS, 2)), PARAMS)
    functional = np.ones(N_LEGS, bool)
    functional[2] = False
    new, _ = step(state, np.full(N_LEGS, 1.0), functional, PARAMS)
    assert np.array_equal(new.a[2], state.a[2]) and new.alpha[2] == state.alpha[2]
    assert not np.array_equal(new.a[0], state.a[0])


# -- derived rhythm -----------------------------------------------------------------------------
def test_debounce_drops_bounces_and_scuffs_but_keeps_real_steps():
    lifted = np.zeros((60, 1), bool)
    lifted[10:30] = True  # a swing ...
    lifted[18:20] = False  # ... with a 2-iteration scuff
    lifted[45:47] = True  # a 2-iteration bounce in stance
    out = debounce(lifted, 5)[:, 0]
    assert out[10:30].all() and not out[45:47].any() and not out[:10].any()


def test_derived_rhythm_recovers_a_synthetic_gait():
    n, period, swing = 5 * ITERATIONS_PER_MC, 200.0, 0.4 * P
    t = np.arange(n)
    phase = np.tile((P * t / period)[:, None], (1, N_LEGS))
    starts = np.array(TRIPOD.phases)
    leg_phase = np.mod(P * t[:, None] / period - starts[None, :], P)
    lifted = leg_phase < swing
    r = derive_rhythm(lifted, phase, np.zeros(N_LEGS, bool), 0, n)
    assert r.period == pytest.approx(period, rel=1e-3)
    expected = np.mod(starts - starts[3], P)
    assert np.allclose(np.angle(np.exp(1j * (r.phases - expected))), 0.0, atol=0.05)
    assert np.allclose(r.durations, swing, atol=0.05)
    assert np.all(r.locking > 0.99)


def test_derived_rhythm_of_a_walked_tripod_from_its_feet(scored):
    result = scored("tripod")
    rec = result.recording
    phase = np.tile((P * np.arange(rec.n) / ITERATIONS_PER_MC)[:, None], (1, N_LEGS))
    lifted = debounce(~rec.contacts, PARAMS.min_run)
    r = derive_rhythm(lifted, phase, np.zeros(N_LEGS, bool), 0, rec.n)
    expected = np.mod(np.array(TRIPOD.phases) - TRIPOD.phases[3], P)
    assert np.allclose(np.angle(np.exp(1j * (r.phases - expected))), 0.0, atol=0.35)
    assert np.all(r.locking > 0.9)


def test_reference_moves_to_leg_2_when_leg_3_is_amputated():
    n = 3 * ITERATIONS_PER_MC
    t = np.arange(n)
    phase = np.tile((P * t / ITERATIONS_PER_MC)[:, None], (1, N_LEGS))
    starts = np.linspace(0.0, 5.0, N_LEGS)
    lifted = np.mod(P * t[:, None] / ITERATIONS_PER_MC - starts[None, :], P) < 1.0
    amp = np.zeros(N_LEGS, bool)
    amp[3] = True
    r = derive_rhythm(lifted, phase, amp, 0, n)
    assert r.reference == 2 and r.phases[2] == 0.0 and math.isnan(r.phases[3])


# -- episodes -----------------------------------------------------------------------------------
def test_same_seed_gives_identical_runs_and_another_seed_does_not():
    a, da = run_miguel(Condition.of((4,)), seed=7, cycles=5)
    b, db = run_miguel(Condition.of((4,)), seed=7, cycles=5)
    c, _ = run_miguel(Condition.of((4,)), seed=8, cycles=5)
    assert json.dumps(da) == json.dumps(db)
    assert np.array_equal(a.recording.position, b.recording.position)
    for name, values in a.extra_columns.items():
        assert np.array_equal(values, b.extra_columns[name], equal_nan=True), name
    assert not np.array_equal(a.recording.position, c.recording.position)


def test_intact_robot_walks_forward(scored):
    result, data = _run((), 0, 10)
    assert data["status"] == "ok" and data["r_gp"] is not None
    tripod_speed = scored("tripod").terms[:, 0].sum() / 5
    assert data["speed_m_per_mc"] > 0.25 * tripod_speed
    assert data["distance_m"][0] > 0.5
    # the logged swing indicator is the lifted foot, the derived rhythm covers every leg
    assert np.array_equal(result.trajectory.s_sw, debounce(~result.recording.contacts, 5))
    assert all(p is not None for p in data["phases"]) and data["phases"][3] == 0.0


def test_alpha_adapts_after_amputation():
    result, data = _run((0,), 0, 10)
    assert data["status"] == "ok"
    assert data["alpha"][0] is None and np.isnan(result.extra_columns["alpha0"]).all()
    cols = result.extra_columns
    k = PARAMS.steps_per_cpg
    for leg in range(1, N_LEGS):
        alpha = cols[f"alpha{leg}"][::k]
        err = cols[f"err{leg}"][::k]
        # the weight follows the learners driven by the logged error, step by step
        slow = fast = np.zeros(1)
        for e in err:
            slow, fast, a = learner_step(slow, fast, np.array([e]), PARAMS)
        assert a[0] == pytest.approx(alpha[-1], rel=1e-9, abs=1e-12)
        # and it moved over the run (the fast learner follows the error from step to step)
        assert np.ptp(alpha[len(alpha) // 2 :]) > 1e-3
    # away from its start at 0 on the legs that carry more load after the loss
    assert max(abs(a) for a in data["alpha"][1:]) > 5e-3
    intact_alpha = _run((), 0, 10)[1]["alpha"]
    assert not np.allclose(data["alpha"][1:], intact_alpha[1:], atol=1e-3)


def test_a_run_that_tips_over_is_reported_not_scored():
    touchy = Setup(sim=SimConfig(tip_over_cos=0.999999))  # any tilt at all counts as tipped
    result, data = run_miguel(NO_DAMAGE, 0, 5, touchy)
    assert result.status == data["status"] == "tipped_over"
    assert data["r_gp"] is None and data["speed_m_per_mc"] is None
    assert result.n < 5 * ITERATIONS_PER_MC
    json.dumps(data, allow_nan=False)  # no NaN leaks into the summary


# -- command line -------------------------------------------------------------------------------
def test_cli_json_contract_and_files(tmp_path):
    out = tmp_path / "m"
    r = CliRunner().invoke(
        main, ["miguel", "--leg", "2", "--cycles", "5", "--seed", "3", "--json", "--out", str(out)]
    )
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)
    for key in ("r_gp", "phases", "swing", "amputated", "cycles", "seed", "alpha"):
        assert key in data
    assert data["amputated"] == [2] and data["cycles"] == 5 and data["seed"] == 3
    assert data["phases"][2] is None and data["alpha"][2] is None
    assert_terms_add_up(data["reward_terms"], data["r_gp"])
    assert len(data["swing_durations"]) == N_LEGS and data["swing_durations"][2] is None
    assert sorted(p.name for p in out.iterdir()) == ["log.csv", "log.json"]
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    for col in ("o1_0", "o2_5", "load1", "fwd3", "err4", "fast5", "slow0", "alpha1", "sw0", "r"):
        assert col in header
    sidecar = json.loads((out / "log.json").read_text())
    assert sidecar["config"]["params"]["mi"] == PARAMS.mi
    assert sidecar["config"]["free_period_iterations"] == pytest.approx(222, rel=0.01)


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--leg", "7"), "does not exist"),
        (("--leg", "0", "--leg", "4"), "left side"),
        (("--cycles", "2"), "at least 5"),
        (("--seed", "x"), "--seed"),
    ],
)
def test_cli_bad_input_gets_one_line(args, needle, tmp_path):
    r = CliRunner().invoke(main, ["miguel", *args, "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexagait: error: ") and needle in lines[0]
    assert not (tmp_path / "o").exists()


def test_both_hind_legs_lost_gives_finite_phases_for_every_functional_leg():
    _, data = run_miguel(Condition.of((2, 3)), seed=0, cycles=5)
    assert data["phase_reference_leg"] == 5 and data["phases"][5] == 0.0
    assert data["phases"][2] is None and data["phases"][3] is None
    assert all(math.isfinite(data["phases"][leg]) for leg in (0, 1, 4, 5))
    assert data["swing"] is not None and data["swing"] < P / 2 + 1.0


def _final_alpha_is_non_negative(seeds: range, cycles: int) -> None:
    for leg in (0, 4, 2):
        for seed in seeds:
            _, data = run_miguel(Condition.of((leg,)), seed, cycles)
            alphas = [a for i, a in enumerate(data["alpha"]) if i != leg]
            assert all(a is not None and 0.0 <= a <= 1.0 for a in alphas), (leg, seed, alphas)
            assert data["alpha"][leg] is None


def test_final_alpha_of_every_functional_leg_is_non_negative():
    _final_alpha_is_non_negative(range(1), 10)


@pytest.mark.slow
def test_final_alpha_of_every_functional_leg_is_non_negative_over_five_seeds():
    _final_alpha_is_non_negative(range(5), 25)


# -- the primitives drive -----------------------------------------------------------------------
def test_uniform_phase_advances_evenly_on_the_free_cycle():
    o = np.tanh(np.array([[0.5, -0.5]]))
    none = np.zeros((1, 2))
    for _ in range(300):
        _, o = oscillator_step(o, none, PARAMS)
    raw, even = [], []
    for _ in range(40):
        _, new = oscillator_step(o, none, PARAMS)
        raw.append(
            np.mod(
                oscillator_phase(np.stack([o, new]))[1, 0]
                - oscillator_phase(np.stack([o, new]))[0, 0],
                P,
            )
        )
        even.append(np.mod(uniform_phase(new, PARAMS) - uniform_phase(o, PARAMS), P)[0])
        o = new
    step_ = P / oscillator_period(PARAMS)
    assert np.ptp(raw) > 0.3  # the raw angle does not turn evenly
    assert np.allclose(even, step_, atol=2e-3)


def test_primitives_drive_with_identical_free_oscillators_is_a_fixed_rhythm():
    """alpha = 0 and six identical oscillators: every leg swings together, and the commands
    are the primitives of the fixed rhythm whose swing starts all lie at that phase."""
    p = MiguelParams(drive="primitives", fixed_alpha=0.0)
    o = np.tanh(np.array([[0.5, -0.5]]))
    none = np.zeros((1, 2))
    for _ in range(300):
        _, o = oscillator_step(o, none, p)
    o = np.repeat(o, N_LEGS, axis=0)
    theta = uniform_phase(o, p)
    pstate, first = primitive_start(theta, p)
    # the same rhythm as a fixed one: iteration k is at MC phase k DT, so the swing start
    # phi satisfies lambda_0 = RBF_WINDOW - phi (the neurons fire RBF_WINDOW early)
    lam0 = np.mod(theta[0] - lift_phase(p), P)
    phi = float(np.mod(RBF_WINDOW - lam0 - DT, P))  # iteration -1 is the starting pose
    steps = 3 * 13
    bc, cf, sw = [], [], []
    for _ in range(steps):
        _, o = oscillator_step(o, np.zeros((N_LEGS, 2)), p)
        turn = np.mod(uniform_phase(o, p) - theta + math.pi, P) - math.pi
        b, c, s = primitive_block(pstate, theta, theta + turn, p.steps_per_cpg, p)
        theta = theta + turn
        bc.append(b), cf.append(c), sw.append(s)
    bc, cf, sw = (np.concatenate(x) for x in (bc, cf, sw))
    assert np.all(sw == sw[:, :1]) and np.allclose(bc, bc[:, :1])
    n = len(bc)
    tr = fixed_rhythm(
        GaitRhythm((phi,) * N_LEGS, p.primitive_swing), n, np.zeros(6, bool), JointMapping()
    )
    agree = tr.s_sw[:, 0] == sw[:, 0]
    assert agree.mean() > 0.99  # (measured: every iteration agrees)
    inside = agree & np.roll(agree, 1) & np.roll(agree, -1)
    assert np.max(np.abs(tr.cf[inside, 0] - cf[inside, 0])) < 0.01
    assert np.max(np.abs(tr.bc[inside, 0] - bc[inside, 0])) < 0.01
    assert first.shape == (N_LEGS, 2)


def test_primitives_drive_walks_and_is_refused_with_a_bad_name():
    _, data = run_miguel(Condition.of((4,)), 0, 5, params=MiguelParams(drive="primitives"))
    assert data["status"] == "ok" and data["r_gp"] is not None
    with pytest.raises(ValueError, match="^drive: "):
        MiguelParams(drive="legs")


# -- the alpha sweep ----------------------------------------------------------------------------
def test_alpha_sweep_runs_every_condition_and_seed_and_writes_its_files(tmp_path):
    from hexagait.checks.alpha_sweep import run_alpha_sweep, sweep_conditions

    out = tmp_path / "sweep"
    data = run_alpha_sweep((4,), [0.0, 0.03], [1, 2], cycles=5, learners=("original",), out=out)
    labels = [c["condition"] for c in data["conditions"]]
    assert labels == ["alpha-0", "alpha-0.03", "learned-original"]
    for c in data["conditions"]:
        assert [r["seed"] for r in c["runs"]] == [1, 2]
        rs = [r["r_gp"] for r in c["runs"]]
        assert c["median_r_gp"] == pytest.approx(float(np.median(rs))) and c["failed"] == 0
        for r in c["runs"]:
            assert_terms_add_up(r["reward_terms"], r["r_gp"])
            if c["fixed_alpha"] is not None:  # held: every functional leg has that weight
                assert all(a == c["fixed_alpha"] for a in r["alpha"] if a is not None)
    # each run is exactly the single run with the same options
    _, single = run_miguel(Condition.of((4,)), 2, 5, params=MiguelParams(fixed_alpha=0.03))
    assert data["conditions"][1]["runs"][1]["r_gp"] == single["r_gp"]
    assert (out / "alpha-0.03" / "seed2" / "log.json").is_file()
    assert (out / "learned-original" / "seed1" / "log.csv").is_file()
    assert json.loads((out / "sweep.json").read_text())["summary"] == json.loads(json.dumps(data))
    lines = (out / "sweep.csv").read_text().splitlines()
    assert lines[0].startswith("condition,fixed_alpha,learner,seed,r_gp") and len(lines) == 7
    from hexagait.checks.alpha_sweep import sweep_markdown

    md = sweep_markdown([data])
    assert "| α | leg 4 |" in md and "| learned, original learner |" in md
    with pytest.raises(ValueError, match="`alphas`"):
        sweep_conditions([0.1, 0.1])
    with pytest.raises(ValueError, match="^learners: "):
        sweep_conditions([], ["best"])


def test_sweep_cli_prints_one_json_object_and_a_table(tmp_path):
    args = ["miguel", "--leg", "0", "--fixed-alpha", "0,0.02", "--seeds", "0", "--cycles", "5"]
    r = CliRunner().invoke(
        main, [*args, "--executor", "inline", "--json", "--out", str(tmp_path / "a")]
    )
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)
    assert [c["condition"] for c in data["conditions"]] == [
        "alpha-0",
        "alpha-0.02",
        "learned-rescaled",
    ]
    r = CliRunner().invoke(main, [*args, "--executor", "inline", "--out", str(tmp_path / "b")])
    assert r.exit_code == 0 and "alpha-0.02" in r.stdout and "median r_GP" in r.stdout
    assert (tmp_path / "a" / "sweep.csv").read_bytes() == (
        tmp_path / "b" / "sweep.csv"
    ).read_bytes()
    for bad, needle in (
        (["--seed", "1", "--seeds", "0-2"], "--seeds"),
        (["--seeds", "x"], "--seeds"),
        (["--learner", "rescaled", "--learner", "original"], "--learner"),
        (["--workers", "2"], "--workers"),
    ):
        r = CliRunner().invoke(main, ["miguel", "--leg", "0", *bad])
        assert r.exit_code == 2 and needle in r.stderr and r.stderr.count("\n") == 1, bad


def test_parse_seeds():
    from hexagait.checks.alpha_sweep import parse_seeds

    assert parse_seeds("0-3") == (0, 1, 2, 3) and parse_seeds("5,1-2,2") == (5, 1, 2)
    for bad in ("", "a", "3-1", "-1"):
        with pytest.raises(ValueError, match="^`seeds`: "):
            parse_seeds(bad)
