import hashlib
import math
import multiprocessing as mp

import numpy as np
import pytest

from hexagait.methods.scoring import score_rhythm
from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.legs import MIRROR
from hexagait.model.rhythm import ITERATIONS_PER_MC, WAVE
from hexagait.model.robot import REPO_URDF, Morphology
from hexagait.sim.config import SimConfig
from hexagait.sim.episode import Setup, simulation
from hexagait.sim.recording import heading


def test_committed_urdf_is_the_generator_output():
    assert REPO_URDF.read_text() == Morphology().to_urdf()


def test_model_is_phantomx_scale():
    m = Morphology()
    assert 1.8 <= m.total_mass <= 2.3
    assert (m.coxa, m.femur, m.tibia) == (0.052, 0.066, 0.133)
    assert m.servo.stall_torque == 1.5 and m.servo.no_load_speed == pytest.approx(6.18)
    # mirror-image pivots
    for leg in range(6):
        x, y, yaw = m.pivot(leg)
        xm, ym, yawm = m.pivot(MIRROR[leg])
        assert (x, y, yaw) == pytest.approx((xm, -ym, -yawm))


def test_tripod_walks_forward_and_straight(scored):
    run = scored("tripod")
    p = run.recording.position
    per_mc = (p[-1, 0] - p[0, 0]) / 5
    assert per_mc >= 0.05  # at least 5 cm per MC
    assert abs(p[-1, 1] - p[0, 1]) < 0.1 * (p[-1, 0] - p[0, 0])  # drift < 10 %
    assert run.status == "ok" and not run.recording.body_contact.any()


def test_servos_never_exceed_their_no_load_speed(scored):
    """The speed-torque line stops a joint at the no-load speed (the wave swings fastest)."""
    run = scored("wave")
    q = run.recording.joint_positions
    speed = np.abs(np.diff(q, axis=0)) / SimConfig().control_dt
    assert speed.max() <= 6.18 * 1.05
    assert speed.max() > 2.0  # the swings do move the joints fast


def test_amputated_leg_is_held_clear_of_the_ground(scored):
    run = scored("wave", (4,))
    assert not run.recording.contacts[:, 4].any()
    assert run.recording.contacts[:, [0, 1, 2, 3, 5]].mean() > 0.5


def _trajectory_hash(_=None) -> str:
    run = score_rhythm(WAVE, Condition.of((0,)), 5, Setup())
    h = hashlib.sha256()
    for a in (run.recording.position, run.recording.quaternion, run.recording.cf_torque):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def test_same_inputs_give_identical_trajectories_in_this_and_a_spawned_process():
    here = [_trajectory_hash(), _trajectory_hash()]
    with mp.get_context("spawn").Pool(1) as pool:
        there = pool.map(_trajectory_hash, [0])
    assert here[0] == here[1] == there[0]


@pytest.mark.parametrize("leg", [0, 4, 2])
def test_left_right_consistency_of_scores(leg):
    """Losing a right leg and walking the mirrored rhythm scores like the left case.

    With the torque servo and compliant feet the engine is mirror-symmetric to well within
    a percent (docs/fidelity.md); the issue's bound is 2 %.
    """
    left = score_rhythm(WAVE, Condition.of((leg,))).r_gp
    right = score_rhythm(WAVE.mirrored(), Condition.of((MIRROR[leg],))).r_gp
    assert left > 0 and right > 0
    assert abs(right - left) / left < 0.02


def test_tip_over_and_blow_up_are_detected_and_not_scored():
    tipped = score_rhythm(WAVE, NO_DAMAGE, 5, Setup(sim=SimConfig(tip_over_cos=1.1)))
    assert tipped.status == "tipped_over" and tipped.r_gp is None
    assert tipped.recording.n < 5 * ITERATIONS_PER_MC  # stopped early
    blown = score_rhythm(WAVE, NO_DAMAGE, 5, Setup(sim=SimConfig(blow_up_speed=0.0)))
    assert blown.status == "blew_up" and blown.r_gp is None


def test_heading_of_a_yawed_body():
    yaw = np.array([0.0, math.pi / 2, -math.pi / 4])
    q = np.stack([0 * yaw, 0 * yaw, np.sin(yaw / 2), np.cos(yaw / 2)], 1)
    np.testing.assert_allclose(heading(q), np.stack([np.cos(yaw), np.sin(yaw)], 1), atol=1e-12)


def test_one_client_per_process_is_reused(setup):
    assert simulation(setup) is simulation(setup)


def test_gui_mode_asks_for_the_window_and_paces_to_real_time(monkeypatch):
    import time

    from hexagait.model.primitives import JointMapping
    from hexagait.sim import episode
    from hexagait.sim import world as sim

    modes = []
    real_connect = sim.pybullet.connect

    def fake_connect(mode, *args, **kwargs):  # CI has no display: record, then go headless
        modes.append(mode)
        return real_connect(sim.pybullet.DIRECT)

    monkeypatch.setattr(sim.pybullet, "connect", fake_connect)
    s = sim.Simulation(gui=True)
    try:
        assert modes == [sim.pybullet.GUI]
        targets = JointMapping().joint_targets(
            np.zeros((20, 6)), -np.ones((20, 6)), np.zeros(6, bool)
        )
        s.reset(targets[0])
        t = time.perf_counter()
        s.advance(targets)
        assert time.perf_counter() - t >= 20 * s.config.control_dt
    finally:
        s.close()
    # a setup with gui=True opens the window; --gui on a run command makes such a setup
    modes.clear()
    try:
        assert episode.simulation(Setup(gui=True)).gui and modes == [sim.pybullet.GUI]
    finally:
        episode.simulation(Setup())  # the process's cached simulation is headless again
    from click.testing import CliRunner

    from hexagait.cli import base, main

    setup_from = base.setup_from
    seen = []

    def record(weights, sim=(), gui=False, posture="none"):
        seen.append(gui)
        raise ValueError("stop here")

    monkeypatch.setattr(base, "setup_from", record)  # what the commands call
    r = CliRunner().invoke(main, ["score", "--gui", "--gait", "tripod"])
    assert r.exit_code == 2 and seen == [True]
    assert setup_from("calibrated", (), gui=True).gui
    assert Setup(gui=True).as_dict() == Setup().as_dict()  # not part of what a run is


def test_lean_sensing_reads_less_and_scores_the_same(scored):
    lean = score_rhythm(WAVE, Condition.of((4,)), 5, Setup(), full=False)
    assert lean.r_gp == scored("wave", (4,)).r_gp  # reading sensors does not touch the physics
    assert lean.recording.contacts is None and lean.recording.joint_positions is None
