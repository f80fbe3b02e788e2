"""The engine base and the one registry of engines (hexagait.sim.engine, hexagait.sim.engines)."""

from __future__ import annotations

import ast
import importlib.util
import inspect
from pathlib import Path

import click
import numpy as np
import pytest

import hexagait.sim
from hexagait.cli import main
from hexagait.model.rhythm import TRIPOD
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim import engines
from hexagait.sim.config import SimConfig
from hexagait.sim.engine import Engine
from hexagait.sim.engines import ENGINES, EngineCapabilities
from hexagait.sim.episode import Setup, environment, simulation
from hexagait.sim.world import PyBulletSimulation

HOOKS = ("_open", "_new_world", "_apply_damage", "_pose", "_drive", "bare_steps")


@pytest.mark.parametrize("name", list(ENGINES))
def test_every_registered_class_is_an_engine_with_all_hooks(name):
    entry = ENGINES[name]
    cls = entry.load()
    assert issubclass(cls, Engine) and not inspect.isabstract(cls)
    for hook in HOOKS:
        assert getattr(cls, hook) is not getattr(Engine, hook), f"{name} lacks {hook}"
    assert isinstance(entry.capabilities, EngineCapabilities)
    assert entry.name == name and entry.version_key


def test_engine_choice_is_the_registry():
    command = main.commands["score"]
    (engine,) = [p for p in command.params if p.name == "engine"]
    assert isinstance(engine.type, click.Choice)
    assert list(engine.type.choices) == list(ENGINES)


def test_the_registry_imports_no_engine():
    """SimConfig and the CLI read the registry: it names engine classes by path and imports
    no engine module and no physics library (MuJoCo is an optional extra)."""
    tree = ast.parse(Path(engines.__file__).read_text())
    imported = {
        a.name if isinstance(node, ast.Import) else node.module
        for node in ast.walk(tree)
        if isinstance(node, ast.Import | ast.ImportFrom)
        for a in node.names
    }
    assert not {m for m in imported if m and ("hexagait" in m or m in ("pybullet", "mujoco"))}


def test_capabilities_gate_the_window_and_batches():
    assert ENGINES["pybullet"].capabilities == EngineCapabilities(gui=True, batched=False)
    assert ENGINES["mujoco"].capabilities.gui is False
    sim = simulation(Setup())
    assert sim.capabilities is ENGINES["pybullet"].capabilities
    if not sim.capabilities.batched:
        with pytest.raises(NotImplementedError, match="PyBullet engine plays one episode"):
            sim.play_batch([np.zeros((1, 18))])


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="hexagait[mujoco] missing")
def test_a_headless_engine_refuses_the_window():
    with pytest.raises(ValueError, match="^gui: needs `engine` pybullet: the MuJoCo engine"):
        ENGINES["mujoco"].load()(SimConfig(engine="mujoco"), gui=True)


def test_an_engine_class_refuses_another_engines_config():
    with pytest.raises(ValueError, match="is not the MuJoCo engine"):
        PyBulletSimulation(SimConfig(engine="mujoco"))


def test_simulation_is_the_pybullet_engine():
    assert hexagait.sim.Simulation is PyBulletSimulation
    assert isinstance(simulation(Setup()), PyBulletSimulation)


def test_bare_steps_move_the_world_without_recording():
    sim = simulation(Setup())
    tr = fixed_rhythm(TRIPOD, 1, np.zeros(6, bool), Setup().mapping)
    sim.reset(tr.targets[0])
    before = np.asarray(sim._pose()[0])
    sim.bare_steps(50)  # unpowered: the robot sags
    assert sim.n == 0
    assert not np.allclose(np.asarray(sim._pose()[0]), before)


def test_environment_records_the_default_engine_and_the_run_engine():
    env = environment()
    assert list(env)[-1] == ENGINES["pybullet"].version_key
    assert "mujoco" not in env


@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_last_readings_are_the_recordings_last_rows_and_after_reset_the_settled_state(engine):
    # settling n iterations is settling n - 2 and playing the start pose twice: the readings
    # after reset are the state the episode truly starts in, not the start targets
    config = SimConfig(engine=engine)
    n = config.settle_iterations
    start = fixed_rhythm(TRIPOD, 1, np.zeros(6, bool), Setup().mapping).targets[0]
    short = Setup(sim=SimConfig(engine=engine, settle_seconds=(n - 2) * config.control_dt))
    sim = simulation(short)
    sim.reset(start, True)
    sim.advance(np.stack([start, start]))
    played = sim.recording()
    sim = simulation(Setup(sim=config))
    sim.reset(start, True)
    r = sim.last_readings()
    assert list(r.joint_angles) == played.joint_positions[-1].tolist()
    assert list(r.joint_angles_before) == played.joint_positions[-2].tolist()
    assert list(r.position) == played.position[-1].tolist() == sim.recording().position[0].tolist()
    assert list(r.position_before) == played.position[-2].tolist()
    assert list(r.orientation) == played.quaternion[-1].tolist()
    assert list(r.cf_torque) == played.cf_torque[-1].tolist()
    assert list(r.contacts) == played.contacts[-1].tolist()
    assert not np.array_equal(r.joint_angles, start)
    # after iterations: the recording's last rows, the first one's before from the settle
    rows = fixed_rhythm(TRIPOD, 3, np.zeros(6, bool), Setup().mapping).targets
    for k, row in enumerate(rows):
        sim.advance(row)
        r, rec = sim.last_readings(), sim.recording()
        before = played.joint_positions[-1] if k == 0 else rec.joint_positions[-2]
        assert list(r.joint_angles_before) == before.tolist()
        assert list(r.joint_angles) == rec.joint_positions[-1].tolist()
        assert list(r.position_before) == rec.position[-2].tolist()
        assert list(r.orientation) == rec.quaternion[-1].tolist()
        assert list(r.contacts) == rec.contacts[-1].tolist()
    sim.reset(start, False)  # lean sensing reads no joint angles and no contacts
    r = sim.last_readings()
    assert r.joint_angles is None and r.contacts is None and r.joint_angles_before is None
