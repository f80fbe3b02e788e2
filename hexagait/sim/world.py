"""PyBullet simulation of the hexapod: one DIRECT client per process, a fresh world per episode.

The per-iteration loop is the hot path. It only talks to PyBullet with array calls and
appends raw readings to lists; everything derived (heading, velocities, reward, slip) is
computed afterwards with NumPy over whole arrays.

The joints are driven by the physical servo model of ``hexagait.model.actuator``: at every physics
step the loop reads the joint states, computes each servo's torque and applies it with
TORQUE_CONTROL. (PyBullet's POSITION_CONTROL motor is a velocity constraint whose stiffness
depends on the step and on the solver's iterations, so it has no physical meaning; see
docs/fidelity.md for the convergence study that replaced it.)

PyBullet traps handled here: gravity is set explicitly; the default velocity motors are
switched off (force 0) before torques are applied; PyBullet has no joint armature, so the
servo's reflected rotor inertia is added to the child link's inertia about the joint axis
(which also adds it to the body's rotational inertia: urdf/README.md); the world is rebuilt
for every episode, because ``resetSimulation`` + reload is deterministic while restoring
saved states is not.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np

from hexagait.model.actuator import ServoArrays, servo_arrays, servo_torque
from hexagait.model.damage import Damage
from hexagait.model.legs import N_LEGS
from hexagait.model.rhythm import ITERATIONS_PER_MC
from hexagait.model.robot import Morphology, Servo, urdf_path
from hexagait.sim._pybullet import pybullet

N_JOINTS = 3 * N_LEGS
CF_JOINTS = tuple(3 * leg + 1 for leg in range(N_LEGS))
TIBIA_LINKS = tuple(3 * leg + 2 for leg in range(N_LEGS))
#: Inertia axis of each joint's child link that the joint turns about: BC about z, CF and FT
#: about y (the URDF's inertial frames are aligned with the joint frames).
_JOINT_AXIS = tuple((2, 1, 1)[j % 3] for j in range(N_JOINTS))
#: A physics step must divide the control step once both are rounded to this many decimals.
_DT_DECIMALS = 8
#: The engines a SimConfig may name; MuJoCo's simulation lives in ``hexagait.sim.mujoco_world``.
ENGINES = ("pybullet", "mujoco")
MUJOCO_INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")


@dataclass(frozen=True)
class SimConfig:
    """Engine and world settings; recorded in every run's sidecar, settable with ``--sim``."""

    mc_seconds: float = 1.11  # simulated seconds per motion cycle (222 control iterations)
    #: Seconds per physics step; must divide the control step (mc_seconds / 222). The servo
    #: torques are recomputed at every physics step.
    physics_dt: float = 0.005
    #: Bullet's internal substeps per physics step (its numSubSteps), the servo torque held.
    engine_substeps: int = 1
    solver_iterations: int = 5  # docs/fidelity.md: more change nothing with the torque servo
    gravity: float = 9.81
    ground_friction: float = 1.0  # lateral friction of plane and feet (Bullet multiplies them)
    #: Compliant feet (rubber tips). Soft contacts make the normal forces unique, which removes
    #: most of the left/right bias of Bullet's sequential solver (docs/deviations.md).
    foot_stiffness: float = 1e4  # N/m
    foot_damping: float = 100.0  # N s/m
    start_height: float = 0.16  # body centre at spawn, feet slightly above the plane
    settle_seconds: float = 0.4  # standing still before the first logged iteration
    tip_over_cos: float = 0.5  # body up-axis z below cos 60 deg counts as tipped over
    blow_up_speed: float = 20.0  # m/s; faster means the integration exploded
    #: The physics engine (``--engine``): PyBullet, or MuJoCo from the optional extra.
    engine: str = "pybullet"
    #: MuJoCo's integrator: RK4 is within 1 % of the converged gaits at 5 ms, implicitfast
    #: costs half as much (docs/sim2sim.md). PyBullet ignores it.
    mujoco_integrator: str = "RK4"

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"--engine must be one of {', '.join(ENGINES)}, got {self.engine!r}")
        if self.mujoco_integrator not in MUJOCO_INTEGRATORS:
            raise ValueError(
                f"--sim mujoco_integrator must be one of {', '.join(MUJOCO_INTEGRATORS)}, "
                f"got {self.mujoco_integrator!r}"
            )
        positive = ("mc_seconds", "physics_dt", "gravity", "foot_stiffness", "start_height")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"--sim {name} must be a positive number, got {value!r}")
        for name in ("ground_friction", "foot_damping", "settle_seconds", "blow_up_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"--sim {name} must be a non-negative number, got {value!r}")
        for name in ("engine_substeps", "solver_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"--sim {name} must be an integer of at least 1, got {value!r}")
        if not math.isfinite(self.tip_over_cos):
            raise ValueError(f"--sim tip_over_cos must be a finite number, got {self.tip_over_cos}")
        n = round(self.control_dt / self.physics_dt)
        if n < 1 or round(self.control_dt / n, _DT_DECIMALS) != round(
            self.physics_dt, _DT_DECIMALS
        ):
            raise ValueError(
                f"--sim physics_dt={self.physics_dt:g} does not divide the control step "
                f"{self.control_dt:g} s; use control step / n, e.g. {self.control_dt / 2:.8g} "
                f"or {self.control_dt / 4:.8g}"
            )

    @property
    def control_dt(self) -> float:
        return self.mc_seconds / ITERATIONS_PER_MC

    @property
    def settle_iterations(self) -> int:
        """Control iterations of standing still before an episode's first logged one."""
        return max(1, round(self.settle_seconds / self.control_dt))

    @property
    def steps_per_iteration(self) -> int:
        """Physics steps per control iteration."""
        return round(self.control_dt / self.physics_dt)

    @property
    def step_dt(self) -> float:
        """The physics step actually used: the control step divided exactly."""
        return self.control_dt / self.steps_per_iteration

    def as_dict(self) -> dict:
        d = asdict(self)
        d["control_dt"] = self.control_dt
        d["steps_per_iteration"] = self.steps_per_iteration
        d["step_dt"] = self.step_dt
        return d


#: What ``--sim NAME=VALUE`` may set: every SimConfig field, the servo's constants as
#: servo.NAME and the robot's numeric dimensions and masses as model.NAME.
SIM_FIELDS = tuple(f.name for f in fields(SimConfig))
SERVO_FIELDS = tuple(f"servo.{f.name}" for f in fields(Servo))
MODEL_FIELDS = tuple(f"model.{f.name}" for f in fields(Morphology) if f.type in (float, "float"))


def _parse_value(name: str, text: str, kind: type) -> Any:
    if kind is str:
        return text
    try:
        if kind is int:
            value = float(text)
            if not value.is_integer():
                raise ValueError
            return int(value)
        value = float(text)
    except (TypeError, ValueError, OverflowError):
        what = "an integer" if kind is int else "a number"
        raise ValueError(f"--sim {name}={text}: the value must be {what}") from None
    if not math.isfinite(value):
        raise ValueError(f"--sim {name}={text}: the value must be finite")
    return value


def apply_sim_options(
    options: Iterable[str],
    config: SimConfig | None = None,
    morphology: Morphology | None = None,
) -> tuple[SimConfig, Morphology]:
    """``--sim NAME=VALUE`` settings applied to a SimConfig and a Morphology (its servo
    under servo.NAME, its dimensions and masses under model.NAME).

    Raises ValueError with a one-line message that lists the valid names.
    """
    config = config or SimConfig()
    morphology = morphology or Morphology()
    changes: dict[str, dict[str, Any]] = {"sim": {}, "servo": {}, "model": {}}
    kinds: dict[str, dict[str, Any]] = {
        "sim": {f.name: f.type for f in fields(SimConfig)},
        "servo": {f.name: f.type for f in fields(Servo)},
        "model": {n[6:]: float for n in MODEL_FIELDS},
    }
    for option in options:
        name, sep, text = str(option).partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError(f"--sim {option!r}: expected NAME=VALUE, e.g. physics_dt=0.0025")
        group, dot, key = name.partition(".")
        if not dot:
            group, key = "sim", name
        if group not in kinds or key not in kinds[group]:
            valid = ", ".join(SIM_FIELDS + SERVO_FIELDS + MODEL_FIELDS)
            raise ValueError(f"--sim {name!r} is not a setting; valid names: {valid}")
        changes[group][key] = _parse_value(name, text.strip(), _type_of(kinds[group][key]))
    servo = replace(morphology.servo, **changes["servo"])
    _check_servo(servo)
    for key, value in changes["model"].items():
        if not value > 0 and key != "corner_splay":
            raise ValueError(f"--sim model.{key} must be positive, got {value}")
    model = replace(morphology, servo=servo, **changes["model"])
    return replace(config, **changes["sim"]), model


def _type_of(annotation: Any) -> type:
    if annotation in (str, "str"):
        return str
    return int if annotation in (int, "int") else float


def _check_servo(servo: Servo) -> None:
    for name in ("stall_torque", "compliance_margin", "armature"):
        if not getattr(servo, name) >= 0:
            raise ValueError(f"--sim servo.{name} must be non-negative")
    for name in ("no_load_speed", "compliance_slope"):
        if not getattr(servo, name) > 0:
            raise ValueError(f"--sim servo.{name} must be positive")


@dataclass
class Recording:
    """Raw per-iteration readings of one episode (index k = after control iteration k)."""

    position: np.ndarray  # (n+1, 3) body position; row 0 is the state before iteration 0
    quaternion: np.ndarray  # (n+1, 4) body orientation (x, y, z, w)
    cf_torque: np.ndarray  # (n, 6) CF servo torque, mean over the iteration's steps, N m
    contacts: np.ndarray | None  # (n, 6) bool, foot touching the ground (None: lean sensing)
    body_contact: np.ndarray | None  # (n,) bool, any other link on the ground (None: lean)
    targets: np.ndarray  # (n, 18) joint targets commanded to the servos
    status: str = "ok"  # "ok", "tipped_over" or "blew_up"
    failed_at: int | None = None  # first iteration at which the failure was detected
    joint_positions: np.ndarray | None = None  # (n, 18) measured joint angles
    #: (n, 6, 2) ground-plane position of each foot's contact point (NaN: no contact)
    foot_contact_xy: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.cf_torque)


def _empty_buffers() -> dict[str, list]:
    return {"pos": [], "orn": [], "tau": [], "q": [], "contact": [], "body": [], "foot_xy": []}


def uniform_servos(servo: Servo, damage: Damage | None = None) -> ServoArrays:
    """The same servo on all 18 joints, weakened, slowed or unpowered where ``damage`` says.

    A locked joint is unpowered too: the simulation holds it instead (``Simulation``)."""
    damage = damage or Damage()
    powered = damage.powered()
    for joint in damage.locked():
        powered[joint] = False
    return servo_arrays(
        servo.stall_torque * damage.stall_torque_scale(),
        servo.no_load_speed * damage.no_load_speed_scale(),
        np.full(N_JOINTS, servo.compliance_slope),
        np.full(N_JOINTS, servo.compliance_margin),
        enabled=powered,
    )


#: Torque limit of the hold that keeps a locked joint at its angle (a seized gearbox).
LOCK_TORQUE = 50.0


@dataclass
class Simulation:
    """Owns one PyBullet client; ``reset`` builds a fresh, deterministic world.

    ``gui=True`` opens PyBullet's window instead of the headless DIRECT client and paces the
    stepping to real time, so that a person can watch; the physics is the same.
    """

    config: SimConfig = field(default_factory=SimConfig)
    morphology: Morphology = field(default_factory=Morphology)
    client: int = -1
    gui: bool = False

    def __post_init__(self) -> None:
        if self.config.engine != "pybullet":
            raise ValueError(
                f"Simulation is the PyBullet engine; for --engine {self.config.engine} use "
                "episode.simulation(setup), which picks the engine's class"
            )
        self.client = pybullet.connect(pybullet.GUI if self.gui else pybullet.DIRECT)
        if self.client < 0:
            raise RuntimeError("PyBullet could not open its window (no display?)")
        self._urdf = str(urdf_path(self.morphology))
        self._joints = list(range(N_JOINTS))
        self.damage = Damage()
        self.servos = uniform_servos(self.morphology.servo)
        self.robot = -1
        self.plane = -1

    def close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(self.client):
            pybullet.disconnect(self.client)
        self.client = -1

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- world -------------------------------------------------------------------------
    def reset(
        self, start_targets: np.ndarray, full: bool = True, damage: Damage | None = None
    ) -> None:
        """Fresh world with the robot spawned in the ``start_targets`` pose and settled.

        Starts a new recording; ``advance`` appends to it and ``recording`` returns it. With
        ``full=False`` (lean sensing, for fitness evaluations) only the body pose and the CF
        torques are read: no foot contacts and no joint angles, which the reward does not use.
        ``damage`` (weak, slow, free or locked joints) acts from the start, the settling
        included; ``set_damage`` changes it during a run. (A shortened leg is a different
        robot, ``Morphology.tibia_scale``, and lost legs are the controller's business.)
        """
        c, cfg = self.client, self.config
        pybullet.resetSimulation(physicsClientId=c)
        pybullet.setGravity(0, 0, -cfg.gravity, physicsClientId=c)
        pybullet.setPhysicsEngineParameter(
            fixedTimeStep=cfg.step_dt,
            numSolverIterations=cfg.solver_iterations,
            numSubSteps=cfg.engine_substeps if cfg.engine_substeps > 1 else 0,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        plane_shape = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=c)
        self.plane = pybullet.createMultiBody(0, plane_shape, physicsClientId=c)
        pybullet.changeDynamics(
            self.plane,
            -1,
            lateralFriction=cfg.ground_friction,
            restitution=0.0,
            physicsClientId=c,
        )
        self.robot = pybullet.loadURDF(
            self._urdf,
            basePosition=[0, 0, cfg.start_height],
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        for link in TIBIA_LINKS:
            pybullet.changeDynamics(
                self.robot,
                link,
                lateralFriction=cfg.ground_friction,
                restitution=0.0,
                contactStiffness=cfg.foot_stiffness,
                contactDamping=cfg.foot_damping,
                physicsClientId=c,
            )
        self._add_armature()
        # the joints are driven by torques: switch off the default velocity motors
        pybullet.setJointMotorControlArray(
            self.robot,
            self._joints,
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * N_JOINTS,
            forces=[0.0] * N_JOINTS,
            physicsClientId=c,
        )
        start = np.asarray(start_targets, dtype=float)
        for j in self._joints:
            pybullet.resetJointState(self.robot, j, float(start[j]), physicsClientId=c)
        self.damage = Damage()  # a new world holds no lock yet
        self.set_damage(damage or Damage())
        self._settle(start, full)

    def _settle(self, start: np.ndarray, full: bool) -> None:
        """Stand in the ``start`` pose (readings thrown away), then start a new recording.

        Shared by the engines; each gives ``_pose`` and ``_drive``."""
        self._full = False
        self._drive(
            np.broadcast_to(start, (self.config.settle_iterations, N_JOINTS)), _empty_buffers()
        )
        self._full = full
        pos, orn = self._pose()
        self._buf = _empty_buffers()
        self._buf["pos"].append(pos)
        self._buf["orn"].append(orn)
        self._targets: list[np.ndarray] = []
        self.status = "ok"
        self.failed_at: int | None = None

    def _pose(self) -> tuple[Any, Any]:
        """Body position and (x, y, z, w) orientation now."""
        return pybullet.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)

    def set_damage(self, damage: Damage) -> None:
        """Weaken, slow, free or lock joints from now on (``hexagait.model.damage``).

        A locked joint is held at its angle by a stiff constraint motor of LOCK_TORQUE
        (Bullet's position motor: a seized gearbox does not yield to the servo's compliance).
        """
        released = sorted(set(self.damage.locked()) - set(damage.locked()))
        if released:  # joints locked before and not now: no hold any more
            pybullet.setJointMotorControlArray(
                self.robot,
                released,
                pybullet.VELOCITY_CONTROL,
                targetVelocities=[0.0] * len(released),
                forces=[0.0] * len(released),
                physicsClientId=self.client,
            )
        self.damage = damage
        self.servos = uniform_servos(self.morphology.servo, damage)
        locked = damage.locked()
        if locked:
            joints = sorted(locked)
            pybullet.setJointMotorControlArray(
                self.robot,
                joints,
                pybullet.POSITION_CONTROL,
                targetPositions=[locked[j] for j in joints],
                forces=[LOCK_TORQUE] * len(joints),
                positionGains=[1.0] * len(joints),
                velocityGains=[1.0] * len(joints),
                physicsClientId=self.client,
            )

    def _add_armature(self) -> None:
        """The servo's reflected rotor inertia, added to each child link about its joint axis."""
        armature = self.morphology.servo.armature
        if armature <= 0:
            return
        c = self.client
        for j in self._joints:
            inertia = list(pybullet.getDynamicsInfo(self.robot, j, physicsClientId=c)[2])
            inertia[_JOINT_AXIS[j]] += armature
            pybullet.changeDynamics(self.robot, j, localInertiaDiagonal=inertia, physicsClientId=c)

    @property
    def n(self) -> int:
        """Control iterations recorded since the last ``reset``."""
        return len(self._buf["tau"])

    # -- stepping ----------------------------------------------------------------------
    def advance(self, targets: np.ndarray, check_every: int = ITERATIONS_PER_MC) -> str:
        """Play joint targets, shape (k, 18), and record; returns the status afterwards.

        Stops early when the robot tips over or the integration blows up. Checks run on every
        call and every ``check_every`` iterations within it: cheap, and early enough.
        """
        if self.status != "ok":
            return self.status
        rows = np.asarray(targets, dtype=float).reshape(-1, N_JOINTS)
        done = 0
        while done < len(rows):
            chunk = rows[done : done + check_every]
            first = self.n
            self._drive(chunk, self._buf)
            status, at = self._check(first)
            done += len(chunk)
            if status != "ok":
                self.status, self.failed_at = status, at
                break
        self._targets.append(rows[:done])
        return self.status

    def cf_torque_tail(self, m: int = 1) -> np.ndarray:
        """The last ``m`` CF torque readings, shape (m, 6) (zeros before the first one)."""
        tail = self._buf["tau"][-m:]
        out = np.zeros((m, N_LEGS))
        if tail:
            out[m - len(tail) :] = tail
        return out

    def recording(self) -> Recording:
        """Everything recorded since the last ``reset``, as arrays."""
        b, n, full = self._buf, self.n, self._full
        targets = np.concatenate(self._targets) if self._targets else np.zeros((0, N_JOINTS))
        return Recording(
            position=np.asarray(b["pos"], dtype=float).reshape(n + 1, 3),
            quaternion=np.asarray(b["orn"], dtype=float).reshape(n + 1, 4),
            cf_torque=np.asarray(b["tau"], dtype=float).reshape(n, N_LEGS),
            contacts=np.asarray(b["contact"], dtype=bool).reshape(n, N_LEGS) if full else None,
            body_contact=np.asarray(b["body"], dtype=bool).reshape(n) if full else None,
            targets=targets[:n],
            status=self.status,
            failed_at=self.failed_at,
            joint_positions=np.asarray(b["q"], dtype=float).reshape(n, N_JOINTS) if full else None,
            foot_contact_xy=(
                np.asarray(b["foot_xy"], dtype=float).reshape(n, N_LEGS, 2) if full else None
            ),
        )

    def _drive(self, rows: np.ndarray, buf: dict[str, list]) -> None:
        """The hot loop: per physics step read the joints, apply the servo torques, step;
        per control iteration sense. ``rows`` are the servos' targets, shape (k, 18)."""
        c, robot, plane = self.client, self.robot, self.plane
        joints, servos = self._joints, self.servos
        steps = self.config.steps_per_iteration
        inv_steps = 1.0 / steps
        control = pybullet.setJointMotorControlArray
        step = pybullet.stepSimulation
        states = pybullet.getJointStates
        base = pybullet.getBasePositionAndOrientation
        contacts = pybullet.getContactPoints
        torque_mode = pybullet.TORQUE_CONTROL
        cf = list(CF_JOINTS)
        # link index -> foot slot; the body (-1) and every other link count as body contact
        foot_of = {link: leg for leg, link in enumerate(TIBIA_LINKS)}
        pos_l, orn_l, tau_l, q_l = buf["pos"], buf["orn"], buf["tau"], buf["q"]
        con_l, body_l, foot_l = buf["contact"], buf["body"], buf["foot_xy"]
        full = self._full
        pace = self.gui
        if pace:
            import time

            wall0, dt = time.perf_counter(), self.config.control_dt
        angle = np.empty(N_JOINTS)
        speed = np.empty(N_JOINTS)
        for k, target in enumerate(rows):
            applied = np.zeros(N_JOINTS)
            for _ in range(steps):
                js = states(robot, joints, physicsClientId=c)
                for j, s in enumerate(js):
                    angle[j] = s[0]
                    speed[j] = s[1]
                tau = servo_torque(target, angle, speed, servos)
                control(robot, joints, torque_mode, forces=tau.tolist(), physicsClientId=c)
                step(physicsClientId=c)
                applied += tau
            tau_l.append((applied[cf] * inv_steps).tolist())
            if full:
                js = states(robot, joints, physicsClientId=c)
                feet = [False] * N_LEGS
                foot_xy = [[math.nan, math.nan] for _ in range(N_LEGS)]
                body = False
                for pt in contacts(robot, plane, physicsClientId=c):
                    leg = foot_of.get(pt[3])
                    if leg is None:
                        body = True
                    else:
                        feet[leg] = True
                        foot_xy[leg] = [pt[5][0], pt[5][1]]
                q_l.append([s[0] for s in js])
                con_l.append(feet)
                body_l.append(body)
                foot_l.append(foot_xy)
            p, o = base(robot, physicsClientId=c)
            pos_l.append(p)
            orn_l.append(o)
            if pace:  # real time for a watching person; never in headless runs
                lag = wall0 + (k + 1) * dt - time.perf_counter()
                if lag > 0:
                    time.sleep(lag)

    def _check(self, first: int) -> tuple[str, int | None]:
        return check_failure(self._buf["pos"], self._buf["orn"], first, self.config)


def check_failure(
    positions: list, orientations: list, first: int, config: SimConfig
) -> tuple[str, int | None]:
    """Detect blow-up (non-finite or absurd speed) and tip-over from iteration ``first`` on.

    ``positions`` and ``orientations`` hold one more row than iterations (the pre-start
    state), orientations as (x, y, z, w); shared by every engine's simulation."""
    pos = np.asarray(positions[first:], dtype=float)
    orn = np.asarray(orientations[first + 1 :], dtype=float)
    if len(orn) == 0:
        return "ok", None
    bad = ~np.isfinite(pos[1:]).all(axis=1) | ~np.isfinite(orn).all(axis=1)
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    bad |= ~(speed <= config.blow_up_speed * config.control_dt)
    if bad.any():
        return "blew_up", first + int(np.argmax(bad))
    up_z = 1.0 - 2.0 * (orn[:, 0] ** 2 + orn[:, 1] ** 2)
    tipped = up_z < config.tip_over_cos
    if tipped.any():
        return "tipped_over", first + int(np.argmax(tipped))
    return "ok", None


def heading(quaternion: np.ndarray) -> np.ndarray:
    """Unit forward vector of the body projected on the ground plane, shape (n, 2)."""
    x, y, z, w = (quaternion[:, i] for i in range(4))
    fx = 1.0 - 2.0 * (y * y + z * z)
    fy = 2.0 * (x * y + w * z)
    norm = np.hypot(fx, fy)
    norm = np.where(norm > 1e-12, norm, 1.0)
    return np.stack([fx / norm, fy / norm], axis=1)


def yaw(quaternion: np.ndarray) -> np.ndarray:
    h = heading(quaternion)
    return np.arctan2(h[:, 1], h[:, 0])


def roll_pitch(quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x, y, z, w = (quaternion[:, i] for i in range(4))
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch
