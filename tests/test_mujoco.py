"""The MuJoCo engine (issue 15): same model, same servo, same measurements as PyBullet.

A MuJoCo episode of 5 MCs takes about 0.05 s, so these run in the default suite; they are
skipped where the optional extra is not installed, except the check of its error message.
"""

import hashlib
import json
import math
import multiprocessing as mp
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import needs_mujoco

from hexagait.cli import main
from hexagait.methods.scoring import score_rhythm
from hexagait.model.actuator import uniform_servos
from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.damage import Damage
from hexagait.model.legs import MIRROR
from hexagait.model.rhythm import ITERATIONS_PER_MC, REFERENCE_GAITS, TRIPOD, WAVE
from hexagait.model.robot import Morphology
from hexagait.model.trajectory import fixed_rhythm
from hexagait.sim.config import SimConfig, apply_sim_options
from hexagait.sim.episode import Setup, simulation
from hexagait.sim.mjcf import REPO_MJCF, RowReader, cf_torque, contacts, native_servo, to_mjcf

MUJOCO = Setup(sim=SimConfig(engine="mujoco"))


def test_committed_mjcf_is_the_generator_output():
    assert REPO_MJCF.read_text() == to_mjcf(Morphology(), SimConfig())


@needs_mujoco
def test_mjcf_has_the_urdf_masses_armature_and_contact_settings():
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(REPO_MJCF))
    assert m.nq == 7 + 18 and m.nu == 2 * 18  # per joint: position loop and dead band
    assert m.body_subtreemass[1] == pytest.approx(Morphology().total_mass)
    np.testing.assert_allclose(m.dof_armature[6:], Morphology().servo.armature)
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "leg0_foot")
    np.testing.assert_allclose(m.geom_solref[foot], [-1e4, -100.0])
    assert m.geom_friction[foot][0] == 1.0 and m.opt.timestep == SimConfig().step_dt
    # joint order in qpos is the URDF's: 3*leg + k
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(1, m.njnt)]
    assert names[:4] == ["leg0_bc", "leg0_cf", "leg0_ft", "leg1_bc"]


@needs_mujoco
@pytest.mark.parametrize(
    "damage", [None, "weak:0=0.4", "slow:1=0.5", "free:2.cf", "locked:3.cf=0.3"]
)
def test_native_servo_is_the_python_servo_within_the_current_limit(damage):
    """MuJoCo's actuators + joint damping give actuator.servo_torque's torque wherever the
    current limit does not bind on duty minus back-EMF (mjcf.native_servo)."""
    import mujoco

    from hexagait.model.actuator import servo_torque
    from hexagait.model.damage import Damage
    from hexagait.sim.mjcf import cf_torque

    sim = simulation(MUJOCO)
    dmg = Damage.parse([damage]) if damage else Damage()
    sim.set_damage(dmg)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(200):
        mujoco.mj_resetData(m, d)
        q = rng.uniform(-1, 1, 18)
        # errors across the dead band, the linear range and saturation; speeds to past omega_0
        target = q + rng.choice([-1, 1], 18) * rng.choice([0.002, 0.03, 0.1, 0.5], 18)
        d.qpos[7:], d.qvel[6:] = q, rng.uniform(-8, 8, 18)
        native = sim.native
        d.ctrl[:] = np.concatenate([target, target])
        for joint, angle in native.hold.items():
            d.ctrl[[joint, joint + 18]] = angle
        mujoco.mj_forward(m, d)
        tau = d.qfrc_actuator[6:] + d.qfrc_passive[6:]
        expected = servo_torque(target, q, d.qvel[6:], sim.servos)
        u = expected / np.where(sim.servos.stall_torque > 0, sim.servos.stall_torque, 1.0)
        free = native.enabled & (np.abs(u) < 1 - 1e-9)  # the current limit did not bind
        np.testing.assert_allclose(tau[free], expected[free], atol=1e-9)
        unpowered = ~sim.servos.enabled & ~np.isin(np.arange(18), list(native.hold))
        np.testing.assert_allclose(tau[unpowered], 0.0, atol=0)
        cf = cf_torque(d.sensordata, native)
        np.testing.assert_allclose(cf[free[1::3]], expected[1::3][free[1::3]], atol=1e-9)
        checked += int(free.sum())
    assert checked > 1000
    for joint, angle in native.hold.items():  # a locked joint is pinned by the stiff hold
        assert native.gain[joint] > 10 * MUJOCO.morphology.servo.stiffness and angle == 0.3


@needs_mujoco
def test_mujoco_tripod_walks_forward_and_straight():
    run = score_rhythm(TRIPOD, NO_DAMAGE, 5, MUJOCO)
    p = run.recording.position
    forward, lateral = p[-1, 0] - p[0, 0], p[-1, 1] - p[0, 1]
    assert run.status == "ok" and run.r_gp > 0
    assert forward / 5 >= 0.05 and abs(lateral) < 0.1 * forward
    assert not run.recording.body_contact.any()


@needs_mujoco
def test_mujoco_recording_has_pybullets_shapes_and_conventions():
    run = score_rhythm(WAVE, Condition.of((4,)), 5, MUJOCO)
    rec = run.recording
    n = 5 * ITERATIONS_PER_MC
    assert rec.position.shape == (n + 1, 3) and rec.quaternion.shape == (n + 1, 4)
    assert rec.cf_torque.shape == (n, 6) and rec.joint_positions.shape == (n, 18)
    np.testing.assert_allclose(np.linalg.norm(rec.quaternion, axis=1), 1.0, atol=1e-9)
    assert rec.quaternion[0, 3] > 0.99  # (x, y, z, w): spawned upright, w last
    # the amputated leg never touches; a foot's contact point exists exactly when it touches
    assert not rec.contacts[:, 4].any() and rec.contacts[:, [0, 1, 2, 3, 5]].mean() > 0.5
    touching = ~np.isnan(rec.foot_contact_xy).any(axis=2)
    np.testing.assert_array_equal(touching, rec.contacts)
    assert np.abs(rec.cf_torque).max() <= Morphology().servo.stall_torque


def _hash(_=None) -> str:
    run = score_rhythm(WAVE, Condition.of((0,)), 5, MUJOCO)
    h = hashlib.sha256()
    for a in (run.recording.position, run.recording.quaternion, run.recording.cf_torque):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@needs_mujoco
def test_mujoco_same_inputs_give_identical_trajectories_here_and_in_a_spawned_process():
    here = [_hash(), _hash()]
    with mp.get_context("spawn").Pool(1) as pool:
        there = pool.map(_hash, [0])
    assert here[0] == here[1] == there[0]


@needs_mujoco
@pytest.mark.parametrize("leg", [0, 4, 2])
def test_mujoco_mirror_pairs_agree(leg):
    left = score_rhythm(WAVE, Condition.of((leg,)), 5, MUJOCO).r_gp
    right = score_rhythm(WAVE.mirrored(), Condition.of((MIRROR[leg],)), 5, MUJOCO).r_gp
    assert left > 0 and right > 0
    assert abs(right - left) / left < 0.02


@needs_mujoco
@pytest.mark.parametrize("dt", [0.005, 0.00125])
def test_mujoco_mirror_pairs_of_random_rhythms_agree_to_rounding(dt):
    """The fidelity panel's random rhythms whose mirrors differed by 0.2-0.8 % while the noslip
    pass stopped at its tolerance (mjcf.NOSLIP_TOLERANCE): a walk and its mirror image are the
    same walk, reflected, up to floating-point rounding."""
    from hexagait.checks.fidelity import panel
    from hexagait.methods.scoring import score_rhythms

    names = ("random-intact0", "random-lost3") if dt == 0.005 else ("random-intact2",)
    walks = [w for w in panel() if w.mirror_of and w.mirror_of.startswith(names)]
    twins = {w.name: w for w in panel()}
    pairs = [(twins[w.mirror_of], w) for w in walks]
    setup = Setup(sim=SimConfig(engine="mujoco", physics_dt=dt))
    flat = [(w.rhythm, Condition.of(w.amputated)) for pair in pairs for w in pair]
    r = [res.r_gp for res in score_rhythms(flat, 5, setup)]
    assert len(pairs) >= 1 and all(v is not None for v in r)
    for left, right in zip(r[0::2], r[1::2], strict=True):
        assert abs(right - left) <= 1e-6 * abs(left)


@needs_mujoco
def test_mujoco_tip_over_and_blow_up_are_detected():
    tipped = score_rhythm(
        WAVE, NO_DAMAGE, 5, Setup(sim=SimConfig(engine="mujoco", tip_over_cos=1.1))
    )
    assert tipped.status == "tipped_over" and tipped.r_gp is None
    blown = score_rhythm(
        WAVE, NO_DAMAGE, 5, Setup(sim=SimConfig(engine="mujoco", blow_up_speed=0.0))
    )
    assert blown.status == "blew_up" and blown.r_gp is None


@needs_mujoco
def test_mujoco_lean_sensing_scores_the_same_and_sim_is_cached():
    full = score_rhythm(REFERENCE_GAITS["ripple"], NO_DAMAGE, 5, MUJOCO)
    lean = score_rhythm(REFERENCE_GAITS["ripple"], NO_DAMAGE, 5, MUJOCO, full=False)
    assert lean.r_gp == full.r_gp and lean.recording.contacts is None
    assert simulation(MUJOCO) is simulation(MUJOCO)


def test_engine_is_validated_and_settable_with_sim():
    with pytest.raises(ValueError, match="^engine: must be one of pybullet, mujoco"):
        SimConfig(engine="ode")
    with pytest.raises(ValueError, match="^mujoco_integrator: must be one of RK4"):
        apply_sim_options(["mujoco_integrator=rk5"])
    cfg, _ = apply_sim_options(["engine=mujoco"])
    assert cfg.engine == "mujoco" and cfg.as_dict()["engine"] == "mujoco"
    assert Setup().as_dict()["sim"]["engine"] == "pybullet"


def test_without_the_extra_engine_mujoco_is_one_line_naming_it(monkeypatch, tmp_path):
    from hexagait.sim import episode

    monkeypatch.setitem(sys.modules, "mujoco", None)  # ``import mujoco`` raises ImportError
    monkeypatch.setattr(episode, "_SIMS", {})
    args = ["score", "--gait", "tripod", "--engine", "mujoco", "--out", str(tmp_path)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2
    lines = r.output.strip().splitlines()
    assert lines == [
        "hexagait: error: --engine mujoco needs the MuJoCo extra: pip install 'hexagait[mujoco]'"
    ]


@needs_mujoco
def test_score_engine_mujoco_json_and_sidecar(tmp_path):
    args = ["score", "--gait", "tripod", "--engine", "mujoco", "--json", "--out", str(tmp_path)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    forward, lateral = data["distance_m"]
    assert forward / 5 >= 0.05 and abs(lateral) < 0.1 * forward
    sidecar = json.loads((tmp_path / "log.json").read_text())
    assert sidecar["setup"]["sim"]["engine"] == "mujoco"
    assert "mujoco" in sidecar["environment"]
    assert math.isclose(sidecar["summary"]["r_gp"], data["r_gp"])


@needs_mujoco
def test_bench_engine_mujoco_reports_rate_and_overhead():
    from hexagait.checks.throughput import run_throughput

    data = run_throughput(MUJOCO, cycles=5, repeats=1)
    assert data["engine"] == "mujoco"
    assert data["physics_steps_per_s"] > 0 and data["overhead"] > 0


@needs_mujoco
def test_every_method_runs_unchanged_on_mujoco():
    """The rules' rhythm does not depend on the engine (it reads no sensor); the competitor
    reads cf_torque_tail every 18 iterations and walks."""
    from hexagait.methods.adapt import AdaptParams, run_adapt
    from hexagait.methods.miguel import run_miguel

    params = AdaptParams(max_cycles=9)
    pb, _ = run_adapt(Condition.of([4]), 5, Setup(), params)
    mj, _ = run_adapt(Condition.of([4]), 5, MUJOCO, params)
    assert np.array_equal(pb.trajectory.targets, mj.trajectory.targets)
    assert mj.status == "ok" and mj.r_gp is not None
    competitor, data = run_miguel(Condition.of([4]), 3, 5, MUJOCO)
    assert competitor.status == "ok" and competitor.recording.n == 5 * ITERATIONS_PER_MC
    assert data["r_gp"] is not None


@needs_mujoco
def test_mujoco_integrator_is_a_setting():
    import mujoco

    cfg, _ = apply_sim_options(["engine=mujoco", "mujoco_integrator=implicitfast"])
    sim = simulation(Setup(sim=cfg))
    assert sim.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert simulation(MUJOCO).model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4


@needs_mujoco
@pytest.mark.slow
def test_mujoco_rk4_at_the_default_step_is_within_one_percent_of_a_fine_step():
    """docs/sim2sim.md, the ladder: RK4 at 5 ms against 0.625 ms, all three reference gaits."""
    fine = Setup(sim=SimConfig(engine="mujoco", physics_dt=0.000625))
    for gait in REFERENCE_GAITS.values():
        coarse_r = score_rhythm(gait, NO_DAMAGE, 5, MUJOCO, full=False).r_gp
        fine_r = score_rhythm(gait, NO_DAMAGE, 5, fine, full=False).r_gp
        assert abs(coarse_r - fine_r) / fine_r < 0.01


@needs_mujoco
def test_row_reader_is_the_array_readers_bit_for_bit():
    """mjcf.RowReader, the plain-float reading of one sensor row (a Gymnasium step's), is held
    to the array functions the chunks use: the same floats, bit for bit, on every servo state
    (driven, weakened, unpowered, held by a lock) and every contact count."""
    n_sensors = len(simulation(MUJOCO).data.sensordata)
    rng = np.random.default_rng(4)
    for spec in ([], ["weak:0=0.4"], ["free:1.cf", "slow:3=0.5"], ["locked:2.cf=0.3"]):
        damage = Damage.parse(spec)
        native = native_servo(uniform_servos(Morphology().servo, damage), damage.locked())
        reader = RowReader.of(native)
        rows = rng.normal(0, 3, (200, n_sensors))
        found = slice(18, 42, 4)
        rows[:, found] = rng.integers(0, 3, (200, 6))  # contact counts: none, one, two
        rows[:, 42] = rows[:, found].sum(axis=1) + rng.integers(0, 2, 200)  # body or not
        for scale in (1.0, 1.0 / 3):
            tau = cf_torque(rows, native, scale)
            feet, where, body = contacts(rows)
            for k, row in enumerate(rows.tolist()):
                assert np.array(reader.cf_torque(row, scale)).tobytes() == tau[k].tobytes()
                f, w, b = reader.contacts(row)
                assert f == feet[k].tolist() and b == bool(body[k])
                assert np.array(w).tobytes() == where[k].tobytes()  # NaN where no contact


@needs_mujoco
@pytest.mark.parametrize("steps", [1, 2])
@pytest.mark.parametrize("full", [True, False])
def test_one_row_per_advance_records_what_chunks_record(steps, full):
    """advance one row at a time (the row reader), in MC chunks and in a chunk longer than the
    buffers built at the start (the array reader) record the same episode bit for bit,
    damaged mid-walk with every joint damage kind."""
    cfg = SimConfig(engine="mujoco")
    setup = Setup(sim=SimConfig(engine="mujoco", physics_dt=cfg.control_dt / steps))
    assert setup.sim.steps_per_iteration == steps
    rows = fixed_rhythm(TRIPOD, 2 * ITERATIONS_PER_MC, np.zeros(6, bool), setup.mapping).targets
    damage = Damage.parse(["weak:0=0.4", "free:1.cf", "locked:2.cf=0.3", "slow:3=0.5"])
    sim = simulation(setup)
    recordings = []
    # MC chunks; one row per call; one chunk longer than the buffers built at the start
    for split in (ITERATIONS_PER_MC, 1, len(rows)):
        sim.reset(rows[0], full)
        for part in (rows[:100], rows[100:]):
            for chunk in [part] if split > 1 else part:
                sim.advance(chunk, check_every=split)
            sim.set_damage(damage)
        recordings.append(sim.recording())
    chunks, *others = recordings
    lean_only = ("position", "quaternion", "cf_torque", "targets")
    full_only = ("contacts", "body_contact", "joint_positions", "foot_contact_xy")
    for other in others:
        for name in lean_only + (full_only if full else ()):
            assert getattr(chunks, name).tobytes() == getattr(other, name).tobytes(), name
        assert full or all(getattr(other, name) is None for name in full_only)
    assert len(sim._states) >= len(rows) - 100  # the long chunk grew the buffers
    assert all(r.status == "ok" for r in recordings)
