"""The Gymnasium environments: the same simulation and scores as the commands, determinism,
damage, vector environments and Gymnasium's own checker."""

from __future__ import annotations

import json
import math

import gymnasium
import numpy as np
import pytest
from click.testing import CliRunner
from gymnasium.utils.env_checker import check_env

from hexagait.cli import main
from hexagait.gym import HEXAPOD_ID, RHYTHM_ID
from hexagait.gym.hexapod import INFO_TERMS
from hexagait.model.damage import Damage
from hexagait.model.legs import damage_vector
from hexagait.model.rhythm import ITERATIONS_PER_MC, TRIPOD
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim.config import SimConfig
from hexagait.sim.episode import Setup, damaged_setup, play, score
from hexagait.sim.recording import Recording, check_failure
from hexagait.sim.reward import reward_terms, step_terms

ENGINES = ("pybullet", "mujoco")
MC = ITERATIONS_PER_MC


def cli_r_gp(tmp_path, *args: str) -> float | None:
    res = CliRunner().invoke(
        main, ["score", *args, "--json", "--out", str(tmp_path / "score")], catch_exceptions=False
    )
    assert res.exit_code == 0, res.output
    return json.loads(res.output)["r_gp"]


def tripod_targets(amputated=(), n: int = 5 * MC) -> np.ndarray:
    return fixed_rhythm(TRIPOD, n, damage_vector(amputated), Setup().mapping).targets


def walk(env, actions, **reset) -> tuple[list, list, dict]:
    obs, info = env.reset(**reset)
    observations, rewards = [obs], []
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        observations.append(obs)
        rewards.append(r)
        if terminated or truncated:
            break
    return observations, rewards, info


# -- Gymnasium's checker ---------------------------------------------------------------------
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("env_id", [HEXAPOD_ID, RHYTHM_ID])
def test_check_env_passes(env_id, engine):
    kwargs = {"max_trials": 3} if env_id == RHYTHM_ID else {"max_cycles": 1}
    env = gymnasium.make(env_id, engine=engine, **kwargs)
    check_env(env.unwrapped, skip_render_check=True)


# -- the same simulation and the same scores as the commands ---------------------------------
@pytest.mark.parametrize("damage", [(), ("lost:0", "weak:4=0.5")])
def test_open_loop_tripod_gives_score_r_gp_to_the_last_digit(tmp_path, damage):
    env = gymnasium.make(HEXAPOD_ID)
    lost = Damage.parse(damage).lost
    _, rewards, info = walk(env, tripod_targets(lost), options={"damage": list(damage)})
    assert len(rewards) == 5 * MC
    flags = [x for d in damage for x in ("--damage", d)]
    expected = cli_r_gp(tmp_path, "--gait", "tripod", *flags)
    assert info["r_gp"] == expected
    # the per-step rewards are the log's reward, iteration by iteration (to rounding)
    result = env.unwrapped.result()
    np.testing.assert_allclose(rewards, result.reward, rtol=1e-9, atol=1e-9)
    assert set(INFO_TERMS) <= set(info)
    np.testing.assert_allclose([info[t] for t in INFO_TERMS], result.weighted[-1], rtol=1e-9)


def test_residual_zero_is_the_cpg_and_mujoco_matches_score(tmp_path):
    env = gymnasium.make(HEXAPOD_ID, residual=True, engine="mujoco")
    zeros = np.zeros((5 * MC, 18))
    _, _, info = walk(env, zeros)
    assert info["r_gp"] == cli_r_gp(tmp_path, "--gait", "tripod", "--engine", "mujoco")


PHASES = (0.3, 3.5, 3.3, 0.1, 0.2, 3.4)


@pytest.mark.parametrize("damage", [(), ("lost:0",), ("weak:4=0.4", "short:2=0.75")])
def test_rhythm_step_gives_score_r_gp(tmp_path, damage):
    env = gymnasium.make(RHYTHM_ID, max_trials=2)
    env.reset(options={"damage": list(damage)})
    swing = 2.9
    obs, reward, terminated, truncated, info = env.step(np.array([*PHASES, swing]))
    flags = [x for d in damage for x in ("--damage", d)]
    lost = Damage.parse(damage).lost
    phases = ",".join("-" if leg in lost else repr(p) for leg, p in enumerate(PHASES))
    expected = cli_r_gp(tmp_path, "--phases", phases, "--swing", repr(swing), *flags)
    assert reward == expected == info["r_gp"] == obs[0]
    assert not terminated and not truncated
    assert info["damage"] == Damage.parse(damage).spec
    assert math.isclose(
        sum(
            info[f"reward_{n}"]
            for n in ("forward", "acceleration", "effort", "heading", "unwanted")
        ),
        reward,
        rel_tol=1e-9,
    )
    env.step(np.array([*PHASES, swing]))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([*PHASES, swing]))


def test_damage_at_injects_mid_episode_as_play_does():
    at, spec = 300, ["weak:4=0.3", "lost:0"]
    env = gymnasium.make(HEXAPOD_ID)
    n = 5 * MC
    amputated = np.zeros((n, 6), bool)
    amputated[at:, 0] = True
    tr = fixed_rhythm(TRIPOD, n, amputated, Setup().mapping)
    _, _, info = walk(env, tr.targets, options={"damage": spec, "damage_at": at})
    setup = Setup()
    expected = score(tr, play(tr, setup, True, Damage.parse(spec), at), setup)
    assert info["r_gp"] == expected.r_gp


def test_rhythm_damage_at_counts_trials():
    env = gymnasium.make(RHYTHM_ID, max_trials=2, damage=["lost:4"], damage_at=1)
    env.reset()
    _, _, _, _, first = env.step(np.array([*TRIPOD.phases, TRIPOD.swing]))
    _, _, _, truncated, second = env.step(np.array([*TRIPOD.phases, TRIPOD.swing]))
    assert (first["damage"], second["damage"], truncated) == ("intact", "lost:4", True)
    assert first["r_gp"] != second["r_gp"]


# -- determinism and vector environments ------------------------------------------------------
def test_reset_with_a_seed_repeats_the_episode_bit_for_bit():
    env = gymnasium.make(HEXAPOD_ID, max_cycles=1, start_noise=0.05)
    rng = np.random.default_rng(0)
    actions = rng.uniform(env.action_space.low, env.action_space.high, (120, 18))
    a = walk(env, actions, seed=7)
    b = walk(env, actions, seed=7)
    c = walk(env, actions, seed=8)
    assert all(np.array_equal(x, y) for x, y in zip(a[0], b[0], strict=True))
    assert a[1] == b[1]
    assert not np.array_equal(a[0][0], c[0][0])  # the seed draws the start perturbation


def test_async_vector_env_of_two_equals_two_single_envs():
    kwargs = {"max_cycles": 1, "start_noise": 0.02}
    rng = np.random.default_rng(1)
    low, high = Setup().mapping.joint_ranges()
    actions = rng.uniform(low, high, (60, 2, 18))
    singles = []
    for i in range(2):
        env = gymnasium.make(HEXAPOD_ID, **kwargs)
        singles.append(walk(env, actions[:, i], seed=10 + i))
    vec = gymnasium.vector.AsyncVectorEnv(
        # "module:id" imports hexagait.gym (and so registers the ids) in each worker
        [lambda: gymnasium.make(f"hexagait.gym:{HEXAPOD_ID}", **kwargs)] * 2,
        context="spawn",
    )
    try:
        obs, _ = vec.reset(seed=10)  # seeds 10 and 11
        observations, rewards = [obs], []
        for a in actions:
            obs, r, _, _, _ = vec.step(a)
            observations.append(obs)
            rewards.append(r)
    finally:
        vec.close()
    for i in range(2):
        assert np.array_equal(np.array(singles[i][0]), np.array(observations)[:, i])
        assert np.array_equal(np.array(singles[i][1]), np.array(rewards)[:, i])


# -- faults --------------------------------------------------------------------------------
def test_errors_name_the_parameter():
    with pytest.raises(ValueError, match="damage: 'weak:9=0.5'"):
        gymnasium.make(HEXAPOD_ID, damage=["weak:9=0.5"])
    env = gymnasium.make(HEXAPOD_ID, max_cycles=1)
    with pytest.raises(ValueError, match="reset options"):
        env.reset(options={"damages": ["lost:0"]})
    with pytest.raises(ValueError, match="damage_at"):
        env.reset(options={"damage_at": -1})
    with pytest.raises(ValueError, match="amputated|walk|side"):
        env.reset(options={"damage": ["lost:0", "lost:2"]})
    with pytest.raises(ValueError, match="max_cycles"):
        gymnasium.make(HEXAPOD_ID, max_cycles=0)


def test_two_envs_in_one_process_cannot_share_the_engine_unnoticed():
    a = gymnasium.make(HEXAPOD_ID, max_cycles=1)
    b = gymnasium.make(HEXAPOD_ID, max_cycles=1)
    a.reset()
    b.reset()
    target = tripod_targets(n=1)[0]
    with pytest.raises(RuntimeError, match="AsyncVectorEnv"):
        a.step(target)
    b.step(target)


def test_a_tip_over_terminates_with_the_engines_status():
    # a strict tip-over threshold: the walking tripod's slight roll counts as tipping over
    env = gymnasium.make(HEXAPOD_ID, sim=["tip_over_cos=0.99999"])
    _, rewards, info = walk(env, tripod_targets())
    assert info["status"] == "tipped_over" and math.isnan(info["r_gp"])
    assert len(rewards) < 5 * MC
    with pytest.raises(RuntimeError, match="reset"):
        env.step(tripod_targets(n=1)[0])


# -- the fast paths are the array code's numbers ----------------------------------------------
def test_step_terms_equal_reward_terms_rows():
    setup = Setup()
    tr = fixed_rhythm(TRIPOD, MC, damage_vector((0,)), setup.mapping)
    rec = play(tr, damaged_setup(setup, None), True)
    functional = ~tr.amputated
    batch = reward_terms(rec, functional)
    for k in (0, 1, 50, MC - 1):
        one = step_terms(
            rec.position[k],
            rec.position[k + 1],
            rec.quaternion[k],
            rec.quaternion[k + 1],
            rec.cf_torque[k],
            functional[k],
            None if k == 0 else rec.position[k] - rec.position[k - 1],
        )
        np.testing.assert_allclose(one, batch[k], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "pos, orn",
    [
        ([0, 0, 0.1], [0, 0, 0, 1]),  # upright
        ([0, 0, 0.1], [0.6, 0, 0, 0.8]),  # rolled past 60 degrees
        ([5.0, 0, 0.1], [0, 0, 0, 1]),  # too fast
        ([math.nan, 0, 0.1], [0, 0, 0, 1]),
        ([0, 0, 0.1], [0, math.inf, 0, 1]),
        ([0, 0, 0.1], [0, 0, math.nan, 1]),
    ],
)
def test_one_iteration_failure_check_is_the_array_check(pos, orn):
    config = SimConfig()
    # two iterations: a still one, then the case; the array path checks both, the
    # one-iteration path only the last
    positions = [(0.0, 0.0, 0.1), (0.0, 0.0, 0.1), tuple(pos)]
    orientations = [(0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0), tuple(orn)]
    status, at = check_failure(positions[1:], orientations[1:], 0, config)
    array_status, array_at = check_failure(positions, orientations, 0, config)
    assert status == array_status
    assert (at is None and array_at is None) or at + 1 == array_at


@pytest.mark.parametrize("engine", ENGINES)
def test_observation_holds_the_engines_last_readings(engine):
    env = gymnasium.make(HEXAPOD_ID, max_cycles=1, engine=engine, start_noise=0.05)
    obs, _ = env.reset(seed=3)
    sim = env.unwrapped._sim
    settled = sim.last_readings()  # the settle's last iteration
    dt = env.unwrapped.setup.sim.control_dt
    # the first observation: the joint angles after the settle, not the (noisy) start targets
    np.testing.assert_array_equal(obs[:18], settled.joint_angles)
    assert not np.allclose(obs[:18], env.unwrapped._cpg_targets[0])
    speeds = (np.array(settled.joint_angles) - settled.joint_angles_before) / dt
    np.testing.assert_allclose(obs[18:36], speeds, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(obs[47:55], [*map(float, settled.contacts), 0.0, 1.0])
    for a in tripod_targets(n=3):
        obs = env.step(a)[0]
    rec: Recording = sim.recording()
    np.testing.assert_array_equal(obs[:18], rec.joint_positions[-1])
    np.testing.assert_array_equal(obs[36:40], rec.quaternion[-1])
    assert obs[40] == rec.position[-1, 2]
    np.testing.assert_allclose(obs[41:44], (rec.position[-1] - rec.position[-2]) / dt, rtol=1e-12)
    np.testing.assert_array_equal(obs[47:53] == 1.0, rec.contacts[-1])
    speeds = (rec.joint_positions[-1] - rec.joint_positions[-2]) / dt
    np.testing.assert_allclose(obs[18:36], speeds, rtol=1e-12, atol=1e-12)
    k = 3
    np.testing.assert_allclose(
        obs[53:], [math.sin(k * 2 * math.pi / MC), math.cos(k * 2 * math.pi / MC)]
    )


def test_joint_ranges_hold_every_target_of_a_walking_leg():
    mapping = Setup().mapping
    low, high = mapping.joint_ranges()
    targets = tripod_targets(n=MC)
    assert (low < high).all()
    assert ((targets >= low) & (targets <= high)).all()


def test_bench_times_the_environment_beside_the_scoring_loop():
    from hexagait.checks.throughput import run_throughput
    from hexagait.checks.throughput_gym import tripod_steps

    data = run_throughput(Setup(), cycles=5, repeats=1, loops={"gym": tripod_steps})
    assert data["gym_overhead"] > 0 and len(data["gym_overhead_range"]) == 2
    assert data["gym_overhead_fastest"] > 0
    # PyBullet's scoring loop is per step already: it is the one yardstick
    assert "gym_overhead_batched" not in data and "per_step_loop_steps_per_s" not in data
    assert "gym_overhead" not in run_throughput(Setup(), cycles=5, repeats=1)


def test_bench_judges_the_environment_on_mujoco_by_the_per_step_loop():
    """MuJoCo's scoring loop is one batched rollout; an environment stepped from Python is
    timed against the same walk through ``advance`` (the target) and, labelled, the rollout."""
    from hexagait.checks.throughput import run_throughput
    from hexagait.checks.throughput_gym import tripod_steps

    mujoco = Setup(sim=SimConfig(engine="mujoco"))
    data = run_throughput(mujoco, cycles=5, repeats=1, loops={"gym": tripod_steps})
    assert data["per_step_loop_steps_per_s"] > 0
    for key in ("gym_overhead", "gym_overhead_batched"):
        assert data[key] > 0 and data[f"{key}_fastest"] > 0 and len(data[f"{key}_range"]) == 2


def test_bench_times_its_loops_by_the_chosen_clock():
    """--clock cpu times every loop by this process's CPU time; an unknown clock is refused
    naming the parameter."""
    from hexagait.checks.throughput import run_throughput
    from hexagait.checks.throughput_gym import tripod_steps

    data = run_throughput(Setup(), cycles=5, repeats=1, loops={"gym": tripod_steps}, clock="cpu")
    assert data["clock"] == "cpu" and data["gym_overhead"] > 0 and data["overhead"] > 0
    with pytest.raises(ValueError, match="clock"):
        run_throughput(Setup(), cycles=1, repeats=1, clock="sundial")
