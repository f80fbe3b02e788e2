"""The benchmark protocol: its split, its hold on an agent's environment, its files and
its command."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from click.testing import CliRunner

from hexagait.benchmark.run import (
    TEST_DAMAGES,
    TRAIN_DAMAGES,
    Protocol,
    RunScore,
    damages_of,
    evaluate,
    load_agent,
    read_scores,
    run_seed_of,
    summary_table,
    table_markdown,
    write_scores,
)
from hexagait.cli import main
from hexagait.gym import RHYTHM_ID
from hexagait.model.damage import Damage
from hexagait.model.legs import MIRROR
from hexagait.model.rhythm import TRIPOD

TRIPOD_ACTION = np.array([*TRIPOD.phases, TRIPOD.swing])


def tripod_agent(env, seed):
    env.reset(seed=seed)
    while True:
        _, _, terminated, truncated, _ = env.step(TRIPOD_ACTION)
        if terminated or truncated:
            return


def test_the_split_holds_out_what_training_never_sees():
    train = {Damage.parse([d]).spec for d in TRAIN_DAMAGES}
    test = {Damage.parse([d]).spec for d in TEST_DAMAGES}
    assert not train & test
    trained_legs = {leg for d in TRAIN_DAMAGES for leg in Damage.parse([d]).damaged_legs}
    assert trained_legs == {0, 4, 2}
    # every trained leg's mirror is lost in the test set
    lost_alone = {Damage.parse([d]).lost for d in TEST_DAMAGES}
    assert {(MIRROR[leg],) for leg in trained_legs} <= lost_alone
    assert damages_of(["test"]) == tuple(Damage.parse([d]).spec for d in TEST_DAMAGES)


def test_protocol_fixes_seed_and_damage_and_spends_the_budget():
    env = Protocol(gymnasium.make(RHYTHM_ID, max_trials=10), "lost:1", 5, budget=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(TRIPOD_ACTION)
    with pytest.raises(ValueError, match="damage"):
        env.reset(options={"damage": ["lost:0"]})
    _, info = env.reset(seed=123)
    assert info["damage"] == "lost:1"
    with pytest.raises(RuntimeError, match="one reset"):
        env.reset()
    assert env.step(TRIPOD_ACTION)[3] is False
    assert env.step(TRIPOD_ACTION)[3] is True  # the budget truncates
    with pytest.raises(RuntimeError, match="budget"):
        env.step(TRIPOD_ACTION)
    assert len(env.rewards) == 2 and env.rewards[0] == env.rewards[1]


def test_evaluate_scores_the_best_trial_with_common_seeds():
    scores = evaluate(tripod_agent, "tripod", ("lost:4",), runs=1, budget=1)
    (s,) = scores
    assert (s.method, s.damage, s.run, s.trials) == ("tripod", "lost:4", 0, 1)
    assert s.seed == run_seed_of("lost:4", 0) != run_seed_of("lost:4", 1)
    assert math.isfinite(s.r_gp)


def test_scores_round_trip_and_the_table(tmp_path):
    scores = [
        RunScore("a", "lost:1", 0, 1, 1000.5, 24),
        RunScore("a", "lost:1", 1, 2, math.nan, 24),
        RunScore("b", "lost:1", 0, 1, 1200.25, 0),
    ]
    path = write_scores(tmp_path / "scores.csv", scores)
    back = read_scores(path)
    assert [x.r_gp for x in back][0] == 1000.5 and math.isnan(back[1].r_gp)
    assert back[2] == scores[2]
    rows = summary_table(back)
    by = {(r["method"], r["damage"]): r for r in rows}
    assert by[("a", "lost:1")]["failed"] == 1 and by[("a", "lost:1")]["median"] == 1000.5
    assert by[("b", "all")]["median"] == 1200.25
    assert by[("a", "all")]["low"] <= by[("a", "all")]["median"] <= by[("a", "all")]["high"]
    assert summary_table(back) == rows  # the bootstrap is seeded by the cell's label
    text = table_markdown(rows)
    assert text.splitlines()[0] == "| method | trials | lost:1 | all |"
    (tmp_path / "bad.csv").write_text("x,y\n1,2\n")
    with pytest.raises(ValueError, match="bad.csv"):
        read_scores(tmp_path / "bad.csv")


def test_load_agent_names_the_spec():
    assert load_agent("hexagait.benchmark.agents:cmaes").__name__ == "cmaes"
    for spec in ("nocolon", "hexagait.benchmark.agents:missing", "no.such.module:f"):
        with pytest.raises(ValueError, match="agent"):
            load_agent(spec)


def test_benchmark_command_runs_an_agent_and_refuses_bad_input(tmp_path):
    run = CliRunner().invoke
    out = tmp_path / "b"
    args = ["benchmark", "tests.test_gym_benchmark:tripod_agent", "--reference", ""]
    res = run(
        main, [*args, "--damage", "lost:5", "--runs", "1", "--budget", "1", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert (out / "scores.csv").exists() and "lost:5" in (out / "table.md").read_text()
    again = run(main, [*args, "--damage", "lost:5", "--out", str(out)])
    assert again.exit_code == 2 and "resume" in again.output
    bad = run(main, ["benchmark", "--reference", "ite", "--out", str(out)])
    assert bad.exit_code == 2 and "--map" in bad.output
    bad = run(main, ["benchmark", "--reference", "nope", "--out", str(out)])
    assert bad.exit_code == 2 and "--reference" in bad.output


class Recorder(gymnasium.Wrapper):
    """Keeps every action an agent sends."""

    def __init__(self, env):
        super().__init__(env)
        self.actions = []

    def step(self, action):
        self.actions.append(np.array(action))
        return self.env.step(action)


def agent_actions(agent, budget=3, damage="lost:3"):
    env = Recorder(Protocol(gymnasium.make(RHYTHM_ID, max_trials=10), damage, 0, budget))
    agent(env, 0)
    return env.actions


def test_cmaes_and_evolution_agents_search_the_free_legs_within_the_budget():
    from hexagait.benchmark.agents import cmaes, evolution

    for agent in (cmaes, evolution):
        actions = agent_actions(agent)
        assert len(actions) == 3
        for a in actions:
            assert a[2] == 0.0  # leg 3 lost: leg 2 is the reference leg, held at phase 0
            assert a[3] == 0.0  # the lost leg's swing start is not searched


def test_ite_agent_walks_map_elites_through_the_env():
    from hexagait.benchmark.agents import IteAgent
    from hexagait.methods.ite.genome import Gait
    from hexagait.methods.ite.map_file import BehaviourMap
    from hexagait.model.rhythm import RIPPLE, WAVE

    gaits = tuple(Gait(r) for r in (TRIPOD, RIPPLE, WAVE))
    bmap = BehaviourMap(
        np.arange(3),
        "rhythm",
        gaits,
        np.array([[0.5] * 6, [0.67] * 6, [0.83] * 6]),
        np.array([2400.0, 1500.0, 900.0]),
        np.array([0.14, 0.08, 0.04]),
    )
    actions = agent_actions(IteAgent(bmap), budget=2, damage="lost:0")
    assert 1 <= len(actions) <= 2
    walked = {tuple(np.round(a, 12)) for a in actions}
    known = {tuple(np.round([*g.rhythm.phases, g.rhythm.swing], 12)) for g in gaits}
    assert walked <= known
    # told never to stop early, M-BOA spends the whole budget on distinct elites
    actions = agent_actions(IteAgent(bmap, stop_fraction=10.0), budget=3, damage="lost:0")
    assert len({tuple(a) for a in actions}) == 3


def test_the_ite_row_takes_a_cvt_map_and_the_record_names_it(tmp_path):
    """``hexagait benchmark --reference ite --map`` reads a CVT map as a grid one (M-BOA reads
    the elites' duty factors), and benchmark.json records the map the row adapted from."""
    import json

    from hexagait.methods.ite.map_file import MAP_COLUMNS, write_map
    from hexagait.model.rhythm import RIPPLE

    rows = [
        [cell, *g.phases, g.swing, *[1.0] * 12, *[duty] * 6, r_gp, speed]
        for cell, g, duty, r_gp, speed in (
            (3, TRIPOD, 0.5, 2400.0, 0.14),
            (7, RIPPLE, 0.67, 1500.0, 0.08),
        )
    ]
    columns = {
        c: np.array(v, dtype=float) for c, v in zip(MAP_COLUMNS, np.array(rows).T, strict=True)
    }
    sidecar = {
        "config": {
            "map": {"genome": "rhythm", "archive": "cvt", "cells": 8, "evaluations": 40},
            "setup": {"sim": {"engine": "pybullet"}},
        }
    }
    write_map(tmp_path / "map", columns, sidecar, centroids=np.full((8, 6), 0.6))
    out = tmp_path / "b"
    args = ["benchmark", "--reference", "ite", "--map", str(tmp_path / "map")]
    res = CliRunner().invoke(
        main, [*args, "--damage", "lost:5", "--runs", "1", "--budget", "2", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    (score,) = read_scores(out / "scores.csv")
    assert score.method == "ite" and 1 <= score.trials <= 2
    record = json.loads((out / "benchmark.json").read_text())["config"]["agents"]["ite"]
    assert record["map"] == str(tmp_path / "map")
    assert (record["elites"], record["archive"], record["evaluations"]) == (2, "cvt", 40)
    assert record["engine"] == "pybullet"
    assert record["params"]["stop_fraction"] == 0.9 and "max_trials" not in record["params"]
