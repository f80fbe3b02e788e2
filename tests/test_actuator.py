"""The physical servo (hexagait.model.actuator) and the ``--sim NAME=VALUE`` settings."""

from __future__ import annotations

import numpy as np
import pytest

from hexagait.methods.scoring import score_rhythm
from hexagait.model.actuator import duty, servo_arrays, servo_torque, uniform_servos
from hexagait.model.condition import NO_DAMAGE
from hexagait.model.rhythm import TRIPOD
from hexagait.model.robot import Servo
from hexagait.sim.config import SimConfig, apply_sim_options
from hexagait.sim.episode import Setup


def _one(**kw):
    s = Servo(**kw)
    return servo_arrays(s.stall_torque, s.no_load_speed, s.compliance_slope, s.compliance_margin)


def test_torque_falls_along_the_speed_torque_line():
    servo = _one(compliance_margin=0.0)
    big_error = np.array([1.0])
    # full duty: stall torque at rest, half of it at half the no-load speed, none at no-load
    for speed, expected in ((0.0, 1.5), (3.09, 0.75), (6.18, 0.0)):
        tau = servo_torque(big_error, np.zeros(1), np.array([speed]), servo)
        assert tau[0] == pytest.approx(expected)
    # back-driven beyond the line, the current limit holds the torque at stall
    assert servo_torque(big_error, np.zeros(1), np.array([-20.0]), servo)[0] == pytest.approx(1.5)


def test_position_loop_has_a_dead_band_and_saturates_after_the_slope():
    servo = _one()
    margin, slope = Servo().compliance_margin, Servo().compliance_slope
    assert duty(np.array([0.9 * margin]), servo)[0] == 0.0
    assert duty(np.array([margin + slope / 2]), servo)[0] == pytest.approx(0.5)
    assert duty(np.array([-(margin + 2 * slope)]), servo)[0] == -1.0
    assert Servo().stiffness == pytest.approx(1.5 / 0.162)
    assert Servo().damping == pytest.approx(1.5 / 6.18)


def test_an_unpowered_joint_gives_no_torque():
    s = uniform_servos(Servo())
    off = servo_arrays(
        s.stall_torque, 1 / s.inv_no_load_speed, 1 / s.gain, s.margin, enabled=np.arange(18) != 4
    )
    tau = servo_torque(np.ones(18), np.zeros(18), np.zeros(18), off)
    assert tau[4] == 0.0 and np.all(tau[np.arange(18) != 4] > 0)


def test_sim_options_set_fields_and_servo_constants():
    cfg, model = apply_sim_options(
        [
            "physics_dt=0.00041667",
            "solver_iterations=20",
            "ground_friction=1.5",
            "servo.armature=0.005",
            "model.body_mass=1.104",
        ]
    )
    assert cfg.steps_per_iteration == 12 and cfg.step_dt == pytest.approx(0.005 / 12)
    assert cfg.solver_iterations == 20 and cfg.ground_friction == 1.5
    assert model.servo.armature == 0.005 and model.body_mass == 1.104


@pytest.mark.parametrize(
    "option, message",
    [
        ("physics_dt=0.003", "does not divide"),
        ("solver_iterations=2.5", "must be an integer"),
        ("solver_iterations=0", "at least 1"),
        ("ground_friction=abc", "must be a number"),
        ("ground_friction=nan", "finite"),
        ("friction=1", "valid names: mc_seconds, physics_dt"),
        ("servo.colour=1", "valid names"),
        ("physics_dt", "expected NAME=VALUE"),
        ("servo.no_load_speed=0", "must be positive"),
        ("model.body_mass=0", "must be positive"),
        ("model.servo=1", "valid names"),
    ],
)
def test_bad_sim_options_get_one_line_errors(option, message):
    with pytest.raises(ValueError, match=message) as e:
        apply_sim_options([option])
    assert "\n" not in str(e.value)


def test_results_converge_with_the_physics_step():
    """The servo has no step-dependent parameter: halving the step twice moves the intact
    tripod's r_GP by well under the 2 % the fidelity study asks of the default setting."""
    coarse = score_rhythm(TRIPOD, NO_DAMAGE, 5, Setup(), full=False).r_gp
    fine = score_rhythm(
        TRIPOD, NO_DAMAGE, 5, Setup(sim=SimConfig(physics_dt=0.00125)), full=False
    ).r_gp
    assert abs(coarse - fine) / fine < 0.02
