"""Damage specs (hexagait.model.damage): parsing, combination, identity and one-line errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.damage import Damage, DamageError, parse_injury, parse_ladder


def test_every_kind_parses_to_its_canonical_spec():
    d = Damage.parse(
        ["weak:4=0.5", "locked:2.cf=0.3", "free:1.ft", "slow:0=0.25", "short:3=0.5", "lost:5"]
    )
    assert d.spec == "slow:0=0.25+free:1.ft+locked:2.cf=0.3+short:3=0.5+weak:4=0.5+lost:5"
    assert d.lost == (5,) and d.changes_geometry
    assert d.locked() == {7: 0.3}
    powered = d.powered()
    assert not powered[5] and powered.sum() == 17
    assert np.allclose(d.stall_torque_scale()[12:15], 0.5) and d.stall_torque_scale()[0] == 1
    assert np.allclose(d.no_load_speed_scale()[0:3], 0.25)
    assert d.tibia_scale() == (1.0, 1.0, 1.0, 0.5, 1.0, 1.0)
    assert Damage.parse([d.spec]) == d  # the canonical spec reads back


def test_identity_damage_is_recognised_and_leg_is_the_shorthand_for_lost():
    assert Damage.parse(["weak:0=1", "short:2=1"]).is_identity
    assert not Damage.parse(["weak:0=1", "short:2=1"]).damaged_legs
    assert Condition.of([0, 3]).damage == Damage.parse(["lost:0+lost:3"])
    assert Damage().spec == "intact" and Damage().is_identity


def test_a_severity_ladder_is_one_damage_per_severity():
    ladder = parse_ladder("weak:4=1.0,0.8,0.6")
    assert [d.spec for d in ladder] == ["weak:4=1", "weak:4=0.8", "weak:4=0.6"]
    assert parse_ladder("locked:2.cf=0.0,0.3")[1].locked() == {7: 0.3}
    assert parse_ladder("lost:0")[0].lost == (0,)


@pytest.mark.parametrize(
    "spec, why",
    [
        ("weak:0=2", "outside (0, 1]"),
        ("locked:9.cf=0", "leg 9 does not exist"),
        ("short:0=0", "outside (0, 1]"),
        ("melt:1", "unknown kind 'melt'"),
        ("weak:0", "needs a value"),
        ("locked:0.knee=1", "needs a joint"),
        ("free:0", "needs a joint"),
        ("weak:x=0.5", "not a leg label"),
        ("slow:1=-1", "outside (0, 1]"),
        ("locked:0.cf=nan", "not finite"),
        ("locked:0.cf=4", "outside the joint range"),
        ("lost:0=1", "takes no value"),
        ("weak:0.cf=0.5", "whole leg"),
        ("lost", "expected KIND:LEG"),
        ("lost:0+weak:0=0.5", "is lost"),
        ("weak:1=0.5+weak:1=0.4", "clashes"),
        ("locked:1.cf=0+free:1.cf", "clashes"),
        ("weak:4=1.0,,0.6", "empty severity"),
    ],
)
def test_bad_specs_get_one_line_errors_naming_the_valid_forms(spec, why):
    with pytest.raises(DamageError, match=re.escape(why)) as e:
        parse_ladder(spec) if "," in spec else Damage.parse([spec])
    message = str(e.value)
    assert "\n" not in message and "valid forms: lost:J, weak:J=F" in message


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=30))
def test_any_text_parses_or_gets_the_damage_error(text):
    try:
        parse_injury(text)
        parse_ladder(text)
    except DamageError as e:
        assert "\n" not in str(e)


# -- the damage reaches the physics ----------------------------------------------------------
def _wave(specs: list[str]):
    from hexagait.methods.scoring import score_rhythm
    from hexagait.model.rhythm import WAVE

    return score_rhythm(WAVE, Condition(Damage.parse(specs)) if specs else NO_DAMAGE, 5)


def test_identity_damage_gives_exactly_the_intact_run():
    intact, same = _wave([]), _wave(["weak:0=1", "short:3=1", "slow:2=1"])
    assert same.r_gp == intact.r_gp
    for name in ("position", "quaternion", "cf_torque", "joint_positions"):
        assert np.array_equal(getattr(same.recording, name), getattr(intact.recording, name))


def test_a_weak_leg_cannot_exceed_its_fraction_of_the_stall_torque():
    intact, weak = _wave([]), _wave(["weak:0=0.3"])
    peak = np.abs(weak.recording.cf_torque[:, 0]).max()
    assert peak <= 0.3 * 1.5 + 1e-9 < np.abs(intact.recording.cf_torque[:, 0]).max()


def test_a_locked_joint_is_held_and_a_free_joint_gets_no_torque():
    run = _wave(["locked:2.cf=0.3", "free:4.cf"])
    q = run.recording.joint_positions
    assert np.abs(q[:, 3 * 2 + 1] - 0.3).max() < 0.01
    assert np.all(run.recording.cf_torque[:, 4] == 0.0)


def _tibia_reach(setup, leg: int) -> float:
    """Distance from leg's FT joint to its tibia's centre of mass, read from the engine."""
    from hexagait.model.rhythm import WAVE
    from hexagait.model.trajectory import fixed_rhythm
    from hexagait.sim._pybullet import pybullet
    from hexagait.sim.episode import simulation

    sim = simulation(setup)
    sim.reset(fixed_rhythm(WAVE, 1, np.zeros(6, bool), setup.mapping).targets[0])
    state = pybullet.getLinkState(sim.robot, 3 * leg + 2, physicsClientId=sim.client)
    return float(np.linalg.norm(np.subtract(state[0], state[4])))


def test_a_shortened_tibia_shortens_the_leg_in_the_engine_and_its_reach():
    from hexagait.sim.episode import Setup, damaged_setup

    short = damaged_setup(Setup(), Damage.parse(["short:0=0.5"]))
    assert short.morphology.tibia_scale == (0.5, 1.0, 1.0, 1.0, 1.0, 1.0)
    whole = _tibia_reach(Setup(), 0)
    assert (
        _tibia_reach(short, 0) == np.float64(whole / 2).round(12)
        or abs(_tibia_reach(short, 0) - whole / 2) < 1e-6
    )
    # walking, the half-length leg no longer reaches the ground as the others do
    intact, run = _wave([]), _wave(["short:0=0.5"])
    assert run.recording.contacts[:, 0].mean() < 0.5 * intact.recording.contacts[:, 0].mean()


def test_adapt_keeps_or_drops_a_damaged_leg():
    from hexagait.methods.adapt import run_adapt

    weak = Damage.parse(["weak:4=0.3"])
    _, keep = run_adapt(Condition(weak, "keep"), 1)
    _, drop = run_adapt(Condition(weak, "drop"), 1)
    assert keep["amputated"] == [] and drop["amputated"] == [4]
    assert keep["damage"] == drop["damage"] == "weak:4=0.3"
    lost, _ = run_adapt(Condition(Damage.parse(["lost:4"])), 1)
    leg, _ = run_adapt(Condition.of((4,)), 1)
    assert lost.r_gp == leg.r_gp  # lost:J is --leg J


def test_evolve_keeps_or_drops_the_damaged_legs_genes(tmp_path):
    from hexagait.infra.parallel import make_executor
    from hexagait.methods.evolution.optimiser import EvolutionConfig
    from hexagait.methods.evolution.run import EvolutionRun, identity
    from hexagait.sim.episode import Setup

    config = EvolutionConfig(generations=1, population=3, min_population=3)
    weak = Damage.parse(["weak:4=0.3"])
    keep = EvolutionRun(config, Condition(weak), 0, Setup(), tmp_path / "keep")
    assert keep.state.free_legs == (0, 1, 2, 4, 5) and keep.identity["damage"] == "weak:4=0.3"
    summary = keep.run(make_executor("inline"))
    assert summary["damage"] == "weak:4=0.3" and summary["best"]["phases"][4] is not None
    drop = EvolutionRun(config, Condition(weak, "drop"), 0, Setup(), tmp_path / "drop")
    assert drop.state.free_legs == (0, 1, 2, 5)
    # an undamaged run's identity is what it was before damage existed
    assert "damage" not in identity(config, Condition.of((0,)), 0, keep.setup)


def test_adapt_runs_at_the_identity_point_of_a_severity_ladder():
    """weak:J=1 is a ladder's first point: the method is told of nothing and walks on."""
    from hexagait.methods.adapt import run_adapt

    _, data = run_adapt(Condition(Damage.parse(["weak:4=1"]), "drop"), 1)
    assert data["amputated"] == [] and data["damage"] == "weak:4=1"


def test_the_told_legs_are_the_amputated_and_the_lost_sorted_once():
    """The one rule for the legs a controller is told are gone (score, miguel, adapt, evolve
    and the study all use it, ``Condition.told``): amputated and lost legs, sorted, each once;
    under drop the damaged legs too."""
    lost = Damage.parse(["lost:1+weak:4=0.5"])
    assert Condition.of((0, 0), lost).told() == (0, 1)
    assert Condition.of((0,), Damage.parse(["weak:3=0.5"]), "drop").told() == (0, 3)
    with pytest.raises(ValueError, match="only 3 functional legs left"):
        Condition.of((0,), lost, "drop")  # checked walkable when made
    assert Condition.of((2,)).told() == (2,)
    with pytest.raises(ValueError, match="leg 7 does not exist"):
        Condition.of((7,))
