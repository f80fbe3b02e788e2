"""Damage specs (hexagait.damage): parsing, combination, identity and one-line errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexagait.damage import Damage, DamageError, parse_injury, parse_ladder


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
    assert Damage.amputation([0, 3]) == Damage.parse(["lost:0+lost:3"])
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
