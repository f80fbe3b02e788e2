"""Rules + IT&E told nothing: the rule stage is the untold rule method, M-BOA is told the
diagnosis, and the trials walk the truly damaged robot."""

from __future__ import annotations

import pytest
from test_study_ite import write_tiny_map

from hexagait.methods.adapt import AdaptParams
from hexagait.methods.adapt_detect import run_detect
from hexagait.methods.ite.genome import Gait, score_gait
from hexagait.methods.ite.hybrid import diagnosed_condition, run_hybrid, walk_told
from hexagait.methods.ite.map_file import read_map
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.condition import DIAGNOSED, NO_DAMAGE, Condition
from hexagait.model.damage import Damage
from hexagait.model.rhythm import TRIPOD
from hexagait.sim.episode import Setup

SETUP = Setup()
ADAPT = AdaptParams(max_cycles=9)


@pytest.fixture(scope="module")
def tiny_map(tmp_path_factory):
    return read_map(write_tiny_map(tmp_path_factory.mktemp("map") / "map.csv"))


def test_on_an_intact_robot_mboa_is_told_intact(tiny_map):
    s, history, _ = run_hybrid(
        tiny_map, NO_DAMAGE, 0, SETUP, IteParams(max_trials=1), ADAPT, detect=True
    )
    assert s["detect"]["diagnosis"] is None and s["detect"]["diagnosed"] == "intact"
    assert s["amputated"] == [] and "damage" not in s  # M-BOA told the intact robot
    assert s["trials"] == len(history) <= 1


def test_on_a_lost_leg_mboa_is_told_the_diagnosed_leg_and_walks_as_told(tiny_map):
    """The diagnosis names the lost leg, so M-BOA's trials are the told hybrid's: each map
    elite's r_GP as the told robot walks it (``score_gait``)."""
    truth = Condition.of((3,))
    params = IteParams(max_trials=2)
    s, history, _ = run_hybrid(tiny_map, truth, 2, SETUP, params, ADAPT, detect=True)
    _, data = run_detect(truth.damage, 2, SETUP, ADAPT)  # the same rule stage
    assert s["detect"] == data["detect"] and s["detect"]["diagnosed"] == "lost:3"
    assert s["amputated"] == [3] and s["rules"]["adapt_r_gp"] == data["r_gp"]
    for h in history:
        told = score_gait(tiny_map.gaits[h["map_row"]], truth, SETUP)
        assert h["r_gp"] == told.r_gp


def test_the_diagnosed_condition_holds_the_diagnosis():
    told = diagnosed_condition("weak:5=0.45", "keep")
    assert told.knowing == DIAGNOSED and told.damage == Damage.parse(["weak:5=0.45"])
    assert diagnosed_condition("intact", "drop") == Condition(Damage(), "drop", DIAGNOSED)


def test_a_trial_told_wrong_walks_the_true_robot():
    """Told intact on a robot that lost leg 3, the body lifts leg 3 anyway: the trial is not
    the intact robot's; told the lost leg, it is the told trial to the bit."""
    gait, truth = Gait(TRIPOD), Condition.of((3,))
    told_right = walk_told(gait, truth, Condition(Damage.parse(["lost:3"]), "keep", DIAGNOSED))
    assert told_right.r_gp == score_gait(gait, truth, SETUP).r_gp
    wrong = walk_told(gait, truth, Condition(Damage(), "keep", DIAGNOSED), SETUP)
    assert wrong.r_gp != score_gait(gait, NO_DAMAGE, SETUP).r_gp
    # the body lifted leg 3 (its feet never touch the ground after the start-up)
    contacts = wrong.recording.contacts
    assert contacts is not None and not contacts[-100:, 3].any()
