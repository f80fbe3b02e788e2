"""The robot's MuJoCo description (MJCF), generated from the same ``Morphology`` as the URDF.

Bodies, masses, inertias, joint frames, axes and limits and the collision primitives are the
URDF's (``hexagait.model.robot``), written as MJCF; ``urdf/hexapod.xml`` is the default model and a
test keeps it equal to this generator's output (``python -m hexagait.sim.mjcf`` rewrites it). The
world (ground plane, gravity, step, solver) and the contact settings come from ``SimConfig``,
so that both engines read one configuration; urdf/README.md ("MuJoCo description") gives the
mapping of every setting and where the engines differ.

Differences that follow from the engines, not from the model:

* the servo's armature is MuJoCo's native joint ``armature`` (PyBullet has none and adds it to
  the child link's inertia);
* the servo is MuJoCo's own (``native_servo``): two affine ``general`` actuators per joint whose
  control is the target angle (the position loop with the current limit, and its dead band),
  and the back-EMF damping tau_stall / omega_0 as the joint's ``damping``, which implicit
  integrators treat implicitly (docs/sim2sim.md measures what this changes against
  ``hexagait.model.actuator``);
* three sensors per CF joint (both actuators' forces and the joint's speed) give the recorded
  CF torque, and contact sensors (each tibia, the whole robot, with the ground) the contacts,
  in the per-step loop and in the batched rollouts alike (``cf_torque``, ``contacts``);
* self-collision is off in both: robot geoms collide only with the ground
  (contype/conaffinity bits);
* Bullet multiplies the two lateral frictions of a contact, MuJoCo takes the geom of higher
  ``priority``; the robot's geoms carry the products (feet: ground_friction squared; other links:
  0.5 x ground_friction, Bullet's default link friction) and priority 1.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.model import (
    LEG_NAMES,
    N_LEGS,
    Damage,
    Morphology,
    ServoArrays,
    _box_inertia,
    _rod_inertia_x,
)
from hexagait.sim.config import SimConfig
from hexagait.sim.engine import LOCK_TORQUE
from hexagait.sim.terrain import ground, parse_terrain, spawn

REPO_MJCF = Path(__file__).resolve().parents[2] / "urdf" / "hexapod.xml"
#: Bullet's default lateral friction of a link the model does not set (everything but feet).
BULLET_LINK_FRICTION = 0.5
#: Measured choices (docs/sim2sim.md): the friction cone and the solver; the integrator is
#: ``SimConfig.mujoco_integrator``. The pyramidal cone is Bullet's kind of friction cone (two
#: friction directions, each bounded).
CONE = "pyramidal"
SOLVER = "Newton"
#: MuJoCo's friction is soft: a stance foot under a steady sideways load creeps, so standing
#: legs splay until the servos carry the weight alone (body 2.4 mm lower, CF torques 2.7x
#: PyBullet's). The noslip pass enforces dry friction as Bullet's solver does (docs/sim2sim.md).
NOSLIP_ITERATIONS = 10
#: The noslip pass is Gauss-Seidel over the contacts in their order (a left leg's before its
#: mirror's), stopped early once an iteration improves less than its tolerance (MuJoCo's
#: default 1e-6): a walk can stop one iteration earlier than its mirror image, which broke
#: mirror symmetry by up to 0.8 % of r_GP on random rhythms. With no early stop both make all
#: NOSLIP_ITERATIONS, and mirror pairs agree to rounding, at every step and no measurable cost
#: (docs/sim2sim.md, "Mirror symmetry").
NOSLIP_TOLERANCE = 0.0
#: Robot geoms collide with the ground only (contype & conaffinity), as in PyBullet, where
#: self-collision is off.
_ROBOT_BITS = 'contype="2" conaffinity="1"'
_GROUND_BITS = 'contype="1" conaffinity="2"'


#: The hold of a locked joint: a stiff, well damped actuator limited to engine.LOCK_TORQUE (a
#: seized gearbox does not yield to the servo's compliance); its force is not the servo's.
LOCK_STIFFNESS = 200.0  # N m/rad
LOCK_DAMPING = 2.0  # N m s/rad
#: Actuators: the 18 position loops (joint order), then the 18 dead bands (joint order).
N_SERVO_JOINTS = 3 * N_LEGS
#: qpos layout: the free joint (position 3 + quaternion 4), then the 18 hinges in URDF joint
#: order (3*leg + k).
QPOS_JOINTS = 7
#: Sensor layout of the model: the six CF position loops' forces, the six CF dead bands'
#: forces, the six CF joints' speeds, per leg its tibia's contacts with the ground (count, then
#: the first one's position), and the count of all the robot's contacts with the ground.
CF_LOOP = slice(0, N_LEGS)
CF_BAND = slice(N_LEGS, 2 * N_LEGS)
CF_SPEED = slice(2 * N_LEGS, 3 * N_LEGS)
FOOT_CONTACTS = slice(3 * N_LEGS, 7 * N_LEGS)  # (6, 4): found, x, y, z
ALL_CONTACTS = 7 * N_LEGS


@dataclass(frozen=True)
class NativeServo:
    """The servos (and holds of locked joints) as MuJoCo model parameters.

    Per actuator (36: the position loops, then the dead bands): ``gain`` (gainprm[0]),
    ``bias`` (biasprm[0:3], shape (36, 3)) and ``force`` (the force range's upper bound; the
    lower is its negative). Per joint (18): ``damping`` and ``enabled`` (a servo drives it,
    so its torque is recorded). ``hold`` maps a locked joint to the angle its controls are
    pinned at."""

    gain: np.ndarray
    bias: np.ndarray
    force: np.ndarray
    damping: np.ndarray
    enabled: np.ndarray
    hold: Mapping[int, float]

    @property
    def cf_damping(self) -> np.ndarray:
        return self.damping[1::3]

    @property
    def cf_enabled(self) -> np.ndarray:
        return self.enabled[1::3]


def native_servo(servos: ServoArrays, hold: Mapping[int, float] | None = None) -> NativeServo:
    """``hexagait.model.actuator``'s servo law in MuJoCo's terms, joint by joint.

    With K = tau_stall / slope, margin m and b = tau_stall / omega_0 the joint gets
    clip(K e, +-(tau_stall + K m)) - clip(K e, +-K m) - b qdot, e = target - q: two affine
    actuators on the same control (the position loop and its dead band, whose difference is
    tau_stall * duty(e) exactly) and the back-EMF as the joint's damping, which implicit
    integrators treat implicitly. Against ``actuator.servo_torque`` the only difference is the
    current limit: it bounds the duty, not duty minus back-EMF (docs/sim2sim.md measures it).
    An unpowered joint has neither actuator nor damping; a joint in ``hold`` gets the stiff
    hold as its loop, no dead band and no damping."""
    hold = dict(hold or {})
    n = servos.n
    held = np.isin(np.arange(n), list(hold))
    on = np.asarray(servos.enabled, bool) & ~held
    stiffness = np.where(on, servos.stall_torque * servos.gain, 0.0)
    band = stiffness * servos.margin
    gain = np.concatenate([stiffness, -stiffness])
    bias = np.zeros((2 * n, 3))
    bias[:, 1] = -gain
    force = np.concatenate([np.where(on, servos.stall_torque, 0.0) + band, band])
    damping = np.where(on, servos.stall_torque * servos.inv_no_load_speed, 0.0)
    for joint in hold:
        gain[joint] = LOCK_STIFFNESS
        bias[joint] = (0.0, -LOCK_STIFFNESS, -LOCK_DAMPING)
        force[joint] = LOCK_TORQUE
    return NativeServo(gain, bias, force, damping, on, hold)


def apply_native_servo(model: Any, servo: NativeServo) -> None:
    """Write ``servo`` into a compiled MjModel (dofs after the free joint's six)."""
    model.actuator_gainprm[:, 0] = servo.gain
    model.actuator_biasprm[:, 0:3] = servo.bias
    model.actuator_forcerange[:, 0] = -servo.force
    model.actuator_forcerange[:, 1] = servo.force
    model.dof_damping[6:] = servo.damping


def servo_model(model: Any, servos: ServoArrays, damage: Damage) -> NativeServo:
    """The native servo of ``servos`` with ``damage``'s locked joints held, written into
    ``model``; returned for the controls and the torque readings."""
    native = native_servo(servos, damage.locked())
    apply_native_servo(model, native)
    return native


def start_world(mj: Any, model: Any, data: Any, start: np.ndarray) -> None:
    """``data`` as an episode starts (both MuJoCo paths): reset to qpos0, the body at
    (0, 0, start_height), upright and at rest, the joints in the ``start`` pose."""
    mj.mj_resetData(model, data)
    data.qpos[QPOS_JOINTS:] = start
    mj.mj_forward(model, data)


def control_rows(
    targets: np.ndarray, servo: NativeServo, out: np.ndarray | None = None
) -> np.ndarray:
    """The 36 actuators' controls for joint target rows (…, 18): the targets twice (loop and
    dead band), held joints pinned at their angles; written into ``out`` (shape (…, 36): a
    preallocated buffer, or ``MjData.ctrl`` itself) when given, else into a new array."""
    if out is None:
        out = np.empty((*np.shape(targets)[:-1], 2 * N_SERVO_JOINTS))
    out[..., :N_SERVO_JOINTS] = targets
    out[..., N_SERVO_JOINTS:] = targets
    for joint, angle in servo.hold.items():
        out[..., joint] = angle
        out[..., N_SERVO_JOINTS + joint] = angle
    return out


def cf_torque(summed: np.ndarray, servo: NativeServo, scale: float = 1.0) -> np.ndarray:
    """The CF servos' torque from (summed) sensor rows (…, 18): loop plus dead band minus
    damping times speed, times ``scale`` (1 / steps: the mean), zero where no servo drives the
    joint (unpowered, or held by a lock)."""
    tau = summed[..., CF_LOOP] + summed[..., CF_BAND] - servo.cf_damping * summed[..., CF_SPEED]
    return np.where(servo.cf_enabled, tau * scale, 0.0)


def contacts(sensed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foot contacts (…, 6), their ground positions (…, 6, 2; NaN without contact) and body
    contact (…: any other link on the ground) from sensor rows (…, nsensordata)."""
    feet = sensed[..., FOOT_CONTACTS].reshape(*sensed.shape[:-1], N_LEGS, 4)
    touching = feet[..., 0] > 0
    where = np.where(touching[..., None], feet[..., 1:3], np.nan)
    body = sensed[..., ALL_CONTACTS] > feet[..., 0].sum(axis=-1)
    return touching, where, body


#: Where each foot's contact count (then its x and y) sits in a sensor row, and the offsets
#: of a CF joint's dead-band force and speed from its loop force (the layout above).
_FOOT_FOUND = tuple(range(FOOT_CONTACTS.start, FOOT_CONTACTS.stop, 4))
_BAND = CF_BAND.start - CF_LOOP.start
_SPEED = CF_SPEED.start - CF_LOOP.start


@dataclass(frozen=True)
class RowReader:
    """``cf_torque`` and ``contacts`` of ONE sensor row given as plain floats (one
    ``MjData.sensordata.tolist()``), the same tests in the same arithmetic: a Gymnasium step
    plays one iteration, where NumPy's fixed cost per call would be most of the reading's
    time (docs/gym.md, Overhead). Built once per servo state (``of``); tests hold it to the
    array functions bit for bit."""

    #: per CF joint (leg order): its loop sensor's index, its damping, whether a servo drives it
    cf: tuple[tuple[int, float, bool], ...]

    @classmethod
    def of(cls, servo: NativeServo) -> RowReader:
        loops = range(CF_LOOP.start, CF_LOOP.stop)
        damping, enabled = servo.cf_damping.tolist(), servo.cf_enabled.tolist()
        return cls(tuple(zip(loops, damping, enabled, strict=True)))

    def cf_torque(self, summed: list[float], scale: float = 1.0) -> list[float]:
        """``cf_torque`` of one (summed) sensor row."""
        s = summed
        return [
            (s[j] + s[j + _BAND] - c * s[j + _SPEED]) * scale if on else 0.0 for j, c, on in self.cf
        ]

    @staticmethod
    def contacts(sensed: list[float]) -> tuple[list[bool], list[list[float]], bool]:
        """``contacts`` of one sensor row: the feet touching, where (NaN without contact),
        and whether any other link touches."""
        touching, where, found = [], [], 0.0
        for i in _FOOT_FOUND:
            n = sensed[i]
            found += n
            if n > 0:
                touching.append(True)
                where.append(sensed[i + 1 : i + 3])
            else:
                touching.append(False)
                where.append([math.nan, math.nan])
        return touching, where, sensed[ALL_CONTACTS] > found


def _f(v: float) -> str:
    return f"{v:.6g}"


def _v(values) -> str:
    return " ".join(_f(c) for c in values)


def _exact(values) -> str:
    """Numbers written in full (the terrain's geometry is PyBullet's to the last bit)."""
    return " ".join(repr(float(c)) for c in values)


def _inertial(ind: str, m: float, pos, inertia) -> str:
    return f'{ind}<inertial pos="{_v(pos)}" mass="{_f(m)}" diaginertia="{_v(inertia)}"/>\n'


def to_mjcf(morphology: Morphology | None = None, config: SimConfig | None = None) -> str:
    """The MJCF text of ``morphology`` in the world of ``config`` (defaults: the repo model)."""
    m = morphology or Morphology()
    cfg = config or SimConfig()
    mu_foot = cfg.ground_friction * cfg.ground_friction
    mu_link = BULLET_LINK_FRICTION * cfg.ground_friction
    bx, by, bz = m.body_size
    wx, wy = m.body_waist
    cs, fs = (m.coxa, 0.032, 0.030), (m.femur, 0.026, 0.036)
    foot_r = m.foot_radius
    shank_r = 0.6 * foot_r
    stall = m.servo.stall_torque
    stiffness = m.servo.stiffness
    band = stiffness * m.servo.compliance_margin
    foot = (
        f'{_ROBOT_BITS} priority="1" friction="{_f(mu_foot)} 0 0" '
        f'solref="{_f(-cfg.foot_stiffness)} {_f(-cfg.foot_damping)}"'
    )
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by hexagait.sim.mjcf from Morphology() and SimConfig();"
        " do not edit by hand. -->\n",
        '<mujoco model="hexagait_phantomx_like">\n',
        '  <compiler angle="radian" autolimits="true"/>\n',
        f'  <option timestep="{_f(cfg.step_dt / cfg.engine_substeps)}" '
        f'gravity="0 0 {_f(-cfg.gravity)}" integrator="{cfg.mujoco_integrator}" cone="{CONE}" '
        f'solver="{SOLVER}" iterations="{cfg.solver_iterations}" '
        f'noslip_iterations="{NOSLIP_ITERATIONS}" noslip_tolerance="{_f(NOSLIP_TOLERANCE)}"/>\n',
        "  <default>\n",
        # condim 3: sliding friction only, as Bullet without spinning or rolling friction
        f'    <geom condim="3" {_ROBOT_BITS} priority="1" friction="{_f(mu_link)} 0 0"/>\n',
        f'    <joint type="hinge" range="-2.6 2.6" armature="{_f(m.servo.armature)}" '
        f'damping="{_f(m.servo.damping)}" frictionloss="0"/>\n',
        f'    <general gainprm="{_f(stiffness)}" biastype="affine" '
        f'biasprm="0 {_f(-stiffness)} 0" forcerange="{_f(-stall - band)} {_f(stall + band)}"/>\n',
        '    <default class="band">\n'
        f'      <general gainprm="{_f(-stiffness)}" biastype="affine" '
        f'biasprm="0 {_f(stiffness)} 0" forcerange="{_f(-band)} {_f(band)}"/>\n'
        "    </default>\n",
        "  </default>\n",
        *_terrain_asset(cfg),
        "  <worldbody>\n",
        _ground_geom(cfg),
        _body_start(cfg, m),
        '      <freejoint name="root"/>\n',
        _inertial("      ", m.body_mass, (0, 0, 0), _box_inertia(m.body_mass, bx, by, bz)),
        f'      <geom name="plate" type="box" size="{_v((bx / 2, by / 2, bz / 2))}"/>\n',
        f'      <geom name="waist" type="box" size="{_v((wx / 2, wy / 2, bz / 2))}"/>\n',
    ]
    for leg in range(N_LEGS):
        x, y, yaw = m.pivot(leg)
        p = f"leg{leg}"
        i1, i2, i3 = "      ", "        ", "          "
        out.append(f"      <!-- leg {leg}: {LEG_NAMES[leg]} -->\n")
        out.append(f'      <body name="{p}_coxa" pos="{_v((x, y, 0))}" euler="0 0 {_f(yaw)}">\n')
        out.append(f'{i2}<joint name="{p}_bc" axis="0 0 1"/>\n')
        out.append(_inertial(i2, m.coxa_mass, (cs[0] / 2, 0, 0), _box_inertia(m.coxa_mass, *cs)))
        out.append(
            f'{i2}<geom name="{p}_coxa" type="box" pos="{_v((cs[0] / 2, 0, 0))}" '
            f'size="{_v(c / 2 for c in cs)}"/>\n'
        )
        # positive CF / FT angles raise the distal segment (about -y of the leg frame)
        out.append(f'{i2}<body name="{p}_femur" pos="{_v((m.coxa, 0, 0))}">\n')
        out.append(f'{i3}<joint name="{p}_cf" axis="0 -1 0"/>\n')
        out.append(_inertial(i3, m.femur_mass, (fs[0] / 2, 0, 0), _box_inertia(m.femur_mass, *fs)))
        out.append(
            f'{i3}<geom name="{p}_femur" type="box" pos="{_v((fs[0] / 2, 0, 0))}" '
            f'size="{_v(c / 2 for c in fs)}"/>\n'
        )
        i4 = i3 + "  "
        tibia, tibia_mass = m.tibia_length(leg), m.tibia_mass_of(leg)
        foot_x = tibia - foot_r  # sphere centre: the foot tip is at the tibia's length
        out.append(f'{i3}<body name="{p}_tibia" pos="{_v((m.femur, 0, 0))}">\n')
        out.append(f'{i4}<joint name="{p}_ft" axis="0 -1 0"/>\n')
        out.append(
            _inertial(
                i4,
                tibia_mass,
                (tibia / 2, 0, 0),
                _rod_inertia_x(tibia_mass, foot_r, tibia),
            )
        )
        # the whole tibia is compliant, as PyBullet's contactStiffness on the tibia link
        out.append(
            f'{i4}<geom name="{p}_shank" type="cylinder" pos="{_v((foot_x / 2, 0, 0))}" '
            f'euler="0 {_f(math.pi / 2)} 0" size="{_v((shank_r, foot_x / 2))}" {foot}/>\n'
        )
        out.append(
            f'{i4}<geom name="{p}_foot" type="sphere" pos="{_v((foot_x, 0, 0))}" '
            f'size="{_f(foot_r)}" {foot}/>\n'
        )
        out.append(f"{i3}</body>\n{i2}</body>\n{i1}</body>\n")
    out.append("    </body>\n  </worldbody>\n  <actuator>\n")
    for leg in range(N_LEGS):
        for j in ("bc", "cf", "ft"):
            out.append(f'    <general name="leg{leg}_{j}" joint="leg{leg}_{j}"/>\n')
    for leg in range(N_LEGS):
        for j in ("bc", "cf", "ft"):
            out.append(
                f'    <general name="leg{leg}_{j}_band" class="band" joint="leg{leg}_{j}"/>\n'
            )
    out.append("  </actuator>\n  <sensor>\n")
    for leg in range(N_LEGS):
        out.append(f'    <actuatorfrc name="leg{leg}_cf_loop" actuator="leg{leg}_cf"/>\n')
    for leg in range(N_LEGS):
        out.append(f'    <actuatorfrc name="leg{leg}_cf_band" actuator="leg{leg}_cf_band"/>\n')
    for leg in range(N_LEGS):
        out.append(f'    <jointvel name="leg{leg}_cf_speed" joint="leg{leg}_cf"/>\n')
    # the ground: its one geom on flat ground (as it always was), else the world body's
    # geoms (a staircase's boxes; the robot is a body of its own)
    ground_of = 'geom2="ground"' if parse_terrain(cfg.terrain).flat else 'body2="world"'
    for leg in range(N_LEGS):
        out.append(
            f'    <contact name="leg{leg}_touch" body1="leg{leg}_tibia" {ground_of} '
            'data="found pos" num="1"/>\n'
        )
    out.append(f'    <contact name="robot_touch" subtree1="body" {ground_of} data="found"/>\n')
    out.append("  </sensor>\n</mujoco>\n")
    return "".join(out)


#: Thickness of a heightfield's base below its lowest sample (MuJoCo's z_bottom).
HFIELD_BASE = 0.1
#: MuJoCo's arena on a heightfield (the default, about 14 MB, overflows when the robot lies
#: on it: tests/test_terrain.py).
HFIELD_MEMORY = "64M"


def _terrain_asset(cfg: SimConfig) -> list[str]:
    """The heightfield asset of a sampled terrain (none otherwise). Its elevations are
    written into the compiled model (``compile_model``), not the text."""
    field = ground(cfg.terrain, cfg.terrain_seed).field
    if field is None:
        return []
    rx, ry = field.half_size
    top = field.high - field.low
    return [
        # a body or thigh lying on a heightfield touches it in up to 50 points per geom, and
        # the noslip pass's dense matrix grows with their square: room for ~700 contacts
        f'  <size memory="{HFIELD_MEMORY}"/>\n',
        "  <asset>\n",
        f'    <hfield name="terrain" nrow="{field.ny}" ncol="{field.nx}" '
        f'size="{_f(rx)} {_f(ry)} {top!r} {_f(HFIELD_BASE)}"/>\n',
        "  </asset>\n",
    ]


def _ground_geom(cfg: SimConfig) -> str:
    """The ground: the plane z = 0 (flat), the tilted plane of a slope, or the heightfield
    centred on its grid with its lowest sample at its position's z."""
    common = f'{_GROUND_BITS} priority="0" friction="{_f(cfg.ground_friction)} 0 0"'
    g = ground(cfg.terrain, cfg.terrain_seed)
    floor = (
        f'    <geom name="floor" type="plane" size="0 0 1" pos="0 0 {g.floor!r}" {common}/>\n'
        if g.floor is not None
        else ""
    )
    if g.field is not None:
        cx, cy = g.field.centre
        return floor + (
            f'    <geom name="ground" type="hfield" hfield="terrain" '
            f'pos="{cx!r} {cy!r} {g.field.low!r}" {common}/>\n'
        )
    if g.boxes:  # a staircase: the first step is "ground"
        return floor + "".join(
            f'    <geom name="{"ground" if k == 0 else f"step{k}"}" type="box" '
            f'pos="{_exact(b.centre)}" size="{_exact(b.half_extents)}" {common}/>\n'
            for k, b in enumerate(g.boxes)
        )
    if g.terrain.flat:
        return f'    <geom name="ground" type="plane" size="0 0 1" {common}/>\n'
    nx, ny, nz = g.normal
    tilt = f'zaxis="{nx!r} {ny!r} {nz!r}"'
    return f'    <geom name="ground" type="plane" size="0 0 1" {tilt} {common}/>\n'


def _body_start(cfg: SimConfig, m: Morphology) -> str:
    """The body's element, placed where the episode starts (``terrain.spawn``)."""
    if parse_terrain(cfg.terrain).flat:
        return f'    <body name="body" pos="0 0 {_f(cfg.start_height)}">\n'
    (x, y, z), (qx, qy, qz, qw) = spawn(cfg.terrain, cfg.terrain_seed, cfg.start_height, m)
    return f'    <body name="body" pos="{x!r} {y!r} {z!r}" quat="{qw!r} {qx!r} {qy!r} {qz!r}">\n'


def compile_model(mj: Any, morphology: Morphology, config: SimConfig) -> Any:
    """The compiled MjModel of ``to_mjcf(morphology, config)``, a heightfield's elevations
    written in: the terrain's samples normalised to [0, 1] over their range (MuJoCo's
    elevation = z_top x data above the geom's z), rows along y, columns along x."""
    model = mj.MjModel.from_xml_string(to_mjcf(morphology, config))
    field = ground(config.terrain, config.terrain_seed).field
    if field is not None:
        span = field.high - field.low
        model.hfield_data[:] = ((field.heights - field.low) / span).ravel()
    return model


def write_default_mjcf(path: Path = REPO_MJCF) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_mjcf())
    return path


if __name__ == "__main__":
    print(write_default_mjcf())
