"""The benchmark told nothing (``--detect``): the agents' first trial is the protocol's
diagnostic tripod, reset's info names its diagnosis, the runner rows run their untold method,
and every run records what was diagnosed."""

from __future__ import annotations

import json
import math

import gymnasium
import numpy as np
import pytest
from click.testing import CliRunner

from hexagait.benchmark.run import (
    DIAGNOSES,
    SCORES,
    SIDECAR,
    Protocol,
    RunScore,
    read_diagnoses,
    read_scores,
    reference_run,
    run_benchmark,
    write_diagnoses,
)
from hexagait.cli import main
from hexagait.gym import RHYTHM_ID
from hexagait.model.rhythm import TRIPOD
from hexagait.sim.episode import Setup
from hexagait.study.methods import METHODS

TRIPOD_ACTION = np.array([*TRIPOD.phases, TRIPOD.swing])


def _protocol(damage: str, budget: int, detect: bool) -> Protocol:
    return Protocol(gymnasium.make(RHYTHM_ID, max_trials=budget), damage, 0, budget, detect)


def test_the_diagnostic_trial_is_counted_and_reset_names_the_diagnosis():
    env = _protocol("lost:3", 3, True)
    _, info = env.reset()
    assert info["damage"] == "lost:3" == env.diagnosed  # a leg lost from the start is found
    assert len(env.rewards) == 1 and env.remaining == 2 and math.isfinite(env.infos[0]["r_gp"])
    env.step(TRIPOD_ACTION)
    assert env.step(TRIPOD_ACTION)[3] is True  # the budget, the diagnostic trial included
    with pytest.raises(RuntimeError, match="budget"):
        env.step(TRIPOD_ACTION)
    told = _protocol("lost:3", 3, False)
    assert told.reset()[1]["damage"] == "lost:3" and told.remaining == 3 and told.diagnosed == ""
    with pytest.raises(ValueError, match="budget"):
        _protocol("lost:3", 1, True)


def test_diagnosed_right_an_agent_walks_the_told_agents_trials_one_trial_later():
    """The evolution agent told lost:3 by its diagnosis draws what it draws told: its trials
    after the diagnostic one are the told run's first ones."""
    from hexagait.benchmark.agents import evolution

    told, untold = _protocol("lost:3", 3, False), _protocol("lost:3", 4, True)
    evolution(told, 0)
    evolution(untold, 0)
    assert untold.diagnosed == "lost:3"
    assert untold.rewards[1:] == told.rewards


def test_told_nothing_the_adapt_row_is_the_untold_rule_method_on_its_seeds():
    setup = Setup()
    told = reference_run("adapt", "lost:3", 0, 0, setup)
    untold = reference_run("adapt", "lost:3", 0, 0, setup, detect=True)
    assert told.seed == untold.seed and told.diagnosed == ""
    assert untold.diagnosed == "lost:3" and math.isfinite(untold.r_gp)
    # the competitor is told nothing anyway: it has no untold method, its row is as it was
    assert METHODS["miguel"].untold == "" and METHODS["adapt"].untold in METHODS


def test_a_benchmark_told_nothing_records_its_diagnoses(tmp_path):
    from hexagait.benchmark.agents import tripod

    methods = [("tripod", tripod)]
    out = tmp_path / "detect"
    scores = run_benchmark(methods, out, ("lost:1",), runs=1, budget=2, detect=True)
    (s,) = scores
    assert s.diagnosed == "lost:1" and s.trials == 2
    assert read_diagnoses(out / DIAGNOSES) == {("tripod", "lost:1", 0): "lost:1"}
    assert json.loads((out / SIDECAR).read_text())["config"]["detect"] is True
    # resumed the other way: refused
    with pytest.raises(ValueError, match="resume them the same way"):
        run_benchmark(methods, out, ("lost:1",), runs=2, budget=2, resume=True)
    # told, nothing of it is written
    told = tmp_path / "told"
    run_benchmark(methods, told, ("lost:1",), runs=1, budget=2)
    assert not (told / DIAGNOSES).exists()
    assert "detect" not in json.loads((told / SIDECAR).read_text())["config"]
    assert read_scores(told / SCORES)[0].diagnosed == ""


def test_diagnoses_round_trip_and_only_diagnosed_runs_are_rows(tmp_path):
    scores = [
        RunScore("a", "lost:1", 0, 1, 1.0, 2, "lost:1"),
        RunScore("b", "lost:1", 0, 1, 2.0, 0),
    ]
    back = read_diagnoses(write_diagnoses(tmp_path / DIAGNOSES, scores))
    assert back == {("a", "lost:1", 0): "lost:1"}


def test_the_command_takes_detect_and_refuses_the_joint_track(tmp_path):
    run = CliRunner().invoke
    args = ["benchmark", "--reference", "tripod", "--damage", "lost:5", "--runs", "1"]
    res = run(main, [*args, "--budget", "2", "--detect", "--out", str(tmp_path / "a")])
    assert res.exit_code == 0, res.output
    assert "diagnoses" in res.output and (tmp_path / "a" / DIAGNOSES).exists()
    bad = run(main, [*args, "--track", "joint", "--detect", "--out", str(tmp_path / "b")])
    assert bad.exit_code == 2 and "rhythm track" in bad.output
    bad = run(main, [*args, "--budget", "1", "--detect", "--out", str(tmp_path / "c")])
    assert bad.exit_code == 2 and "budget" in bad.output
