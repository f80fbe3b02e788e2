"""The one condition value: the damage (lost legs folded in), the policy, how it is known;
its told legs derived once and checked walkable."""

from __future__ import annotations

import dataclasses
import inspect
import re

import pytest

from hexagait.model.condition import KNOWING, NO_DAMAGE, Condition
from hexagait.model.damage import Damage
from hexagait.model.rules import NotWalkable
from hexagait.model.scenario import Scenario


def test_leg_folds_into_the_damage_as_lost():
    c = Condition.of((0,), Damage.parse(["weak:4=0.5"]))
    assert c.damage == Damage.parse(["lost:0+weak:4=0.5"])
    assert Condition.of((0,)) == Condition(Damage.parse(["lost:0"]))  # --leg 0 is lost:0
    assert Condition.of((4, 4), Damage.parse(["lost:4"])).damage == Damage.parse(["lost:4"])
    with pytest.raises(ValueError, match="leg 0 is lost; it cannot also be weak"):
        Condition.of((0,), Damage.parse(["weak:0=0.5"]))


def test_told_under_each_policy():
    weak = Damage.parse(["lost:1+weak:4=0.5"])
    assert Condition(weak, "keep").told() == (1,)
    assert Condition(weak, "drop").told() == (1, 4)
    assert Condition(Damage.parse(["weak:4=0.2"]), "limp").told() == (4,)  # limp gives it up
    assert Condition(Damage.parse(["weak:4=0.9"]), "limp").told() == ()  # and walks on here
    assert NO_DAMAGE.told() == ()


def test_walkability_is_checked_once_when_made_with_the_rules_message():
    with pytest.raises(NotWalkable, match="the left side keeps 1 functional leg"):
        Condition.of((0, 4))
    with pytest.raises(NotWalkable, match="only 3 functional legs left"):
        Condition(Damage.parse(["lost:0+lost:1+weak:3=0.5"]), "drop")


def test_policy_and_knowing_are_checked():
    with pytest.raises(ValueError, match="policy: must be one of keep, drop, limp"):
        Condition(policy="hop")
    with pytest.raises(ValueError, match="knowing: must be one of told, diagnosed"):
        Condition(knowing="guessed")
    assert KNOWING == ("told", "diagnosed")
    assert Condition().knowing == "told"  # the thesis's oracle unless a diagnoser found it


def test_an_amputation_is_named_and_recorded_as_one():
    leg = Condition.of((0,))
    assert leg.is_amputation and leg.injury is None and leg.spec == "intact"
    assert not leg.injured
    weak = Condition(Damage.parse(["weak:4=1"]))  # an identity damage still strikes
    assert not weak.is_amputation and weak.injured and weak.spec == "weak:4=1"
    assert Scenario.of_condition(leg) == Scenario((0,))
    assert Scenario.of_condition(weak) == Scenario.damaged(Damage.parse(["weak:4=1"]), "keep")


def test_a_leg_and_a_damage_do_not_share_a_directory_with_the_damage_alone():
    both = Scenario.of_condition(Condition.of((0,), Damage.parse(["weak:4=0.5"])))
    alone = Scenario.of_condition(Condition(Damage.parse(["weak:4=0.5"])))
    assert both.file_tag == "lost0+weak4=0.5-keep" and alone.file_tag == "weak4=0.5-keep"
    assert both.lost == (0,) and alone.lost == ()


def test_scenario_and_condition_convert_both_ways():
    for c in (
        Condition.of((2,)),
        Condition(Damage.parse(["short:4=0.5"]), "drop"),
        Condition(Damage.parse(["locked:2.cf=0.3"]), "limp"),
    ):
        s = Scenario.of_condition(c)
        assert s.condition == c and s.lost == c.told()
        assert Scenario.from_file_tag(s.file_tag) == s


def test_scenarios_and_tasks_hold_parsed_values():
    from hexagait.study.tasks import Task

    for cls in (Scenario, Task):
        hints = {f.name: f.type for f in dataclasses.fields(cls)}
        assert "Damage" in str(hints["damage"]), cls
    task = Task("adapt", (), 0, 0, damage=Damage.parse(["weak:4=0.5"]), policy="drop")
    assert task.condition == Condition(Damage.parse(["weak:4=0.5"]), "drop")


def test_no_method_takes_the_loose_pieces():
    """The methods take a Condition, not (amputated, damage, policy)."""
    from hexagait.methods.adapt import run_adapt
    from hexagait.methods.ite.genome import score_gait
    from hexagait.methods.ite.hybrid import run_hybrid
    from hexagait.methods.ite.mboa_run import run_ite
    from hexagait.methods.miguel import run_miguel

    for fn in (run_adapt, run_miguel, run_ite, run_hybrid, score_gait):
        names = set(inspect.signature(fn).parameters)
        assert "condition" in names and not names & {"amputated", "damage", "policy"}, fn


def test_the_default_run_directory_is_computed_once_and_tells_the_conditions_apart():
    from pathlib import Path

    import hexagait.cli
    from hexagait.cli.base import run_dir

    weak = Damage.parse(["weak:4=0.5"])
    assert run_dir("adapt", Condition.of((0,)), 1) == Path("runs/adapt/leg0-seed1")
    both = run_dir("adapt", Condition.of((0,), weak), 1)
    assert both != run_dir("adapt", Condition(weak), 1)
    assert both == Path("runs/adapt/lost0+weak4=0.5-keep-seed1")
    root = Path(hexagait.cli.__file__).parent
    built = re.compile(r"\{[^}]*tag\}[^\"]*-seed\{seed\}")  # f"{...tag}...-seed{seed}"
    builds = [p.name for p in root.glob("*.py") if built.search(p.read_text())]
    assert builds == ["base.py"]
