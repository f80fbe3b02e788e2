"""The diagnosis study's delay sweep and end-to-end comparison, and its executors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexagait.infra import make_executor
from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.adapt_detect import run_told_late
from hexagait.model.condition import Condition
from hexagait.model.damage import Damage
from hexagait.model.rhythm import ITERATIONS_PER_MC
from hexagait.study.diagnosis import (
    DelayCase,
    DiagnosisStudyConfig,
    EndToEndCase,
    delay_table,
    end_to_end_table,
    markdown,
    run_diagnosis_study,
    tables,
)

SHORT = AdaptParams(max_cycles=14)
LOST0 = Condition(Damage.parse(["lost:0"]))


def test_told_late_by_nothing_is_the_told_method():
    """Delay 0: the body lifts the leg as the told controller does, at the same instant."""
    told, data = run_adapt(LOST0, 3, params=SHORT)
    late, late_data = run_told_late(LOST0, 3, 0, params=SHORT)
    assert late.r_gp == told.r_gp
    np.testing.assert_array_equal(late.recording.position, told.recording.position)
    assert late_data["told_iteration"] == data["amputation_iteration"]


def test_told_late_the_controller_walks_on_until_told_and_the_body_lifts_the_leg():
    """Told a MC late: the strike's instant is the protocol's, the rules adapt from the
    telling on (none of their state moves before), and the lost leg is lifted from the
    strike whatever the controller commanded."""
    _, at_once = run_told_late(LOST0, 3, 0, params=SHORT)
    result, data = run_told_late(LOST0, 3, ITERATIONS_PER_MC, params=SHORT)
    strike = at_once["strike_iteration"]
    assert data["strike_iteration"] == strike
    assert data["told_iteration"] == strike + ITERATIONS_PER_MC
    adapting = result.extra_columns["adapting"]
    assert not adapting[: data["told_iteration"]].any() and adapting[data["told_iteration"]]
    played = result.recording.targets[strike + 1 : data["told_iteration"], 0:3]
    assert np.ptp(played, axis=0).max() < 1e-9  # the lost leg holds its pose


@pytest.mark.parametrize("delay", [-1, 14 * ITERATIONS_PER_MC])
def test_a_delay_outside_the_run_is_refused_naming_delay(delay):
    with pytest.raises(ValueError, match="delay"):
        run_told_late(LOST0, 3, delay, params=SHORT)


def test_unknown_grounds_are_refused_naming_the_valid_ones():
    with pytest.raises(ValueError, match="grounds: unknown.*flat"):
        DiagnosisStudyConfig(grounds=("moon",))


def test_the_cases_of_a_study_are_the_same_records_on_two_workers_as_inline(tmp_path):
    """Each case is a pure function of itself: two local workers write the inline run's
    records byte for byte (the delay sweep's, the end-to-end runs', a lost leg's)."""
    config = DiagnosisStudyConfig(
        legs=(1,),
        lost_seeds=1,
        graded=(),
        graded_seeds=0,
        adapt_walk=False,
        delay_seeds=1,
        delays_mc=(0.0, 0.5),
        e2e_seeds=1,
        e2e=("weak:1=0.5",),
        grounds=(),
    )
    names = [c.name for c in config.cases()]
    assert sum(n.startswith("delay-") for n in names) == 6  # three thesis scenarios x 2
    assert sum(n.startswith("e2e-") for n in names) == 2
    inline = run_diagnosis_study(tmp_path / "a", config, executor=make_executor("inline"))
    with make_executor("local", 2) as pool:
        local = run_diagnosis_study(tmp_path / "b", config, executor=pool)
    assert local == inline
    for name in names:
        a = (tmp_path / "a" / "cases" / f"{name}.json").read_bytes()
        assert (tmp_path / "b" / "cases" / f"{name}.json").read_bytes() == a


def _delay(leg, delay, r_gp, distance=0.5, status="ok"):
    return {
        "type": "delay",
        "leg": leg,
        "delay_mc": delay,
        "r_gp": r_gp,
        "transient_distance_m": distance,
        "status": status,
    }


def test_the_delay_table_tests_each_delay_against_telling_at_once_with_holm():
    """A delay whose every run scores below telling at once is 'below' after Holm; one that
    scores the same is not settled; the tip-overs are counted; the tables are JSON."""
    at_once = [_delay(0, 0.0, 1500.0 + i) for i in range(20)]
    same = [_delay(0, 0.5, 1500.5 + i) for i in range(20)]
    worse = [_delay(0, 5.0, 900.0 + i, 0.1, "tipped_over" if i < 3 else "ok") for i in range(20)]
    rows = {r["delay_mc"]: r for r in delay_table(at_once + same + worse)}
    assert "r_gp_vs_at_once" not in rows[0.0]
    assert rows[0.5]["r_gp_vs_at_once"]["verdict"] == "not settled"
    assert rows[5.0]["r_gp_vs_at_once"]["verdict"] == "below"
    assert rows[5.0]["transient_distance_m_vs_at_once"]["verdict"] == "below"
    assert rows[5.0]["tipped"] == 3
    # Holm over the two comparisons of each measure: the larger raw p is never made smaller
    p = [rows[d]["r_gp_vs_at_once"] for d in (0.5, 5.0)]
    assert all(e["p_holm"] >= e["p"] for e in p)
    t = tables(at_once + same + worse)
    json.dumps(t, allow_nan=False)
    assert "| 0 | 5 | 20 |" in markdown(t)


def test_the_end_to_end_table_pairs_told_and_untold_and_counts_the_named_injury():
    told = [
        {
            "type": "end_to_end",
            "truth": "weak:1=0.5",
            "told": True,
            "diagnosed": None,
            "r_gp": 2000.0 + i,
            "status": "ok",
        }
        for i in range(10)
    ]
    untold = [
        {
            "type": "end_to_end",
            "truth": "weak:1=0.5",
            "told": False,
            "diagnosed": "weak:1=0.41" if i else "slow:1=0.4",
            "r_gp": 2000.0 + i,
            "status": "ok",
        }
        for i in range(10)
    ]
    (row,) = end_to_end_table(told + untold)
    assert row["named"] == 9 and row["n_told"] == row["n_untold"] == 10
    assert row["untold_vs_told"]["verdict"] == "not settled"
    assert row["untold_vs_told"]["a12"]["point"] == pytest.approx(0.5)
    text = markdown(tables(told + untold))
    assert "| weak:1=0.5 | 10 |" in text and "| 9/10 |" in text


def test_case_names_say_what_they_are():
    assert DelayCase(4, 0.5, 2).name == "delay-leg4-0.5mc-seed2"
    assert DelayCase(4, 0.5, 2).delay == round(0.5 * ITERATIONS_PER_MC)
    assert EndToEndCase("weak:1=0.5", 3, False).name.endswith("-detect-seed3")


def test_each_detector_averages_over_its_own_window_which_the_ring_must_hold():
    """Coarse one MC (a lost leg's latency), fine 1.5 and contact 2 MCs (a stray step on a
    bump or riser weighs less); a window longer than the ring of past anomalies is refused
    naming the parameter."""
    from hexagait.methods.diagnosis.diagnoser import RING, DiagnoserParams

    windows = DiagnoserParams().windows()
    assert windows.tolist() == [ITERATIONS_PER_MC, 333, 2 * ITERATIONS_PER_MC]
    assert windows.max() <= RING
    with pytest.raises(ValueError, match="fine_window"):
        DiagnoserParams(fine_window=3.5)
