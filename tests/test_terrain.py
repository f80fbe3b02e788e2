"""Terrains (hexagait.sim.terrain): the spec's forms and errors, the geometry's invariants,
and both engines building the same ground from it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import needs_mujoco

from hexagait.methods.scoring import score_rhythm, score_rhythms
from hexagait.model.condition import NO_DAMAGE
from hexagait.model.legs import damage_vector
from hexagait.model.rhythm import ITERATIONS_PER_MC, REFERENCE_GAITS
from hexagait.model.robot import Morphology
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim.config import SimConfig, apply_sim_options
from hexagait.sim.episode import Setup, play, simulation, write_run
from hexagait.sim.mjcf import REPO_MJCF, to_mjcf
from hexagait.sim.terrain import (
    ROUGH_CORRELATION,
    STEPS_START,
    VALID_FORMS,
    TerrainError,
    ground,
    parse_terrain,
    reach,
    spawn,
)

ENGINES = ["pybullet", pytest.param("mujoco", marks=needs_mujoco)]
ROUGH = "rough:0.02"


# -- the spec ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "spec,kind",
    [("flat", "flat"), ("rough:0.01", "rough"), ("slope:-5", "slope"), ("steps:0.01@0.1", "steps")],
)
def test_every_form_parses(spec, kind):
    assert parse_terrain(spec).kind == kind
    assert SimConfig(terrain=spec).terrain == spec


@pytest.mark.parametrize(
    "spec", ["rough:-1", "slope:95", "steps:0.02", "bumpy:1", "rough:", "rough:nan", "flat:2", ""]
)
def test_bad_specs_get_one_line_naming_the_valid_forms(spec):
    with pytest.raises(TerrainError) as e:
        parse_terrain(spec)
    assert VALID_FORMS in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="valid forms"):
        apply_sim_options([f"terrain={spec}"])


def test_the_seed_must_be_a_non_negative_integer():
    with pytest.raises(ValueError, match="terrain_seed"):
        apply_sim_options(["terrain_seed=-1"])
    with pytest.raises(ValueError, match="integer"):
        apply_sim_options(["terrain_seed=1.5"])


def test_flat_ground_leaves_the_sidecar_and_the_model_as_they_were():
    d = SimConfig().as_dict()
    assert "terrain" not in d and "terrain_seed" not in d
    assert to_mjcf() == REPO_MJCF.read_text()
    d = SimConfig(terrain=ROUGH, terrain_seed=3).as_dict()
    assert (d["terrain"], d["terrain_seed"]) == (ROUGH, 3)


# -- the geometry -----------------------------------------------------------------------------
def test_rough_ground_spans_its_amplitude_and_follows_its_seed():
    a, b, c = (ground(ROUGH, s).field for s in (3, 3, 4))
    assert a is not None and b is not None and c is not None
    assert a.low == 0.0 and a.high == pytest.approx(0.02, rel=1e-6)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert not np.array_equal(a.heights, c.heights)


def test_rough_grounds_correlation_length_is_the_documented_one():
    """The autocorrelation along x falls to about 1/e at ROUGH_CORRELATION."""
    field = ground(ROUGH, 0).field
    assert field is not None
    h = field.heights - field.heights.mean()
    lag = round(ROUGH_CORRELATION / field.dx)
    rho = np.mean(h[:, :-lag] * h[:, lag:]) / np.mean(h * h)
    assert abs(rho - math.exp(-1)) < 0.05


def test_steps_rise_by_their_height_every_tread_and_none_is_within_reach():
    g = ground("steps:0.015@0.1", 0)
    assert g.boxes and g.field is None
    x = STEPS_START + 0.1 * np.arange(5) + 0.05  # mid-tread
    np.testing.assert_allclose(g.height_at(x, 0 * x), 0.015 * (1 + np.arange(5)), atol=1e-9)
    assert reach(Morphology()) < STEPS_START
    assert g.height_at(np.linspace(-1, STEPS_START - 0.01, 50), 0.0).max() == 0.0


def test_the_robot_starts_above_the_ground_under_it():
    m = Morphology()
    assert spawn("flat", 0, 0.16, m) == ((0.0, 0.0, 0.16), (0, 0, 0, 1.0))
    field = ground(ROUGH, 3).field
    assert field is not None
    (_, _, z), _ = spawn(ROUGH, 3, 0.16, m)
    assert 0.16 < z <= 0.16 + 0.02 and z == 0.16 + field.highest_within(reach(m))
    (x, y, z), (qx, qy, qz, qw) = spawn("slope:10", 0, 0.16, m)
    normal = ground("slope:10", 0).normal
    assert np.dot(normal, (x, y, z)) == pytest.approx(0.16)  # start_height along the normal
    assert 2 * math.atan2(-qy, qw) == pytest.approx(math.radians(10))  # nose up by the slope
    # legs that reach the first step: lifted above it, not started inside it
    long_legs = Morphology(tibia=0.3)
    assert reach(long_legs) > STEPS_START
    (_, _, z), _ = spawn("steps:0.015@0.1", 0, 0.16, long_legs)
    assert z >= 0.16 + 0.015


# -- the engines ------------------------------------------------------------------------------
def _pybullet_heights(spec: str, seed: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    from hexagait.sim._pybullet import pybullet

    sim = simulation(Setup(sim=SimConfig(terrain=spec, terrain_seed=seed)))
    sim.reset(np.zeros(18), full=False)
    hits = pybullet.rayTestBatch(
        [[a, b, 1.0] for a, b in zip(x, y, strict=True)],
        [[a, b, -1.0] for a, b in zip(x, y, strict=True)],
        physicsClientId=sim.client,
    )
    assert sim.robot not in {h[0] for h in hits} and -1 not in {h[0] for h in hits}
    return np.array([h[3][2] for h in hits])


def _mujoco_heights(spec: str, seed: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    import mujoco

    sim = simulation(Setup(sim=SimConfig(terrain=spec, terrain_seed=seed, engine="mujoco")))
    sim.reset(np.zeros(18), full=False)
    out, geom = [], np.zeros(1, np.int32)
    for a, b in zip(x, y, strict=True):
        dist = mujoco.mj_ray(sim.model, sim.data, np.array([a, b, 1.0]), np.array([0, 0, -1.0]),
                             None, 1, -1, geom)  # fmt: skip
        assert sim.model.geom_bodyid[geom[0]] == 0  # a ground geom: the world body's
        out.append(1.0 - dist)
    return np.array(out)


def _samples(spec: str, seed: int, n: int = 300):
    """Sample points away from the robot (which would stop a ray)."""
    field = ground(spec, seed).field
    assert field is not None
    rng = np.random.default_rng(1)
    i, j = rng.integers(1, field.nx - 1, n), rng.integers(1, field.ny - 1, n)
    x, y = field.x0 + i * field.dx, field.y0 + j * field.dy
    away = np.hypot(x, y) > 0.5
    return x[away], y[away], field.heights[j[away], i[away]]


@needs_mujoco
def test_both_engines_ground_is_the_terrains_samples():
    x, y, heights = _samples(ROUGH, 3)
    np.testing.assert_allclose(_pybullet_heights(ROUGH, 3, x, y), heights, atol=1e-7)
    np.testing.assert_allclose(_mujoco_heights(ROUGH, 3, x, y), heights, atol=1e-7)


@needs_mujoco
def test_both_engines_staircase_is_its_boxes():
    spec = "steps:0.015@0.1"
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-1.4, 5.4, 60), rng.uniform(-1.4, 1.4, 60)
    away = np.hypot(x, y) > 0.5
    x, y = x[away], y[away]
    expected = ground(spec, 0).height_at(x, y)
    np.testing.assert_allclose(_pybullet_heights(spec, 0, x, y), expected, atol=1e-7)
    np.testing.assert_allclose(_mujoco_heights(spec, 0, x, y), expected, atol=1e-7)


@pytest.mark.parametrize("spec", [ROUGH, "steps:0.015@0.1"])
def test_an_episode_on_terrain_does_not_depend_on_the_episodes_before(spec):
    """PyBullet keeps a terrain's ground between episodes and replaces the robot: the walk
    after others is the walk in a fresh world."""
    from hexagait.sim.engines import ENGINES

    config = SimConfig(terrain=spec, terrain_seed=1)
    gaits = [REFERENCE_GAITS[g] for g in ("tripod", "wave", "tripod")]
    trs = [fixed_rhythm(g, ITERATIONS_PER_MC, damage_vector(()), Setup().mapping) for g in gaits]
    with ENGINES["pybullet"].load()(config) as sim:
        walks = []
        for tr in trs:
            sim.reset(tr.targets[0], full=True)
            sim.advance(tr.targets)
            walks.append(sim.recording())
    with ENGINES["pybullet"].load()(config) as fresh:
        fresh.reset(trs[0].targets[0], full=True)
        fresh.advance(trs[0].targets)
        first = fresh.recording()
    for walk in (walks[0], walks[2]):
        np.testing.assert_array_equal(walk.position, first.position)
        np.testing.assert_array_equal(walk.contacts, first.contacts)


@needs_mujoco
def test_beyond_the_heightfield_both_engines_have_the_floor():
    g = ground(ROUGH, 3)
    x, y = np.array([-2.0, 6.0, 1.0]), np.array([0.0, 0.5, -2.0])
    expected = np.full(3, g.floor)
    np.testing.assert_array_equal(g.height_at(x, y), expected)
    np.testing.assert_allclose(_pybullet_heights(ROUGH, 3, x, y), expected, atol=1e-7)
    np.testing.assert_allclose(_mujoco_heights(ROUGH, 3, x, y), expected, atol=1e-7)


@needs_mujoco
def test_both_engines_slope_is_the_tilted_plane():
    x, y = np.array([-1.0, 0.7, 2.0]), np.array([0.8, -0.9, 1.0])
    expected = x * math.tan(math.radians(-10))
    np.testing.assert_allclose(_pybullet_heights("slope:-10", 0, x, y), expected, atol=1e-7)
    np.testing.assert_allclose(_mujoco_heights("slope:-10", 0, x, y), expected, atol=1e-7)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_tripod_walks_on_rough_ground_and_the_files_follow_the_seed(engine, tmp_path):
    """Same seed: byte-identical files; another seed: another walk."""
    files = []
    for seed in (3, 3, 4):
        setup = Setup(sim=SimConfig(engine=engine, terrain="rough:0.01", terrain_seed=seed))
        result = score_rhythm(REFERENCE_GAITS["tripod"], NO_DAMAGE, 5, setup)
        assert result.status == "ok" and result.r_gp is not None and result.speed > 0.05
        out = tmp_path / f"{len(files)}"
        paths = write_run(out, "log", result, {"r_gp": result.r_gp}, {"seed": seed}, setup)
        files.append([p.read_bytes() for p in sorted(paths.values())])
    assert files[0] == files[1]
    assert files[0][0] != files[2][0]


@needs_mujoco
@pytest.mark.parametrize("spec", ["rough:0.01", "slope:5", "steps:0.015@0.1"])
def test_mujocos_batched_walks_on_terrain_are_its_per_step_walks(spec):
    setup = Setup(sim=SimConfig(engine="mujoco", terrain=spec, terrain_seed=2))
    tripod = REFERENCE_GAITS["tripod"]
    (batched,) = score_rhythms([(tripod, NO_DAMAGE)], 5, setup)
    tr = fixed_rhythm(tripod, 5 * ITERATIONS_PER_MC, damage_vector(()), setup.mapping)
    rec = play(tr, setup, False, per_step=True)
    np.testing.assert_array_equal(batched.recording.position, rec.position)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_robot_lying_on_rough_ground_is_simulated(engine):
    """Joint targets of zero fold no leg under the body: it lies on the bumps, touching them
    in hundreds of points (MuJoCo's default arena overflowed)."""
    sim = simulation(Setup(sim=SimConfig(engine=engine, terrain="rough:0.05", terrain_seed=1)))
    sim.reset(np.zeros(18), full=True)
    sim.advance(np.zeros((ITERATIONS_PER_MC, 18)))
    assert sim.recording().body_contact.any()


# -- Gymnasium ----------------------------------------------------------------------------
def test_terrain_is_a_reset_option_of_both_environments():
    gymnasium = pytest.importorskip("gymnasium")
    from hexagait.gym import HEXAPOD_ID, RHYTHM_ID

    ground = {"terrain": "rough:0.01", "terrain_seed": 3}
    told = gymnasium.make(RHYTHM_ID, max_trials=1)
    told.reset(options=ground)
    action = np.zeros(told.action_space.shape)
    _, by_option, *_ = told.step(action)
    built = gymnasium.make(RHYTHM_ID, max_trials=1, sim=["terrain=rough:0.01", "terrain_seed=3"])
    built.reset()
    _, by_setting, *_ = built.step(action)
    flat = gymnasium.make(RHYTHM_ID, max_trials=1)
    flat.reset()
    _, on_flat, *_ = flat.step(action)
    assert by_option == by_setting != on_flat

    env = gymnasium.make(HEXAPOD_ID, max_cycles=1)
    env.reset(options=ground)
    assert env.unwrapped._sim.config.terrain == "rough:0.01"
    env.reset()  # the next episode is on the environment's own ground again
    assert env.unwrapped._sim.config.terrain == "flat"
    with pytest.raises(ValueError, match="valid forms"):
        env.reset(options={"terrain": "slope:95"})
    with pytest.raises(ValueError, match="terrain_seed"):
        env.reset(options={"terrain": "rough:0.01", "terrain_seed": -2})


@needs_mujoco
def test_bench_times_every_path_on_the_terrain_against_flat_ground():
    from hexagait.checks.throughput import EPISODE_PATHS, run_episode_throughput

    data = run_episode_throughput(Setup(sim=SimConfig(terrain="slope:5")), episodes=1, repeats=1)
    assert set(data["terrain_cost"]) == {name for name, _, _ in EPISODE_PATHS}
    assert all(v > 0 for v in data["terrain_cost"].values())
    assert set(data["terrain_contacts"]) == {"pybullet", "mujoco"}
    for count in data["terrain_contacts"].values():  # on a plane, slope or flat: a foot each
        assert 0 < count["flat"] <= 6 and 0 < count["terrain"] <= 6
    plain = run_episode_throughput(Setup(), episodes=1, repeats=1)
    assert "terrain_cost" not in plain and "terrain_contacts" not in plain


@pytest.mark.parametrize("engine", ENGINES)
def test_a_foot_touches_a_plane_in_one_point_and_rough_ground_in_more(engine):
    """The cost of rough ground is its contacts (docs/terrain.md, Cost): on a plane each
    foot touches in one point and the tripod stands on three feet or more; on the
    heightfield a foot touches several of its triangles (MuJoCo: a contact per prism;
    PyBullet: up to four points in each foot's manifold)."""
    from hexagait.checks.throughput import contacts_per_step

    flat = contacts_per_step(Setup(sim=SimConfig(engine=engine)), cycles=1)
    rough = contacts_per_step(Setup(sim=SimConfig(engine=engine, terrain="rough:0.01")), cycles=1)
    assert 3 <= flat <= 6
    assert rough > flat


def test_the_benchmarks_rough_split_is_a_split_of_its_own():
    from hexagait.benchmark.protocol import (
        SPLITS,
        TEST_DAMAGES,
        BenchmarkConfig,
        split_setup,
    )

    assert SPLITS["test"] == TEST_DAMAGES  # the old split, unchanged
    assert BenchmarkConfig(split="test-rough").split == "test-rough"
    rough = split_setup(Setup(), "test-rough")
    assert (rough.sim.terrain, rough.sim.terrain_seed) == ("rough:0.01", 0)
    assert split_setup(Setup(), "test") == Setup()
    assert split_setup(rough, "test-rough") == rough
    with pytest.raises(ValueError, match="test-rough"):
        split_setup(Setup(sim=SimConfig(terrain="slope:5")), "test-rough")
