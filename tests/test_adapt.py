import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from test_reward import assert_terms_add_up

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.methods.adapt import (
    AdaptParams,
    AdaptState,
    _lif,
    amputation_iteration,
    dead_zone,
    run_adapt,
    simulate_rhythm,
    step,
    swing_rate,
    validate,
)
from hexagait.model.condition import Condition
from hexagait.model.rhythm import DT, ITERATIONS_PER_MC, TRIPOD, P, ominus
from hexagait.model.rules import relations
from hexagait.sim.config import SimConfig
from hexagait.sim.episode import Setup

N = ITERATIONS_PER_MC
PARAMS = AdaptParams()


def test_dead_zone_eq_17():
    assert list(dead_zone(np.array([-0.2, -0.05, 0.0, 0.09, 0.1, 0.5]), 0.1)) == [
        -0.2,
        0.0,
        0.0,
        0.0,
        0.1,
        0.5,
    ]


def test_lif_neuron_fires_at_one_and_resets_below_zero():
    c, fired = _lif(1.0, 0.0, PARAMS)
    assert fired and c == pytest.approx(-100 * DT / P)
    c, fired = _lif(0.5, 8.0, PARAMS)  # integrates towards its input
    assert not fired and c == pytest.approx(0.5 + DT * (8.0 - 0.5))


def test_over_safe_neuron_integrates_its_own_potential_not_the_violation_one():
    """eq. 21 prints c_v(t) on the right-hand side; the over-safe neuron must use c_o."""
    rel = relations([4])
    state = AdaptState.walking(TRIPOD, 0.5)
    state = AdaptState(state.phases, state.swing, state.s_sw, state.v_s, state.v_e, 0.7, 0.0)
    new, info = step(state, 0.5, rel, PARAMS)
    expected = 0.0 + DT * (PARAMS.eta_o * float(info.oss) - 0.0)
    assert new.c_o == pytest.approx(expected)


def _fire_and_follow(c_v: float, c_o: float, swing: float, iters: int = 40):
    """Swing duration after a neuron fires with no further input (eqs. 20-22)."""
    z = np.zeros(6)
    s = AdaptState(TRIPOD.array, swing, z.astype(bool), z, z, c_v, c_o)
    changes = []
    for _ in range(iters):
        rate = swing_rate(s, PARAMS)
        changes.append(rate)
        cv, _ = _lif(s.c_v, 0.0, PARAMS)
        co, _ = _lif(s.c_o, 0.0, PARAMS)
        s = AdaptState(s.phases, s.swing + DT * rate, s.s_sw, z, z, cv, co)
    return s.swing, np.array(changes)


def test_firing_drives_the_swing_duration_during_the_refractory_dip():
    theta = PARAMS.theta
    # As printed, eq. 22 asks for c_v < -0.8, but the reset depth is only -theta = -0.45:
    assert -theta > -0.8
    # Our reading: the change acts while the potential is below -0.8 * theta, right after firing.
    swing, rates = _fire_and_follow(c_v=1.0, c_o=0.0, swing=2.5)
    active = np.flatnonzero(rates < 0)
    steps = math.ceil(math.log(1 / 0.8) / DT)  # c = -theta * exp(-t) stays below -0.8 theta
    assert 1 <= len(active) <= steps + 1 and active[0] == 1  # the iteration after firing
    assert swing < 2.5 and swing == pytest.approx(2.5 * math.exp(-len(active) * DT / 8), rel=1e-3)
    # an over-safe firing lengthens the swing, but only while the violation neuron is near 0
    longer, rates = _fire_and_follow(c_v=0.0, c_o=1.0, swing=2.0)
    assert longer > 2.0 and (rates >= 0).all()
    blocked, _ = _fire_and_follow(c_v=0.3, c_o=1.0, swing=2.0)
    assert blocked == 2.0


def test_new_contralateral_partners_start_in_phase_and_the_tie_is_broken():
    """Losing leg 0 from the tripod: legs 1 and 4 become partners while both start at 0."""
    assert TRIPOD.phases[1] == TRIPOD.phases[4] == 0.0
    rel = relations([0])
    assert rel.contralateral[1] == 4
    state = AdaptState.walking(TRIPOD, 1.0)
    new, _ = step(state, 1.0, rel, PARAMS)
    d1, d4 = ominus(new.phases[1], 0.0), ominus(new.phases[4], 0.0)
    assert d1 > 0 > d4  # updated one after the other, they move apart instead of together


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_new_contralateral_partners_end_in_antiphase(seed):
    at = amputation_iteration(np.random.default_rng(seed), PARAMS)
    for leg, pairs in ((0, [(1, 4), (2, 3)]), (2, [(3, 4), (0, 1)])):
        run = simulate_rhythm([leg], at, PARAMS)
        phases, _ = run.final_rhythm()
        for a, b in pairs:
            assert abs(abs(ominus(phases[a], phases[b])) - math.pi) <= PARAMS.eps2 + 0.02


@pytest.mark.parametrize("leg", [4, 2])
def test_losing_a_middle_or_hind_leg_mostly_settles_on_a_rule_abiding_rhythm(leg):
    rel = relations([leg])
    settled = 0
    for seed in range(6):
        at = amputation_iteration(np.random.default_rng(seed), PARAMS)
        run = simulate_rhythm([leg], at, PARAMS)
        _, swing = run.final_rhythm()
        assert swing < 0.75 * math.pi  # well below the tripod's pi, towards 2pi/3
        if not run.settled:
            continue
        settled += 1
        assert run.cycles < PARAMS.max_cycles and swing > 0.55 * math.pi
        s = run.s_sw[run.n - 5 * N :]
        for a, b in rel.conflict_pairs():
            assert (s[:, a] & s[:, b]).mean() < 0.03, (seed, a, b)
        support = ((~s) & rel.functional).sum(axis=1)
        assert (support >= 3).mean() > 0.97
    assert settled >= 4  # most seeds


def test_losing_the_front_leg_shortens_the_swing_and_mostly_settles():
    settled, swings = 0, []
    for seed in range(4):
        at = amputation_iteration(np.random.default_rng(seed), PARAMS)
        run = simulate_rhythm([0], at, PARAMS)
        settled += run.settled
        swings.append(run.final_rhythm()[1])
    assert settled >= 3 and max(swings) < 0.75 * math.pi


def test_outcome_does_not_depend_on_the_instant_of_amputation():
    swings, lengths = [], []
    for k in np.linspace(2 * N, 3 * N - 1, 6).astype(int):
        run = simulate_rhythm([4], int(k), PARAMS)
        assert run.settled
        swings.append(run.final_rhythm()[1])
        lengths.append(run.adaptation_cycles)
    assert np.ptp(swings) < 0.15


def test_amputation_instant_is_uniform_within_mc_3():
    ks = [amputation_iteration(np.random.default_rng(s), PARAMS) for s in range(200)]
    assert min(ks) >= 2 * N and max(ks) < 3 * N and len(set(ks)) > 100


def test_validation():
    with pytest.raises(ValueError, match="at least one"):
        validate(Condition(), PARAMS)
    with pytest.raises(ValueError, match="^max_cycles: "):
        validate(Condition.of([0]), AdaptParams(max_cycles=6))
    with pytest.raises(ValueError):
        validate(Condition.of([0, 4]), PARAMS)


def test_the_method_reads_no_sensor():
    """Changing the ground changes the walk but not a single number of the rhythm."""
    params = AdaptParams(max_cycles=9)
    a, _ = run_adapt(Condition.of([4]), 5, Setup(), params)
    b, _ = run_adapt(Condition.of([4]), 5, Setup(sim=SimConfig(ground_friction=0.5)), params)
    for field in ("phases", "swing", "s_sw"):
        assert np.array_equal(getattr(a.trajectory, field), getattr(b.trajectory, field))
    assert not np.array_equal(a.recording.position, b.recording.position)


def test_adapt_cli_json_and_identical_logs(tmp_path):
    runner = CliRunner()
    outs = []
    for name in ("a", "b"):
        out = tmp_path / name
        r = runner.invoke(
            main,
            [
                "adapt",
                "--leg",
                "4",
                "--seed",
                "3",
                "--max-cycles",
                "10",
                "--json",
                "--out",
                str(out),
                "--no-plot",
            ],
        )
        assert r.exit_code == 0, r.stderr
        outs.append((json.loads(r.stdout), out))
    data, out = outs[0]
    for key in (
        "r_gp",
        "phases",
        "swing",
        "amputated",
        "cycles",
        "seed",
        "amputation_phase",
        "adaptation_cycles",
        "settled",
    ):
        assert key in data
    assert data["phases"][4] is None and data["amputated"] == [4] and data["cycles"] == 10
    assert_terms_add_up(data["reward_terms"], data["r_gp"])
    assert 0 <= data["amputation_phase"] < P
    assert (out / "log.csv").read_bytes() == (outs[1][1] / "log.csv").read_bytes()
    assert (out / "log.json").read_bytes() == (outs[1][1] / "log.json").read_bytes()
    cols = logs.read_columns(out / "log.csv")
    for col in (
        "phi1",
        "swing",
        "sw1",
        "viol1",
        "oss",
        "vs1",
        "ve1",
        "c_v",
        "c_o",
        "x",
        "yaw",
        "r",
    ):
        assert col in cols
    # the amputated leg is lifted and marked from the amputation on
    k = int(np.argmax(cols["adapting"] > 0))
    assert cols["amp4"][k:].all() and not cols["amp4"][:k].any()


def test_adapt_cli_refuses_bad_input():
    r = CliRunner().invoke(main, ["adapt"])
    assert r.exit_code == 2 and "at least one" in r.stderr and r.stdout == ""


@pytest.mark.parametrize("leg", [4, 0])
def test_mirrored_amputations_adapt_as_mirror_images(leg):
    """Losing the right leg instead of the left one gives the mirror-image rhythm.

    The tripod's mirror image is the tripod half a cycle later, so the mirrored run loses its
    leg 111 iterations later in the cycle.
    """
    from hexagait.model.legs import MIRROR

    k = 2 * N + 61
    left = simulate_rhythm([leg], k, PARAMS)
    right = simulate_rhythm([MIRROR[leg]], k + N // 2, PARAMS)
    assert left.settled and right.settled
    pl, sl = left.final_rhythm()
    pr, sr = right.final_rhythm()
    assert sr == pytest.approx(sl, abs=1e-9)
    for i in range(6):
        if i != leg:
            assert ominus(pr[MIRROR[i]], pl[i] + math.pi) == pytest.approx(0.0, abs=1e-9)


def test_half_cycle_differences_wrap_the_same_way_wherever_the_cycle_is_cut():
    assert ominus(0.0, math.pi) == ominus(math.pi, 0.0) == pytest.approx(math.pi)
    assert ominus(1.0, 1.0 + math.pi) == pytest.approx(math.pi)


def test_both_hind_legs_lost_aligns_to_a_functional_leg(tmp_path):
    from hexagait.model.legs import reference_leg

    args = ["adapt", "--leg", "2", "--leg", "3", "--max-cycles", "8", "--no-plot", "--json"]
    r = CliRunner().invoke(main, [*args, "--out", str(tmp_path)])
    assert r.exit_code in (0, 3), r.stderr
    data = json.loads(r.stdout)
    ref = reference_leg((2, 3))
    assert ref == 5 and data["phases_aligned"][ref] == 0.0
    assert data["phases_aligned"][2] is None and data["phases_aligned"][3] is None
    assert all(math.isfinite(data["phases_aligned"][leg]) for leg in (0, 1, 4, 5))
