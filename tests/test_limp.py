"""The rule method's third policy, limp (hexagait.model.limp, methods.adapt.run_adapt)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from hexagait.cli import main
from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.model.condition import Condition
from hexagait.model.damage import Damage
from hexagait.model.limp import (
    GIVE_UP,
    foot,
    given_up,
    leg_limps,
    posture_targets,
    solve_posture,
    stance_foot,
    tripod_share,
)
from hexagait.model.primitives import JointMapping
from hexagait.model.robot import Morphology
from hexagait.model.scenario import Scenario

M, J = Morphology(), JointMapping()
SHORT = AdaptParams(max_cycles=9)


def _limps(spec: str):
    return leg_limps(Damage.parse([spec]), M, J)


def test_the_intact_legs_posture_is_its_own_solution():
    cf = np.linspace(J.cf_angle(-1.0), J.cf_angle(1.0), 7)
    ft = np.full(7, J.ft_angle())
    got_cf, got_ft = solve_posture(M.femur, M.tibia, foot(M.femur, M.tibia, cf, ft))
    assert np.allclose(got_cf, cf) and np.allclose(got_ft, ft)


@pytest.mark.parametrize("spec", ["short:2=0.75", "locked:2.cf=0", "locked:4.ft=-1.3"])
def test_a_damaged_leg_puts_its_foot_where_the_intact_foot_goes_when_it_can(spec):
    (limp,) = _limps(spec)
    stance = stance_foot(M, J)
    cf, ft = solve_posture(M.femur, limp.tibia, stance, limp.locked_cf, limp.locked_ft)
    reached = foot(M.femur, limp.tibia, cf, ft)
    assert np.linalg.norm(reached - stance) < 0.004  # within 4 mm of the stance foot point
    assert limp.posture


def test_a_foot_that_cannot_reach_the_ground_gives_no_support():
    for spec in ("short:2=0.5", "locked:4.cf=0.3"):
        (limp,) = _limps(spec)
        cf, ft = solve_posture(M.femur, limp.tibia, stance_foot(M, J), limp.locked_cf)
        assert foot(M.femur, limp.tibia, cf, ft)[1] > stance_foot(M, J)[1] + M.foot_radius
        assert limp.capability == 0.0


def test_the_middle_leg_carries_more_of_its_tripod_than_a_corner_leg():
    shares = [tripod_share(leg, M, J) for leg in range(6)]
    assert shares[4] == pytest.approx(shares[5]) and shares[0] == pytest.approx(shares[3])
    assert shares[4] > shares[0] and shares[0] == pytest.approx(shares[2])
    # the three shares of a tripod carry the whole robot
    assert shares[1] + shares[4] + shares[3] == pytest.approx(1.0)


def test_a_leg_is_given_up_when_its_partners_cannot_carry_what_it_does_not():
    for spec in ("weak:4=0.2", "short:4=0.5", "locked:4.cf=0.3"):
        (limp,) = _limps(spec)
        assert (1 - limp.capability) * limp.share > GIVE_UP and limp.given_up
        assert given_up(Damage.parse([spec])) == (4,)
    # a corner leg's partners can carry all of its share; a strong middle leg walks on
    for spec in ("weak:0=0.2", "short:2=0.5", "locked:0.cf=0.3", "weak:4=0.4"):
        assert not _limps(spec)[0].given_up and given_up(Damage.parse([spec])) == ()


def test_limp_is_keep_at_full_capability_and_drop_where_the_leg_is_given_up():
    """The policies' bridge: a leg that can do all it did walks on exactly as under keep; one
    the others cannot stand in for is told lost exactly as under drop."""
    for spec in ("slow:4=1", "weak:2=1", "locked:3.bc=0.1"):
        d = Damage.parse([spec])
        assert Condition(d, "limp").told() == Condition(d, "keep").told() == ()
    for spec in ("weak:4=0.2", "locked:5.cf=0.3", "lost:3"):
        d = Damage.parse([spec])
        assert Condition(d, "limp").told() == Condition(d, "drop").told()
    assert Condition.of((0,), Damage.parse(["weak:4=0.5"]), "limp").told() == (0,)
    with pytest.raises(ValueError, match="policy: must be one of keep, drop, limp"):
        Condition(policy="hop")


def test_posture_changes_only_the_walked_on_legs_cf_and_ft():
    targets = np.random.default_rng(0).uniform(-0.3, 0.3, (20, 18))
    targets[:, 2::3] = J.ft_angle()
    limps = _limps("short:2=0.75") + _limps("weak:4=0.2")
    out = posture_targets(targets, limps, M)
    changed = np.flatnonzero(np.any(out != targets, axis=0))
    assert changed.tolist() == [7, 8]  # leg 2's CF and FT; leg 4 is given up


@pytest.mark.parametrize(
    "spec",
    ["lost:4", "weak:4=0.4", "slow:0=0.5", "locked:2.cf=0.3", "free:4.cf", "short:2=0.75"],
)
def test_limp_runs_on_every_damage_kind(spec):
    result, data = run_adapt(Condition(Damage.parse([spec]), "limp"), 1, params=SHORT)
    # a damage that only loses a leg is the amputation (docs/deviations.md), recorded as one
    assert data["policy"] == "limp" and data["damage"] == ("intact" if spec == "lost:4" else spec)
    assert result.status == "ok" and math.isfinite(result.r_gp)


def test_identity_damage_under_limp_is_the_intact_run_byte_for_byte(tmp_path):
    for spec in ("weak:4=1", "short:0=1"):
        logs = {}
        for policy in ("keep", "limp"):
            out = tmp_path / f"{spec}-{policy}"
            args = ["adapt", "--damage", spec, "--policy", policy, "--seed", "3"]
            run = CliRunner().invoke(main, [*args, "--max-cycles", "9", "--out", str(out)])
            assert run.exit_code == 0, run.output
            logs[policy] = (out / "log.csv").read_bytes()
        assert logs["limp"] == logs["keep"]


def test_limp_improves_on_keep_where_the_posture_makes_up_for_the_damage():
    """A tibia shortened to three quarters: walked on in its old posture the body tilts onto
    it; with the posture re-solved the foot reaches the ground as the intact foot did."""
    d = Damage.parse(["short:4=0.75"])
    keep, _ = run_adapt(Condition(d, "keep"), 2, params=SHORT)
    limp, _ = run_adapt(Condition(d, "limp"), 2, params=SHORT)
    intact, _ = run_adapt(Condition(Damage.parse(["short:4=1"])), 2, params=SHORT)
    assert limp.r_gp > keep.r_gp
    assert abs(limp.r_gp - intact.r_gp) < abs(keep.r_gp - intact.r_gp)


def test_a_limp_scenario_is_named_and_read_back():
    s = Scenario.damaged(Damage.parse(["weak:4=0.2"]), "limp")
    assert s.lost == (4,) and s.file_tag == "weak4=0.2-limp"
    assert Scenario.from_file_tag(s.file_tag) == s and "limped on" in s.title
