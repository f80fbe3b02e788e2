"""Batched open-loop episodes (hexagait.sim.mujoco_batch via episode.play_batch) against the
per-step path: the same physics calls in the same order, so the same recordings."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import needs_mujoco

from hexagait.methods.scoring import score_rhythms
from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.damage import Damage
from hexagait.model.legs import damage_vector
from hexagait.model.rhythm import ITERATIONS_PER_MC, REFERENCE_GAITS, GaitRhythm, P
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim.config import SimConfig
from hexagait.sim.episode import Setup, damaged_setup, play, play_batch, score

#: The bound the batched path keeps against the per-step path: r_GP's relative difference.
#: (Measured: 0, the recordings are bit for bit the same.)
R_GP_BOUND = 1e-9


def _walks() -> list[tuple[GaitRhythm, tuple[int, ...], Damage | None]]:
    rng = np.random.default_rng(3)
    walks: list[tuple[GaitRhythm, tuple[int, ...], Damage | None]] = [
        (g, (), None) for g in REFERENCE_GAITS.values()
    ]
    walks.append((REFERENCE_GAITS["wave"], (0,), None))
    for _ in range(2):
        rhythm = GaitRhythm(tuple(rng.uniform(0, P, 6)), float(rng.uniform(P / 6, P / 2)))
        walks.append((rhythm, (int(rng.integers(6)),), None))
    for spec in (["weak:0=0.3"], ["locked:2.cf=0.3"], ["short:4=0.5"], ["free:1.cf", "slow:3=0.4"]):
        walks.append((REFERENCE_GAITS["tripod"], (), Damage.parse(spec)))
    return walks


def _per_step(rhythm, amputated, setup, damage):
    """score_rhythm's lean walk on the per-step path (play with per_step)."""
    setup = damaged_setup(setup, damage)
    lost = (*amputated, *(damage.lost if damage else ()))
    tr = fixed_rhythm(rhythm, 5 * ITERATIONS_PER_MC, damage_vector(lost), setup.mapping)
    return score(tr, play(tr, setup, False, damage, per_step=True), setup)


def assert_same(a, b):
    for name in ("position", "quaternion", "cf_torque", "contacts", "joint_positions"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert (a.status, a.failed_at) == (b.status, b.failed_at)


@needs_mujoco
@pytest.mark.parametrize("integrator,dt", [("implicitfast", 0.005), ("RK4", 0.0025)])
def test_batched_rollouts_score_as_the_per_step_path(integrator, dt):
    setup = Setup(sim=SimConfig(engine="mujoco", mujoco_integrator=integrator, physics_dt=dt))
    walks = _walks()
    batched = score_rhythms([(r, Condition.of(a, d)) for r, a, d in walks], 5, setup, threads=2)
    for (rhythm, amputated, damage), b in zip(walks, batched, strict=True):
        a = _per_step(rhythm, amputated, setup, damage)
        assert a.status == b.status == "ok" and a.n == b.n
        assert abs(a.r_gp - b.r_gp) <= R_GP_BOUND * abs(a.r_gp)
        np.testing.assert_allclose(b.recording.position, a.recording.position, atol=1e-12)
        np.testing.assert_allclose(b.recording.cf_torque, a.recording.cf_torque, atol=1e-12)


@needs_mujoco
def test_full_sensing_in_batches_is_the_per_step_sensing():
    setup = Setup(sim=SimConfig(engine="mujoco"))
    walks = _walks()[2:6]
    trajectories, damages = [], []
    for rhythm, amputated, damage in walks:
        amp = damage_vector(amputated)
        trajectories.append(fixed_rhythm(rhythm, 5 * ITERATIONS_PER_MC, amp, setup.mapping))
        damages.append(damage)
    batched = play_batch(trajectories, setup, damages, threads=1, full=True)
    for tr, d, b in zip(trajectories, damages, batched, strict=True):
        a = play(tr, damaged_setup(setup, d), True, d, per_step=True)
        assert_same(play(tr, damaged_setup(setup, d), True, d), a)  # one episode: one rollout
        np.testing.assert_array_equal(b.contacts, a.contacts)
        np.testing.assert_array_equal(b.body_contact, a.body_contact)
        np.testing.assert_allclose(b.foot_contact_xy, a.foot_contact_xy, atol=1e-12)
        np.testing.assert_allclose(b.joint_positions, a.joint_positions, atol=1e-12)
        assert b.contacts.mean() > 0.3  # feet do touch


@needs_mujoco
@pytest.mark.parametrize("change", [{"tip_over_cos": 1.1}, {"blow_up_speed": 0.0}])
def test_failures_are_found_at_the_per_step_paths_check_points(change):
    setup = Setup(sim=SimConfig(engine="mujoco", **change))
    wave = REFERENCE_GAITS["wave"]
    (b,) = score_rhythms([(wave, NO_DAMAGE)], 5, setup)
    a = _per_step(wave, (), setup, None)
    assert a.status == b.status != "ok"
    assert a.recording.failed_at == b.recording.failed_at and a.n == b.n
    assert b.r_gp is None


@needs_mujoco
def test_mujoco_is_the_batched_engine_and_its_hook_is_the_rollout():
    from hexagait.sim.engines import ENGINES
    from hexagait.sim.episode import simulation

    assert ENGINES["mujoco"].capabilities.batched and not ENGINES["pybullet"].capabilities.batched
    setup = Setup(sim=SimConfig(engine="mujoco"))
    tr = fixed_rhythm(
        REFERENCE_GAITS["wave"], 2 * ITERATIONS_PER_MC, damage_vector(()), setup.mapping
    )
    (hooked,) = simulation(setup).play_batch([tr.targets], full=True, threads=2)
    assert_same(hooked, play(tr, setup, True, per_step=True))


def test_play_batch_on_pybullet_is_play_one_by_one():
    setup = Setup()
    tr = fixed_rhythm(
        REFERENCE_GAITS["tripod"], 5 * ITERATIONS_PER_MC, damage_vector(()), setup.mapping
    )
    damage = Damage.parse(["weak:0=0.5"])
    (b,) = play_batch([tr], setup, [damage])
    a = play(tr, setup, False, damage)
    np.testing.assert_array_equal(a.position, b.position)
    with pytest.raises(ValueError, match="damages"):
        play_batch([tr], setup, [])


@needs_mujoco
def test_adapts_open_loop_walk_is_one_rollout_the_per_step_recording(monkeypatch):
    """adapt's amputation is in its trajectory (no damage object), so its walk is batched
    whatever its amputation instant: the same recording and the same run as per step."""
    from hexagait.methods import adapt
    from hexagait.sim import episode

    setup = Setup(sim=SimConfig(engine="mujoco"))
    batched, summary = adapt.run_adapt(Condition.of((4,)), 3, setup)
    monkeypatch.setattr(episode, "batched", lambda _setup: False)
    per_step, summary_steps = adapt.run_adapt(Condition.of((4,)), 3, setup)
    assert_same(batched.recording, per_step.recording)
    assert batched.r_gp == per_step.r_gp and summary == summary_steps
