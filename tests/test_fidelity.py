"""The convergence study (hexagait.checks.fidelity) and the slip measurement (hexagait.sim.slip)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from hexagait.checks.fidelity import RANDOM_WALKS, Walk, panel, run_fidelity
from hexagait.cli import main
from hexagait.infra.parallel import make_executor
from hexagait.model.legs import MIRROR
from hexagait.model.rhythm import TRIPOD, WAVE, P
from hexagait.model.robot import Morphology
from hexagait.sim.episode import Setup
from hexagait.sim.recording import Recording
from hexagait.sim.slip import foot_positions, kinematic_slip, measured_slip


def test_panel_has_reference_gaits_six_rhythms_random_rhythms_and_their_mirrors():
    walks = panel()
    mirrored = [w for w in walks if w.mirror_of]
    intact = {w.name for w in walks if not w.amputated and not w.mirror_of}
    assert {"tripod-intact", "ripple-intact", "wave-intact"} <= intact
    assert len(mirrored) >= 6 + 2 * RANDOM_WALKS
    by_name = {w.name: w for w in walks}
    for w in mirrored:
        twin = by_name[w.mirror_of]
        assert w.amputated == tuple(MIRROR[leg] for leg in twin.amputated)
        assert w.rhythm.phases == twin.rhythm.mirrored().phases
    # the random rhythms are seeded: the same panel every time, within the rhythm's ranges
    random = [w for w in walks if w.name.startswith("random-")]
    assert len(random) == 4 * RANDOM_WALKS and walks == panel()
    assert sum(1 for w in random if w.amputated and not w.mirror_of) == RANDOM_WALKS
    for w in random:
        assert all(0 <= p < P for p in w.rhythm.phases) and P / 6 <= w.rhythm.swing <= P / 2


def test_a_ladder_compares_integrators_and_costs_rk4_four_stages():
    from hexagait.checks.fidelity import evaluations, rung_config, rungs, setting_name
    from hexagait.sim.config import SimConfig

    ladder = rungs([(0.005, 5), (0.0025, 5, "RK4")])
    assert ladder == [(0.005, 5, None), (0.0025, 5, "RK4")]
    mujoco = SimConfig(engine="mujoco")
    assert rung_config(mujoco, ladder[1]).mujoco_integrator == "RK4"
    assert evaluations(rung_config(mujoco, ladder[1])) == 8
    assert evaluations(rung_config(SimConfig(), ladder[1])) == 2  # PyBullet: one stage
    assert setting_name(*ladder[1]) == "dt=2.5ms,it=5,RK4"


def test_fidelity_compares_with_the_finest_and_recommends_the_cheapest_within_tolerance():
    walks = (
        Walk("tripod-intact", TRIPOD, ()),
        Walk("wave-leg4", WAVE, (4,)),
        Walk("wave-leg5", WAVE.mirrored(), (5,), "wave-leg4"),
    )
    data = run_fidelity(Setup(), make_executor("inline"), [(0.005, 5), (0.00125, 10)], walks)
    finest = data["settings"][-1]
    assert data["finest"] == finest["name"] == "dt=1.25ms,it=10"
    assert finest["deviation"]["r_gp"]["worst"] == 0.0
    coarse = data["settings"][0]
    assert coarse["steps_per_iteration"] == 1 and finest["steps_per_iteration"] == 4
    # the servo converges: the coarse setting is within tolerance and therefore recommended
    assert coarse["deviation"]["r_gp"]["worst"] < 0.05
    assert data["recommended"] == coarse["name"]
    # mirrored amputations agree (the issue asks for 3 % at worst)
    assert coarse["mirror"]["worst"] < 0.03
    json.dumps(data, allow_nan=False)  # the JSON is strict


def test_fidelity_cli_rejects_a_bad_ladder(tmp_path):
    r = CliRunner().invoke(main, ["fidelity", "--ladder", "0.005", "--out", str(tmp_path)])
    assert r.exit_code == 2 and "PHYSICS_DT:ITERATIONS" in r.output
    r = CliRunner().invoke(main, ["fidelity", "--ladder", "0.005:5,0.003:5"])
    assert r.exit_code == 2 and "does not divide" in r.output


def _recording(feet_xy: np.ndarray, body_x: np.ndarray) -> Recording:
    n = len(body_x) - 1
    pos = np.zeros((n + 1, 3))
    pos[:, 0] = body_x
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n + 1, 1))
    return Recording(
        position=pos,
        quaternion=quat,
        cf_torque=np.zeros((n, 6)),
        contacts=np.ones((n, 6), bool),
        body_contact=np.zeros(n, bool),
        targets=np.zeros((n, 18)),
        foot_contact_xy=feet_xy,
    )


def test_measured_slip_is_foot_sliding_over_body_travel():
    n = 11
    body = np.linspace(0.0, 0.1, n + 1)  # 10 cm
    feet = np.zeros((n, 6, 2))
    feet[:, 0, 0] = np.linspace(0.0, 0.05, n)  # one foot slides 5 cm over 10 steps
    slip = measured_slip(_recording(feet, body), np.ones(6, bool))
    # six feet each see 10 steps of the body moving 0.1 / 11 m; one foot slid 5 cm
    assert slip.travel == pytest.approx(6 * 10 * 0.1 / 11, rel=1e-9)
    assert slip.sliding == pytest.approx(0.05)
    assert slip.ratio == pytest.approx(0.05 / (6 * 10 * 0.1 / 11))


def test_kinematics_of_a_rigid_body_translation_has_no_inherent_slip():
    """Feet that all move backwards in the body frame by the same amount are consistent with
    one body translation: nothing slides. Opposite BC rotations on one leg pair are not."""
    m = Morphology()
    n = 20
    q = np.zeros((n, 18))
    q[:, 2::3] = -1.32
    feet = foot_positions(q, m)
    assert feet.shape == (n, 6, 2)
    # the middle-left foot points along +y at BC 0
    assert feet[0, 4, 1] > 0.1 and abs(feet[0, 4, 0]) < 1e-12
    contacts = np.ones((n, 6), bool)
    assert kinematic_slip(q, contacts, np.ones(6, bool), m).sliding == pytest.approx(0.0)
    twist = q.copy()
    twist[:, 0] = np.linspace(0, 0.2, n)  # leg 0 turns about its BC axis, the others stand
    assert kinematic_slip(twist, contacts, np.ones(6, bool), m).sliding > 0.0


@pytest.mark.parametrize("command", [["score", "--gait", "tripod"], ["miguel", "--leg", "4"]])
def test_slip_ratio_is_in_the_json_of_the_run_commands(tmp_path, command):
    r = CliRunner().invoke(main, [*command, "--json", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    assert 0.0 < data["slip_ratio"] < 1.0 and math.isfinite(data["slip_ratio_kinematic"])
