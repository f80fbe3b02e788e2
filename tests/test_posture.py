"""The posture after a loss (``model.posture``): its geometry's invariants and where it acts."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from hexagait.cli import main
from hexagait.model import ITERATIONS_PER_MC, Damage, JointMapping, Morphology, check_walkable
from hexagait.model.legs import N_LEGS
from hexagait.model.posture import (
    MAX_BC_SHIFT,
    MIN_KNEE,
    MIN_LOST,
    NONE,
    RECENTRE,
    centre_of_mass,
    feet,
    hull,
    leg_angles,
    recentre,
    stance_loads,
    support,
    support_margin,
)
from hexagait.model.rules import NotWalkable
from hexagait.sim import Setup, damaged_setup

M, J = Morphology(), JointMapping()
#: The servos' range (rad): the AX-12A's 300 degrees, the URDF's joint limits.
SERVO_RANGE = 2.6


def _walkable(size: int) -> list[tuple[int, ...]]:
    out = []
    for legs in itertools.combinations(range(N_LEGS), size):
        try:
            check_walkable(legs)
        except NotWalkable:
            continue
        out.append(legs)
    return out


PAIRS = _walkable(2)
LOSSES = _walkable(1) + PAIRS


def test_stance_loads_balance_the_weight():
    """The static loads carry the weight with no moment about the COM; a foot of a lifted
    leg carries nothing."""
    for lost in PAIRS:
        posture = recentre(lost, M, J)
        loads, torques = stance_loads(
            lost, M, J, posture, lifted=(max(set(range(N_LEGS)) - set(lost)),)
        )
        q = leg_angles(lost, J, posture)
        f, com = feet(M, q)[:, :2], centre_of_mass(M, q)
        assert loads.sum() == pytest.approx(M.total_mass * 9.81)
        assert np.allclose(loads @ (f - com), 0.0, atol=1e-9)
        assert np.all(loads[list(lost)] == 0.0)


def test_nine_pairs_are_walkable():
    assert len(PAIRS) == 9  # 15 pairs, six leave a side with one leg


def test_margin_of_a_square_is_its_half_side():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    assert len(hull(square)) == 4
    assert support_margin(square, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert support_margin(square, np.array([0.5, 0.2])) == pytest.approx(0.2)
    assert support_margin(square, np.array([0.5, -0.1])) == pytest.approx(-0.1)
    assert support_margin(square[:2], np.array([0.5, 0.0])) == -np.inf


@pytest.mark.parametrize("lost", PAIRS, ids=lambda t: "+".join(map(str, t)))
def test_recentred_support_holds_the_com_for_every_walkable_pair(lost):
    """The invariant: every remaining foot at mid-stance, the COM lies inside their support
    polygon by at least five foot radii, and never by less than without the posture."""
    before = support(lost, M, J)
    after = support(lost, M, J, recentre(lost, M, J))
    assert after.margin >= 5 * M.foot_radius
    assert after.margin >= before.margin - 1e-9


@pytest.mark.parametrize("lost", LOSSES, ids=lambda t: "+".join(map(str, t)))
def test_recentre_moves_the_centroid_under_the_com_as_far_as_the_limits_let(lost):
    """Where no limit binds, the remaining feet's centroid ends under the COM (to a tenth of
    a millimetre); where one binds, it ends nearer than it started."""
    if len(lost) < MIN_LOST:
        return  # a single loss keeps its posture (test_nothing_lost_nothing_moved)
    posture = recentre(lost, M, J)
    before = support(lost, M, J)
    after = support(lost, M, J, posture)
    gap_before = np.hypot(*np.subtract(before.com, before.centroid))
    gap_after = np.hypot(*np.subtract(after.com, after.centroid))
    q = leg_angles(lost, J, posture)
    bound = any(abs(b) >= MAX_BC_SHIFT - 1e-12 for b in posture.bc) or any(
        q[leg, 2] >= -MIN_KNEE - 1e-9 for leg in range(N_LEGS) if leg not in lost
    )
    assert gap_after <= gap_before + 1e-12
    if not bound:
        assert gap_after < 1e-4


@pytest.mark.parametrize("lost", LOSSES, ids=lambda t: "+".join(map(str, t)))
def test_joint_targets_keep_their_limits(lost):
    """BC turns by at most MAX_BC_SHIFT, the knee stays bent by MIN_KNEE, every target within
    the servo's range, the stance foot at the intact stance height, lost legs untouched."""
    posture = recentre(lost, M, J)
    assert all(abs(b) <= MAX_BC_SHIFT + 1e-12 for b in posture.bc)
    assert all(posture.bc[j] == posture.cf[j] == posture.ft[j] == 0.0 for j in lost)
    left = [leg for leg in range(N_LEGS) if leg not in lost]
    q = leg_angles(lost, J, posture)
    assert np.all(q[left, 2] <= -MIN_KNEE + 1e-9)
    height = feet(M, leg_angles((), J))[0, 2]
    assert np.allclose(feet(M, q)[left, 2], height, atol=1e-9)
    # a whole cycle's targets, every amplitude of BC and CF
    mapping = JointMapping(posture=RECENTRE)
    u = np.linspace(-1.0, 1.0, 41)
    bc, cf = np.meshgrid(u, u)
    grid = np.stack([bc.ravel()] * N_LEGS, -1), np.stack([cf.ravel()] * N_LEGS, -1)
    amp = np.zeros(N_LEGS, bool)
    amp[list(lost)] = True
    targets = mapping.joint_targets(*grid, amp)
    assert np.all(np.abs(targets) <= SERVO_RANGE)


@pytest.mark.parametrize("lost", LOSSES, ids=lambda t: "+".join(map(str, t)))
def test_remaining_feet_stay_clear_of_each_other(lost):
    """Over both legs' whole sweeps, no two remaining feet come nearer than three quarters of
    the intact robot's closest approach."""
    u = np.linspace(-1.0, 1.0, 21)

    def closest(legs, posture) -> float:
        at = [feet(M, leg_angles(legs, J, posture, float(v)))[:, :2] for v in u]
        left = [leg for leg in range(N_LEGS) if leg not in legs]
        return min(
            float(np.hypot(*(at[i][a] - at[k][b])))
            for a, b in itertools.combinations(left, 2)
            for i in range(len(u))
            for k in range(len(u))
        )

    assert closest(lost, recentre(lost, M, J)) >= 0.75 * closest((), None)


def test_nothing_lost_nothing_moved():
    assert recentre((), M, J).is_identity
    assert all(recentre((leg,), M, J).is_identity for leg in range(N_LEGS))  # a single loss
    assert not any(recentre(lost, M, J).is_identity for lost in ((0, 1), (2, 3), (0, 5)))
    bc, cf = np.random.default_rng(0).uniform(-1, 1, (2, 50, N_LEGS))
    amp = np.zeros((50, N_LEGS), bool)
    assert np.array_equal(
        JointMapping(posture=RECENTRE).joint_targets(bc, cf, amp), J.joint_targets(bc, cf, amp)
    )


def test_none_is_todays_mapping_exactly():
    """``posture none``: the same targets as the thesis's mapping, the same recorded settings
    (no posture key) and the same Setup record."""
    rng = np.random.default_rng(1)
    bc, cf = rng.uniform(-1, 1, (2, 200, N_LEGS))
    amp = rng.random((200, N_LEGS)) < 0.3
    bound = JointMapping(posture=NONE, design=replace(M, body_mass=1.5))
    assert np.array_equal(bound.joint_targets(bc, cf, amp), J.joint_targets(bc, cf, amp))
    assert "posture" not in J.as_dict() and "design" not in J.as_dict()
    assert JointMapping(posture=RECENTRE).as_dict()["posture"] == RECENTRE
    assert "design" not in JointMapping(posture=RECENTRE, design=M).as_dict()
    assert Setup().as_dict() == Setup(mapping=JointMapping(posture=NONE)).as_dict()


def test_posture_acts_only_on_the_rows_with_lost_legs():
    """A damage vector that changes over time (the rules' loss instant): rows without a loss
    keep the thesis's targets, rows with one get the posture."""
    bc, cf = np.random.default_rng(2).uniform(-1, 1, (2, 10, N_LEGS))
    amp = np.zeros((10, N_LEGS), bool)
    amp[5:, [0, 1]] = True
    got = JointMapping(posture=RECENTRE).joint_targets(bc, cf, amp)
    want = J.joint_targets(bc, cf, amp)
    assert np.array_equal(got[:5], want[:5])
    assert not np.allclose(got[5:], want[5:])


def test_unknown_posture_is_refused_naming_it():
    with pytest.raises(ValueError, match="^posture: must be one of none, recentre"):
        JointMapping(posture="lean")


def test_setup_binds_the_posture_to_its_robot():
    """The posture is solved for the Setup's morphology, also after a shortened leg."""
    heavy = replace(M, body_mass=1.5)
    setup = Setup(morphology=heavy, mapping=JointMapping(posture=RECENTRE))
    assert setup.mapping.design == heavy
    short = damaged_setup(setup, Damage.parse(["short:4=0.8"]))
    assert short.mapping.design == short.morphology != heavy
    assert Setup().mapping.design is None  # none: nothing to bind, the record unchanged


def test_com_of_the_intact_robot_is_its_centre():
    q = leg_angles((), J)
    assert np.allclose(centre_of_mass(M, q), 0.0, atol=1e-12)
    assert np.allclose(feet(M, q)[:, :2].mean(axis=0), 0.0, atol=1e-12)


def test_cli_records_the_posture(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(
        main,
        ["score", "--gait", "wave", "--leg", "0", "--leg", "1", "--cycles", "5",
         "--posture", "recentre", "--out", str(out), "--json"],
    )  # fmt: skip
    assert result.exit_code in (0, 3), result.output
    sidecar = json.loads((out / "log.json").read_text())
    assert sidecar["setup"]["joint_mapping"]["posture"] == RECENTRE
    bad = CliRunner().invoke(main, ["score", "--posture", "lean"])
    assert bad.exit_code == 2 and "--posture" in bad.output


def test_the_rules_take_the_posture_at_the_loss_instant():
    """The rule method's trajectory: the intact stance up to the loss, the posture from it."""
    from hexagait.methods.adapt import AdaptParams, simulate_rhythm, trajectory_of

    at = 2 * ITERATIONS_PER_MC + 100
    rhythm = simulate_rhythm((0, 1), at, AdaptParams(max_cycles=12))
    plain = trajectory_of(rhythm, J).targets
    posed = trajectory_of(rhythm, JointMapping(posture=RECENTRE)).targets
    assert np.array_equal(posed[:at], plain[:at])
    assert np.all(np.any(posed[at:] != plain[at:], axis=1))
