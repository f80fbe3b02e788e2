"""The pure parts behind the figures (``hexagait.analysis``): rule-expected maps, the
measured maps' kernel mean, paths, the final gait cycle and the statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexagait.analysis import expected
from hexagait.analysis.maps import MAP_CELLS, measured_samples, pair_points, smoothed_map
from hexagait.analysis.paths import final_cycle, forward_path, thinning, worst_median_best
from hexagait.analysis.stats import correlation, generation_stats, normal_pdf
from hexagait.figures.gaits import pick_runs
from hexagait.model.rhythm import ITERATIONS_PER_MC, P
from hexagait.model.scenario import Scenario
from hexagait.study import files


# -- expected maps ------------------------------------------------------------------------------
def test_expected_hand_worked_values():
    pi = math.pi
    # leg 2 lost, (0, 4): off(0, 4) = pi, off(4, 3) = pi, off(0, 3) = 0 all met
    assert expected.expected_value(2, (0, 4), 0.0, pi) == pytest.approx(1.0)
    # swapped, only off(0, 4) = pi is met; the other two miss by pi
    assert expected.expected_value(2, (0, 4), pi, 0.0) == pytest.approx(1 / 3)
    # leg 0 lost, (1, 5): offsets are unsigned, so phi_5 = 4pi/3 is as good as 2pi/3
    assert expected.expected_value(0, (1, 5), 2 * pi / 3, 4 * pi / 3) == pytest.approx(1.0)
    # leg 0 lost, (4, 5) at phi_4 = 0, phi_5 = 2pi/3: off(4, 5) = 0 misses by 2pi/3
    assert expected.expected_value(0, (4, 5), 0.0, 2 * pi / 3) == pytest.approx(7 / 9)
    # leg 4 lost, (0, 2): phi_0 ~ 0 (the paragraph before B.2's "phi_0 ~ pi")
    assert expected.expected_value(4, (0, 2), 0.0, pi) == pytest.approx(1.0)
    half = expected.Corollary(0, 1, pi).closeness({0: np.array(0.0), 1: np.array(pi / 2)})
    assert half == pytest.approx(0.5)
    # wrap-around: 0.1 and 2pi - 0.1 are 0.2 apart
    near = expected.Corollary(0, 1, 0.0).closeness({0: np.array(0.1), 1: np.array(P - 0.1)})
    assert near == pytest.approx(1 - 0.2 / pi)


def test_expected_table_covers_the_free_pairs_and_its_contradictions():
    contradictory = {0: {(1, 4), (4, 5)}, 4: {(0, 1), (0, 5), (1, 2)}, 2: {(0, 1), (0, 5)}}
    for lost, table in expected.COROLLARIES.items():
        assert list(table) == Scenario((lost,)).leg_pairs
        for pair, corollaries in table.items():
            assert corollaries
            for c in corollaries:
                assert {c.a, c.b} <= {*pair, 3} and c.a != c.b and 0 <= c.target <= math.pi
            grid, values = expected.expected_map(lost, pair, 361)  # every pi/180
            assert values.min() >= 0 and values.max() <= 1 + 1e-12
            best = values.max()
            assert (best < 1 - 1e-9) == (pair in contradictory[lost]), (lost, pair, best)


def test_expected_refuses_other_scenarios():
    assert not expected.has_expected((1,)) and not expected.has_expected((0, 3))
    with pytest.raises(ValueError, match="0, 4 or 2"):
        expected.expected_value(1, (0, 2), 0.0, 0.0)
    with pytest.raises(ValueError, match="no corollaries"):
        expected.expected_value(0, (2, 1), 0.0, 0.0)


def test_smoothed_map_is_a_local_periodic_mean():
    centres, m = smoothed_map(
        np.array([1.0, 1.0, 4.0]), np.array([1.0, 1.0, 4.0]), np.array([2.0, 4.0, 10.0])
    )
    cell = lambda phi: int(phi / (P / MAP_CELLS))  # noqa: E731
    assert m[cell(1.0), cell(1.0)] == pytest.approx(3.0)  # mean of the two samples there
    assert m[cell(4.0), cell(4.0)] == pytest.approx(10.0, abs=1e-6)
    assert np.isnan(m[cell(1.0), cell(4.0)])  # no sample within three bandwidths
    # a sample just above 0 also covers the cells just below 2pi
    _, w = smoothed_map(np.array([0.02]), np.array([3.0]), np.array([5.0]))
    assert w[cell(3.0), -1] == pytest.approx(5.0)
    assert np.isnan(w[cell(3.0), cell(P / 2)])


def test_paths_start_at_the_origin_heading_forward():
    cols = {"x": np.array([1.0, 2.0, 2.0]), "y": np.array([1.0, 1.0, 2.0])}
    cols["yaw"] = np.zeros(3)
    x, y = forward_path(cols)
    assert x == pytest.approx([0.0, 0.0, -1.0]) and y == pytest.approx([0.0, 1.0, 1.0])
    cols["yaw"] = np.full(3, math.pi / 2)  # already heading along +y: only translated
    x, y = forward_path(cols)
    assert x == pytest.approx([0.0, 1.0, 1.0]) and y == pytest.approx([0.0, 0.0, 1.0])


def test_final_cycle_starts_at_the_reference_legs_last_lift_off():
    n = 3 * ITERATIONS_PER_MC
    cols = {f"sw{leg}": np.zeros(n) for leg in range(6)}
    for start in (50, 50 + ITERATIONS_PER_MC, 50 + 2 * ITERATIONS_PER_MC):
        cols["sw3"][start : start + 30] = 1  # the last lift-off has no whole MC after it
    cols["sw1"][100:120] = 1
    s_sw, phase = final_cycle(cols, (0,))
    assert len(s_sw) == ITERATIONS_PER_MC and phase[0] == 0
    assert s_sw[0, 3] and s_sw[29, 3] and not s_sw[30, 3]
    # with leg 3 lost the reference is leg 2, which never lifts: the last MC as it is
    s_sw, _ = final_cycle(cols, (3,))
    assert not s_sw[:, 1].any() and s_sw[50, 3]


def test_worst_median_best_and_correlation():
    runs = [
        files.Run(
            "adapt",
            (0,),
            i,
            i,
            r,
            "ok" if r == r else "blew_up",
            np.zeros(6),
            1.0,
            0.0,
            0.0,
            1.0,
            5.0,
            0.1,
            None,
        )
        for i, r in enumerate([3.0, math.nan, 1.0, 2.0, 4.0])
    ]
    picks = pick_runs(runs)
    assert [(w, r.r_gp) for w, r in picks] == [("worst", 1.0), ("median", 2.0), ("best", 4.0)]
    assert correlation([1, 2, 3, 4], [2, 4, 6, 8]) == pytest.approx(1.0)
    assert correlation([1, 2, 3, 4], [8, 6, 4, math.nan]) == pytest.approx(-1.0)
    assert math.isnan(correlation([1, 2, 3], [5, 5, 5]))


def test_normal_fit_density():
    x = np.linspace(-50, 50, 200001)
    pdf = normal_pdf(x, 1.5, 4.0)
    assert np.sum(pdf) * (x[1] - x[0]) == pytest.approx(1.0, abs=1e-9)
    assert x[np.argmax(pdf)] == pytest.approx(1.5, abs=1e-3)
    assert normal_pdf(0.0, 2.0, 2.0) == pytest.approx(math.exp(-0.5) / (2 * math.sqrt(2 * math.pi)))


def test_measured_samples_count_each_individual_once_and_align_it():
    ind = {
        "generation": np.array([1, 1, 1, 2]),
        "phi0": np.full(4, np.nan),
        "phi1": np.array([1.0, 2.0, 3.0, 1.0]),
        "phi2": np.array([0.5, 0.5, 0.5, 0.5]),
        "phi3": np.array([1.0, 1.0, 1.0, 1.0]),
        "phi4": np.array([2.0, 2.0, 2.0, 2.0]),
        "phi5": np.array([3.0, 3.0, 3.0, 3.0]),
        "r_gp": np.array([5.0, np.nan, 7.0, 5.0]),
        "elite": np.array([0, 0, 0, 1]),  # the last is the first carried over
        "failed": np.array([0, 1, 0, 0]),
    }
    runs = np.array([[np.nan, 0.1, 0.2, 0.0, 0.3, 0.4]])
    phases, rewards = measured_samples((0,), ind, runs, np.array([9.0]))
    assert rewards.tolist() == [5.0, 7.0, 9.0]
    assert phases[:, 3] == pytest.approx([0.0, 0.0, 0.0])  # the reference leg reads 0
    assert phases[0, 1] == pytest.approx(0.0) and phases[0, 2] == pytest.approx(P - 0.5)
    assert np.isnan(phases[:, 0]).all()
    phases, rewards = measured_samples((0,), None, np.zeros((0, 6)), np.zeros(0))
    assert phases.shape == (0, 6) and rewards.shape == (0,)
    x, y = pair_points(runs, 1, 4)
    assert x.tolist() == [0.1] and y.tolist() == [0.3]
    assert len(pair_points(runs, 0, 4)[0]) == 0  # leg 0 is lost


def test_thinning_keeps_the_ends_and_at_most_about_the_points():
    k = thinning(1000, 300)
    assert k[0] == 0 and k[-1] == 999 and len(k) <= 301 and np.all(np.diff(k) > 0)
    assert thinning(5, 300).tolist() == [0, 1, 2, 3, 4]


def test_worst_median_best_of_plain_values():
    picks = worst_median_best([3.0, math.nan, 1.0, 2.0, 4.0])
    assert picks == [("worst", 2), ("median", 3), ("best", 4)]
    assert worst_median_best([math.nan]) == []


def test_generation_stats_leave_failed_individuals_out():
    ind = {
        "generation": np.array([1, 1, 1, 2, 2, 3]),
        "r_gp": np.array([1.0, 3.0, np.nan, 4.0, 6.0, np.nan]),
    }
    st = generation_stats(ind)
    assert st["generation"].tolist() == [1, 2]  # generation 3 has no scored individual
    assert st["max"].tolist() == [3.0, 6.0] and st["mean"].tolist() == [2.0, 5.0]
    assert st["min"].tolist() == [1.0, 4.0]
