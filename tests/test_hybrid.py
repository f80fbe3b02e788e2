"""Rules + IT&E (issue 22, item 5): the rule method's gait enters M-BOA's Gaussian process."""

import math

import numpy as np
import pytest
from conftest import run_tiny_study, tiny_study_config
from test_study_ite import write_tiny_map

from hexagait.methods.ite import mboa
from hexagait.methods.ite.hybrid import ENTRIES, run_hybrid
from hexagait.methods.ite.map_file import read_map
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.condition import Condition
from hexagait.study import METHODS, read_record, read_results
from hexagait.study.files import record_file


def _state(n=40, seed=1):
    rng = np.random.default_rng(seed)
    return mboa.initial_state(rng.uniform(0, 1, (n, 6)), rng.uniform(0.2, 1.0, n))


def test_an_observation_off_the_map_moves_the_posterior_there_to_its_value():
    state = _state()
    p = state.params
    x = (0.5, 0.9, 0.1, 0.3, 0.7, 0.2)  # not an elite's
    prior = mboa.prior_at(state, x)
    nearest = int(np.argmin(((state.descriptors - np.array(x)) ** 2).sum(1)))
    assert prior == state.prior[nearest]  # the map's value at the nearest elite
    value = prior - 0.6
    new, metrics = mboa.observe(state, x, value)
    mu, sigma = mboa.predict_at(new, x)
    # one observation: the mean moves to the value up to the noise's share of the residual
    shrink = p.noise / (p.variance + p.noise)
    assert abs(mu - value) == pytest.approx(shrink * abs(value - prior), rel=1e-9)
    assert sigma == pytest.approx(math.sqrt(p.variance * shrink), rel=1e-9)
    # it pulls the map's elites near it, and leaves the state it came from unchanged
    before, _ = mboa.posterior(state)
    after, _ = mboa.posterior(new)
    assert after[nearest] < before[nearest] and state.off_map == ()
    assert metrics.index == -1 and metrics.best_observed == value
    # measured while walking: no trial; walked as one: a trial
    assert new.trials == 0 and mboa.observe(state, x, value, trial=True)[0].trials == 1


def test_a_good_enough_observation_stops_mboa_before_any_trial():
    state = _state()
    best = float(state.prior.max())
    new, metrics = mboa.observe(state, tuple(state.descriptors[0] + 0.01), 2 * best)
    assert metrics.stop == "target" and mboa.stop_reason(new) == "target" and new.trials == 0
    # a guiding observation moves the GP just as much but leaves the stop to the trials
    guided, metrics = mboa.observe(state, tuple(state.descriptors[0] + 0.01), 2 * best, stops=False)
    assert metrics.stop is None and mboa.stop_reason(guided) is None
    assert np.array_equal(mboa.posterior(guided)[0], mboa.posterior(new)[0])
    j, guided = mboa.ask(guided)
    after, metrics = mboa.tell(guided, j, 0.95 * metrics.max_predicted)
    assert metrics.stop == "target"  # a trial that meets the test ends it


def test_the_hybrid_is_appended_after_the_older_methods():
    """The registry's order is the seed order: a method is appended, never inserted, so every
    older method's runs keep their seeds."""
    assert list(METHODS)[:5] == ["adapt", "miguel", "evolve", "ite", "ite+rules"]


@pytest.fixture(scope="module")
def tiny_map(tmp_path_factory):
    return write_tiny_map(tmp_path_factory.mktemp("map") / "map.csv")


@pytest.mark.parametrize("entry", ENTRIES)
def test_the_rule_gait_is_in_the_gp_at_its_measured_behaviour(entry, tiny_map):
    """Its observed r_GP and duty factors are what the GP holds: the posterior there equals
    the observation within the noise; as a trial it is trial 1."""
    from hexagait.methods.adapt import AdaptParams

    bmap = read_map(tiny_map)
    params = IteParams(max_trials=2)
    s, history, episode = run_hybrid(
        bmap, Condition.of((4,)), 7, None, params, AdaptParams(max_cycles=9), entry
    )
    rules = s["rules"]
    assert rules["entry"] == entry and episode.r_gp == rules["r_gp"]
    if entry != "trial":  # the adapt run's own r_GP, zero trials
        assert rules["r_gp"] == rules["adapt_r_gp"] and s["known"][0]["trial"] == 0
        assert s["trials"] == len(history)
    else:
        assert history[0]["map_row"] == -1 and history[0]["r_gp"] == rules["r_gp"]
    # replay the observations: the posterior at the rule gait's behaviour is its value
    scale = float(bmap.r_gp.max())
    state = mboa.initial_state(bmap.duty, bmap.r_gp / scale, params)
    state, _ = mboa.observe(state, rules["duty"], rules["r_gp"] / scale, entry == "trial")
    mu, _ = mboa.predict_at(state, rules["duty"])
    prior = mboa.prior_at(state, rules["duty"])
    resid = abs(rules["r_gp"] / scale - prior)
    assert abs(mu - rules["r_gp"] / scale) <= params.noise / (1 + params.noise) * resid + 1e-12
    best = max(h["r_gp"] for h in (*history, *s.get("known", ())) if h["r_gp"] is not None)
    assert s["r_gp"] == best  # the answer is the best of the rule gait and the trials


@pytest.fixture(scope="module")
def hybrid_study(tiny_map, tmp_path_factory):
    out = tmp_path_factory.mktemp("hybrid-study")
    config = tiny_study_config(
        runs=2, methods=("adapt", "ite", "ite+rules"), maps=(tiny_map,), ite=IteParams(max_trials=3)
    )
    run_tiny_study(config, out)
    return out, config


def test_in_the_study_each_hybrid_run_starts_from_the_rule_methods_run(hybrid_study):
    out, _ = hybrid_study
    rows = read_results(out / "results.csv")
    adapt = {r.run: r for r in rows if r.method == "adapt"}
    hybrid = [r for r in rows if r.method == "ite+rules"]
    assert len(hybrid) == 2
    for r in hybrid:
        assert r.seed == adapt[r.run].seed  # paired: the same run of the rule method
        s = read_record(record_file(out, f"ite+rules-leg4-run{r.run:02d}"))["summary"]
        assert s["rules"]["adapt_r_gp"] == adapt[r.run].r_gp
        assert r.r_gp >= adapt[r.run].r_gp and r.trials == s["trials"]
        assert np.isnan(r.phases[4]) and r.phases[3] == 0.0


def test_within_a_budget_each_run_keeps_its_best_gait_so_far(hybrid_study):
    from hexagait.study import files
    from hexagait.study.budgets import budget_pairs, reached

    out, _ = hybrid_study
    study = files.load_study(out)
    rules = reached(study, (4,), "adapt", 0)
    assert (reached(study, (4,), "adapt", 5) == rules).all()  # it tries nothing
    ite = [reached(study, (4,), "ite", k) for k in (1, 2, 3)]
    hybrid = [reached(study, (4,), "ite+rules", k) for k in (0, 1, 2, 3)]
    assert (np.diff(ite, axis=0) >= 0).all() and (np.diff(hybrid, axis=0) >= 0).all()
    assert (hybrid[0] == rules).all()  # observed at zero trials: the rule run's own r_GP
    final = [r.r_gp for r in study.select((4,), "ite+rules")]
    assert list(hybrid[-1]) == final  # at its cap the budget's answer is the run's row
    pairs = budget_pairs(out, (1, 3))
    assert [(t.x, t.y) for t in pairs] == [
        ("ite+rules@1", "adapt"),
        ("ite+rules@1", "ite@1"),
        ("ite+rules@3", "adapt"),
        ("ite+rules@3", "ite@3"),
    ]
    assert all(t.p_holm >= t.comparison.p and t.n_x == 2 for t in pairs)


def test_ite_report_adds_the_hybrids_budget_table(hybrid_study):
    import json

    from click.testing import CliRunner

    from hexagait.cli import main

    out, _ = hybrid_study
    result = CliRunner().invoke(main, ["ite-report", str(out)])
    assert result.exit_code == 0, result.output
    assert "### Rules + IT&E against each alone within 1, 3, 5 trials" in result.output
    assert "| 4 | 5 |" in result.output  # leg 4 at the 5-trial budget
    data = json.loads(CliRunner().invoke(main, ["ite-report", str(out), "--json"]).output)
    assert [(h["hybrid"], h["alone"]) for h in data["hybrid"]][:2] == [
        ("ite+rules@1", "adapt"),
        ("ite+rules@1", "ite@1"),
    ]


def test_the_entry_is_in_the_hybrids_identity(hybrid_study, tmp_path):
    import shutil
    from dataclasses import replace

    out, config = hybrid_study
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    with pytest.raises(ValueError, match="entry"):
        run_tiny_study(replace(config, hybrid_entry="trial"), copy, resume=True)


def test_the_trials_figure_draws_the_hybrid_from_zero_trials(hybrid_study, tmp_path):
    from hexagait.figures.trials import fig_trials
    from hexagait.study import files

    out, _ = hybrid_study
    study = files.load_study(out)
    adapt = [r.r_gp for r in study.select((4,), "adapt")]
    hybrid = study.hybrid_histories[(4,)]
    assert [h[0] for h in hybrid] == adapt  # trial 0: the rule gait's own run
    assert [len(h) - 1 for h in hybrid] == [r.trials for r in study.select((4,), "ite+rules")]
    assert fig_trials(study, tmp_path).stat().st_size > 0
