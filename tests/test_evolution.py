"""The evolution algorithm (thesis Algs. 1-2): its rules, one by one, without simulating;
then small simulated runs for resume after kill -9 and the command line."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import kill_9_when
from test_reward import assert_terms_add_up

from hexagait.cli import main
from hexagait.methods.evolution.optimiser import (
    EvolutionConfig,
    EvolutionState,
    ask,
    crossover_bounds,
    generator,
    initial_state,
    parent_probabilities,
    phases_of,
    ranking,
    state_from_json,
    state_to_json,
    tell,
    wrap,
)
from hexagait.model.condition import Condition
from hexagait.model.rhythm import P

EPS = 1 / 16


def state_with(genes, rewards, generation=1, amputated=(0,), seed=0, **cfg) -> EvolutionState:
    """A state after ``generation`` generations holding these individuals."""
    genes = np.asarray(genes, dtype=float)
    config = EvolutionConfig(population=max(len(genes), 1), **cfg)
    s0 = initial_state(config, amputated, seed)
    return EvolutionState(
        config,
        amputated,
        generation,
        genes,
        np.asarray(rewards, dtype=float),
        np.zeros(len(genes), bool),
        s0.rng_state,
    )


# -- schedules -------------------------------------------------------------------------------
def test_thesis_population_sizes_elites_and_evaluations():
    cfg = EvolutionConfig()
    sizes = cfg.sizes()
    assert len(sizes) == 50
    # n_i = floor(max(n_{i-1} / 1.3, 20)) from n_1 = 200
    assert sizes[:10] == (200, 153, 117, 90, 69, 53, 40, 30, 23, 20)
    assert set(sizes[9:]) == {20}
    # m_best = ceil(0.15 n_{i-1}); 0.15 * 20 is exactly 3 (3.0000000000000004 in floats)
    assert [cfg.elite_count(n) for n in (200, 153, 117, 20)] == [30, 23, 18, 3]
    ev = cfg.evaluations()
    assert ev[:3] == (200, 153 - 30, 117 - 23) and ev[-1] == 20 - 3
    assert sum(ev) == 200 + sum(sizes[g] - cfg.elite_count(sizes[g - 1]) for g in range(1, 50))


def test_floor_is_exact_for_decimal_shrink_factors():
    # 26 / 1.3 is 20.000000000000004 in floats; the decimal 1.3 makes it exactly 20
    assert EvolutionConfig(population=26, min_population=1).next_size(26) == 20
    assert EvolutionConfig(population=13, min_population=1).next_size(13) == 10
    assert EvolutionConfig(population=30, min_population=25).next_size(30) == 25


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"population": 0}, "^population: "),
        ({"min_population": 300}, "^min_population: "),
        ({"generations": 0}, "^generations: "),
        ({"epsilon": 0.0}, "^epsilon: "),
        ({"elite_fraction": 1.5}, "^elite_fraction: "),
        ({"elite_fraction": 1.0}, "places"),  # 200 elites cannot fit into 153 places
        ({"shrink": 0.5}, "^shrink: "),
        ({"swing": 0.1}, "^swing: "),
        ({"sigma": float("nan")}, "^sigma: "),
    ],
)
def test_config_validation(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        EvolutionConfig(**kwargs)


# -- search space ----------------------------------------------------------------------------
def test_fixed_and_free_legs():
    from hexagait.model.legs import free_legs
    from hexagait.model.legs import reference_leg as fixed_leg

    assert fixed_leg((0,)) == 3 and free_legs((0,)) == (1, 2, 4, 5)
    assert fixed_leg((4,)) == 3 and free_legs((4,)) == (0, 1, 2, 5)
    assert fixed_leg((2,)) == 3 and free_legs((2,)) == (0, 1, 4, 5)
    # leg 3 amputated: its mirror, leg 2, is held at 0
    assert fixed_leg((3,)) == 2 and free_legs((3,)) == (0, 1, 4, 5)
    assert fixed_leg((2, 3)) == 5 and free_legs((2, 3)) == (0, 1, 4)
    ph = phases_of(np.array([1.0, 2.0, 3.0, 4.0]), (3,))
    assert ph.tolist() == [1.0, 2.0, 0.0, 0.0, 3.0, 4.0]
    cands = ask(initial_state(EvolutionConfig(population=7, min_population=7), (3,), 1))
    assert cands.genes.shape == (7, 4)


def test_wrap_stays_in_zero_to_p():
    x = np.array([-1e-20, P, -0.5, 7.0, 3.0, -2 * P - 1.0])
    w = wrap(x)
    assert np.all((w >= 0) & (w < P))
    assert w[0] == 0.0 and w[1] == 0.0 and w[4] == 3.0
    assert w[2] == pytest.approx(P - 0.5) and w[3] == pytest.approx(7.0 - P)
    assert w[5] == pytest.approx(P - 1.0)


# -- Alg. 1: the first generation ------------------------------------------------------------
def test_first_generation_is_uniform_and_fully_evaluated():
    s = initial_state(EvolutionConfig(), (0,), 3)
    c = ask(s)
    assert c.generation == 1 and c.genes.shape == (200, 4)
    assert not c.elite.any() and len(c.pending) == 200
    assert np.all((c.genes >= 0) & (c.genes < P))
    # uniform on [0, P): mean P/2, std P/sqrt(12)
    assert abs(c.genes.mean() - P / 2) < 0.15
    assert abs(c.genes.std() - P / math.sqrt(12)) < 0.1


def test_ask_is_pure_and_seeded():
    s = initial_state(EvolutionConfig(population=10, min_population=5), (0,), 5)
    before = json.dumps(s.rng_state)
    a, b = ask(s), ask(s)
    assert np.array_equal(a.genes, b.genes) and json.dumps(s.rng_state) == before
    assert a.rng_state != s.rng_state  # the draws advanced the generator state they carry
    other = ask(initial_state(EvolutionConfig(population=10, min_population=5), (0,), 6))
    assert not np.array_equal(a.genes, other.genes)
    with pytest.raises(ValueError, match="^seed: "):
        initial_state(EvolutionConfig(), (0,), -1)


# -- Alg. 2: elites ----------------------------------------------------------------------------
def test_elites_are_the_best_keep_their_reward_and_are_not_evaluated():
    rng = np.random.default_rng(0)
    genes = rng.uniform(0, P, size=(20, 4))
    rewards = rng.normal(size=20) * 100
    rewards[3] = np.nan  # a failed run never ranks above a scored one
    s = state_with(genes, rewards)
    c = ask(s)
    m_best = math.ceil(0.15 * 20)
    assert len(c.genes) == 20 and c.elite.sum() == m_best
    assert c.elite[-m_best:].all() and not c.elite[:-m_best].any()  # children first
    order = np.argsort(-np.nan_to_num(rewards, nan=-np.inf))[:m_best]
    assert c.source[-m_best:].tolist() == order.tolist()
    assert np.array_equal(c.genes[-m_best:], genes[order])
    assert np.array_equal(c.inherited[-m_best:], rewards[order])
    assert len(c.to_evaluate) == 20 - m_best
    new = [1000.0 + i for i in range(20 - m_best)]
    s2, metrics = tell(s, c, new)
    assert s2.generation == 2
    assert metrics.generation == 2 and metrics.failed == int(np.isnan(s2.rewards).sum())
    assert metrics.best == np.nanmax(s2.rewards) and metrics.worst == np.nanmin(s2.rewards)
    assert np.array_equal(s2.rewards[-m_best:], rewards[order])
    assert s2.rewards[: 20 - m_best].tolist() == new
    assert s2.elite.tolist() == c.elite.tolist()
    with pytest.raises(ValueError, match="expected"):
        tell(s, c, new[:-1])
    with pytest.raises(ValueError, match="do not follow"):
        tell(s2, c, new)


def test_ranking_puts_failed_runs_last_and_breaks_ties_by_index():
    r = np.array([1.0, np.nan, 5.0, 1.0, np.nan, -3.0])
    assert ranking(r).tolist() == [2, 0, 3, 5, 1, 4]


def test_failed_individuals_become_elites_only_when_nothing_else_is_left():
    genes = np.full((4, 4), 1.0) + np.arange(4)[:, None]
    s = state_with(genes, [np.nan, np.nan, np.nan, 7.0], elite_fraction=0.5, min_population=1)
    c = ask(s)
    assert c.source[c.elite].tolist() == [3, 0]
    assert c.inherited[c.elite][0] == 7.0 and np.isnan(c.inherited[c.elite][1])


# -- Alg. 2: parents -------------------------------------------------------------------------
def test_parent_probabilities_formula():
    r = np.array([1.0, 3.0, np.nan, -2.0])
    w = np.array([1 + 2 + EPS, 3 + 2 + EPS, 0.0, EPS])
    assert np.allclose(parent_probabilities(r, EPS), w / w.sum())
    assert np.allclose(parent_probabilities(np.full(3, np.nan), EPS), 1 / 3)
    assert np.allclose(parent_probabilities(np.full(4, 2.5), EPS), 0.25)


def test_parents_are_drawn_in_proportion_and_never_failed():
    n = 1300  # -> 1000 children, 2000 parent draws
    rewards = np.zeros(n)
    rewards[0] = 10.0
    rewards[1:101] = np.nan
    genes = np.random.default_rng(1).uniform(0, P, size=(n, 4))
    c = ask(state_with(genes, rewards, elite_fraction=0.0, min_population=1))
    parents = c.parents.ravel()
    assert len(parents) == 2000 and not np.isin(parents, np.arange(1, 101)).any()
    p0 = (10 + EPS) / (10 + EPS + (n - 101) * EPS)
    expected, sd = 2000 * p0, math.sqrt(2000 * p0 * (1 - p0))
    assert abs((parents == 0).sum() - expected) < 5 * sd


# -- Alg. 2: crossover and mutation --------------------------------------------------------
def test_crossover_bounds():
    lo, hi = crossover_bounds(np.array([1.0, 2.0, 5.0]), np.array([3.0, 2.0, 4.0]), EPS, EPS)
    assert lo.tolist() == [1 - 2 * EPS, 2 - EPS * EPS, 4 - EPS]
    assert hi.tolist() == [3 + 2 * EPS, 2 + EPS * EPS, 5 + EPS]


def test_children_without_mutation_fill_the_enlarged_parent_range():
    n = 1300
    rng = np.random.default_rng(2)
    genes = rng.uniform(1.0, P - 1.0, size=(n, 4))  # away from 0 and P: no wrapping
    s = state_with(genes, rng.normal(size=n), sigma=0.0, elite_fraction=0.0, min_population=1)
    c = ask(s)
    a, b = genes[c.parents[:, 0]], genes[c.parents[:, 1]]
    lo, hi = crossover_bounds(a, b, EPS, EPS)
    u = (c.genes - lo) / (hi - lo)
    assert np.all((u >= 0) & (u <= 1))
    # the alpha margins are used: some children lie outside [min(a, b), max(a, b)]
    outside = (c.genes < np.minimum(a, b)) | (c.genes > np.maximum(a, b))
    assert 0.03 < outside.mean() < 0.2
    assert u.min() < 0.01 and u.max() > 0.99


@pytest.mark.parametrize("generation", [2, 5])
def test_mutation_sigma_is_sigma0_over_generation(generation):
    n = 2600
    genes = np.full((n, 4), math.pi)  # identical parents: the child is pi + O(1/256) + noise
    s = state_with(genes, np.zeros(n), generation=generation - 1, sigma=0.88, min_population=1)
    c = ask(s)
    sigma = 0.88 / generation
    assert c.sigma == pytest.approx(sigma)
    noise = c.genes[~c.elite] - math.pi
    assert noise.std() == pytest.approx(sigma, rel=0.05)
    assert abs(noise.mean()) < 0.01


def test_mutation_wraps_children_into_zero_to_p():
    n = 1300
    genes = np.full((n, 4), 0.05)  # near 0: sigma 4.4 sends most children across the ends
    c = ask(state_with(genes, np.zeros(n), min_population=1))
    assert np.all((c.genes >= 0) & (c.genes < P))
    assert (c.genes > P / 2).mean() > 0.2


# -- the whole loop on a cheap fitness ----------------------------------------------------
TARGET = np.array([1.0, 2.0, 4.0, 5.5])


def _fitness(genes: np.ndarray) -> np.ndarray:
    d = np.angle(np.exp(1j * (genes - TARGET)))
    return -np.sum(d * d, axis=-1)


def test_full_thesis_loop_is_elitist_and_finds_a_smooth_optimum():
    s = initial_state(EvolutionConfig(), (0,), 0)
    best, evaluations = [], 0
    while not s.done:
        c = ask(s)
        r = _fitness(c.to_evaluate)
        evaluations += len(r)
        s, _ = tell(s, c, list(r))
        best.append(np.nanmax(s.rewards))
    assert s.generation == 50 and len(s.genes) == 20
    assert evaluations == sum(EvolutionConfig().evaluations())
    assert all(b2 >= b1 for b1, b2 in zip(best, best[1:], strict=False))  # elites
    assert best[-1] > -0.01  # within 0.05 rad of the optimum on every gene


def test_checkpoint_round_trip_resumes_the_same_draws():
    s = initial_state(EvolutionConfig(population=30, min_population=10, generations=6), (3,), 9)
    for _ in range(3):
        c = ask(s)
        r = list(_fitness(c.to_evaluate))
        r[0] = None  # a failed run
        s, _ = tell(s, c, r)
    back = state_from_json(json.loads(json.dumps(state_to_json(s))))
    assert back.generation == 3 and back.amputated == (3,)
    assert np.array_equal(back.genes, s.genes)
    assert np.array_equal(back.rewards, s.rewards, equal_nan=True)
    a, b = ask(s), ask(back)
    assert np.array_equal(a.genes, b.genes) and a.rng_state == b.rng_state
    # and the generator really resumes: a fresh one from the state draws the same numbers
    assert generator(s.rng_state).random() == generator(back.rng_state).random()


# -- simulated runs: kill -9 + resume, and the command line -------------------------------
SMALL = ["--population", "6", "--min-population", "3", "--generations", "5"]


def cli(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small leg-0 run, uninterrupted, with one worker."""
    out = tmp_path_factory.mktemp("evolve") / "ref"
    r = cli("evolve", "--leg", "0", *SMALL, "--workers", "1", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    assert r.stderr == ""  # no progress bar under --json or without a terminal
    return out, json.loads(r.stdout)


def _files(out: Path) -> dict[str, bytes]:
    return {
        n: (out / n).read_bytes() for n in ("individuals.csv", "evolve.json", "checkpoint.json")
    }


def _generation(out: Path) -> int:
    try:
        return json.loads((out / "checkpoint.json").read_text())["state"]["generation"]
    except (OSError, ValueError, KeyError):
        return -1


def test_json_summary_and_files(reference):
    out, data = reference
    assert data["generations"] == 5 and data["evaluations"] == 6 + 3 + 2 + 2 + 2
    best = {k: v for k, v in data["best"].items() if k != "reward_terms"}
    terms = data["best"]["reward_terms"]  # the final best, walked once more
    assert len(data["top"]) == 15 and best == data["top"][0]
    assert_terms_add_up(terms, data["best"]["r_gp"])
    assert json.loads((out / "evolve.json").read_text())["summary"]["best"]["reward_terms"] == terms
    rs = [t["r_gp"] for t in data["top"]]
    assert rs == sorted(rs, reverse=True)
    assert data["best"]["phases"][0] is None and data["best"]["phases"][3] == 0.0
    assert data["physics_steps"] > 0 and data["amputated"] == [0]
    from hexagait.infra.logs import read_columns

    cols = read_columns(out / "individuals.csv")
    assert len(cols["generation"]) == 6 + 4 + 3 + 3 + 3
    for c in ("index", "phi0", "phi5", "swing", "r_gp", "elite", "failed", "status"):
        assert c in cols
    assert np.isnan(cols["phi0"]).all() and (cols["phi3"] == 0).all()
    # elites were not simulated and kept their reward
    elite = cols["elite"] == 1
    assert elite.sum() == 4 and (cols["steps"][elite] == 0).all()
    sidecar = json.loads((out / "evolve.json").read_text())
    assert sidecar["config"]["evolution"]["population"] == 6
    assert sidecar["config"]["setup"]["sim"]["mc_seconds"] > 0
    assert "hexagait" in sidecar["environment"] and len(sidecar["progress"]) == 5
    # the best simulated individual scores the same when scored alone
    from hexagait.methods.scoring import score_rhythm

    best = data["best"]
    phases = [0.0 if p is None else p for p in best["phases"]]
    from hexagait.model.rhythm import GaitRhythm

    assert score_rhythm(GaitRhythm(tuple(phases), P / 3), Condition.of((0,))).r_gp == best["r_gp"]


def test_kill_9_and_resume_gives_the_uninterrupted_result(reference, tmp_path):
    ref_out, ref_data = reference
    out = tmp_path / "killed"
    args = ["evolve", "--leg", "0", *SMALL, "--workers", "1", "--out", str(out)]
    kill_9_when(args, lambda: _generation(out) >= 2, 120)  # the command and its worker
    killed_at = _generation(out)
    assert 2 <= killed_at < 5  # interrupted in the middle of the run
    r = cli("evolve", "--leg", "0", *SMALL, "--workers", "1", "--out", str(out), "--resume")
    assert r.exit_code == 0, r.stderr
    assert f"resumed from  generation {killed_at}" in r.stdout
    assert _files(out) == _files(ref_out)
    # resuming a finished run changes nothing and simulates nothing
    r = cli("evolve", "--leg", "0", *SMALL, "--workers", "1", "--out", str(out), "--resume")
    assert r.exit_code == 0 and _files(out) == _files(ref_out)


def test_an_existing_run_is_neither_overwritten_nor_resumed_with_other_settings(reference):
    out, _ = reference
    before = _files(out)
    args = ["evolve", "--leg", "0", *SMALL, "--workers", "1", "--out", str(out)]
    line = _one_error_line(cli(*args))
    assert "--resume" in line
    line = _one_error_line(cli(*args, "--resume", "--seed", "1"))
    assert "seed" in line
    line = _one_error_line(cli(*args[:-2], "--out", str(out), "--resume", "--sigma", "1"))
    assert "evolution" in line
    line = _one_error_line(cli(*args, "--resume", "--posture", "recentre"))
    assert "setup.joint_mapping.posture" in line
    assert _files(out) == before


def _one_error_line(result) -> str:
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hexagait: error: ")
    return lines[0]


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--leg", "9"), "does not exist"),
        (("--leg", "0", "--leg", "4"), "left side"),
        (("--leg", "0", "--population", "0"), "--population"),
        (("--leg", "0", "--min-population", "500"), "--min-population"),
        (("--leg", "0", "--elite-fraction", "2"), "--elite-fraction"),
        (("--leg", "0", "--workers", "0"), "--workers"),
        (("--leg", "0", "--batch-size", "0"), "--batch-size"),
        (("--leg", "0", "--executor", "dask"), "--scheduler"),
        (("--leg", "0", "--scheduler", "tcp://127.0.0.1:8786"), "--executor dask"),
        (("--leg", "0", "--executor", "cloud"), "cloud"),
    ],
)
def test_bad_input_gets_one_clear_line(args, needle, tmp_path):
    line = _one_error_line(cli("evolve", *args, "--out", str(tmp_path / "x")))
    assert needle in line
    assert not (tmp_path / "x" / "checkpoint.json").exists()


def test_dask_executor_without_the_extra_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    args = ["evolve", "--leg", "0", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1"]
    line = _one_error_line(cli(*args, "--out", str(tmp_path)))
    assert "pip install 'hexagait[dask]'" in line


def test_no_leg_runs_the_three_thesis_scenarios(tmp_path):
    tiny = ["--population", "2", "--min-population", "2", "--generations", "1"]
    r = cli("evolve", *tiny, "--workers", "1", "--out", str(tmp_path), "--json")
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)
    assert [s["amputated"] for s in data["scenarios"]] == [[0], [4], [2]]
    assert [s["fixed_leg"] for s in data["scenarios"]] == [3, 3, 3]
    for leg, s in zip((0, 4, 2), data["scenarios"], strict=True):
        assert (tmp_path / f"leg{leg}" / "individuals.csv").exists()
        assert s["evaluations"] == 2 and s["out"] == str(tmp_path / f"leg{leg}")
        assert s["best"]["phases"][leg] is None


# -- the same run on other executors ------------------------------------------------------
def _small_run(out: Path, executor, batch_size=None) -> dict:
    from hexagait.methods.evolution.run import run_evolution
    from hexagait.sim.episode import Setup

    config = EvolutionConfig(population=6, min_population=3, generations=5)
    return run_evolution(
        config, Condition.of((0,)), 0, Setup(), out, executor, batch_size=batch_size
    )


def test_two_workers_give_the_one_worker_result(reference, tmp_path):
    from hexagait.infra.parallel import make_executor
    from hexagait.sim.episode import Setup, simulation

    ref_out, ref_data = reference
    with make_executor("local", 2, initializer=simulation, initargs=(Setup(),)) as pool:
        summary = _small_run(tmp_path / "w2", pool, batch_size=1)  # tasks on both workers
    assert summary["top"] == ref_data["top"]
    assert _files(tmp_path / "w2") == _files(ref_out)


def test_dask_local_cluster_gives_the_local_result(reference, dask_cluster, tmp_path):
    from hexagait.infra.parallel import make_executor

    ref_out, _ = reference
    executor = make_executor("dask", scheduler=dask_cluster.scheduler_address)
    try:
        assert executor.workers == 2
        _small_run(tmp_path / "dask", executor)
    finally:
        executor.shutdown()
    assert _files(tmp_path / "dask") == _files(ref_out)
