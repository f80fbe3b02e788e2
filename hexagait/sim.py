"""PyBullet simulation of the hexapod: one DIRECT client per process, a fresh world per episode.

The per-iteration loop is the hot path. It only talks to PyBullet with array calls and
appends raw readings to lists; everything derived (heading, velocities, reward) is computed
afterwards with NumPy over whole arrays.

PyBullet traps handled here (see ../shared/PYBULLET-NOTES.md): gravity is set explicitly,
motor force limits are passed on every command (PyBullet ignores URDF limits), servo speed
is enforced by rate-limiting the targets, the world is rebuilt for every episode because
``resetSimulation`` + reload is deterministic while restoring states is not.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ._pybullet import pybullet
from .legs import N_LEGS
from .rhythm import ITERATIONS_PER_MC
from .robot import Morphology, urdf_path

N_JOINTS = 3 * N_LEGS
CF_JOINTS = tuple(3 * leg + 1 for leg in range(N_LEGS))
TIBIA_LINKS = tuple(3 * leg + 2 for leg in range(N_LEGS))


@dataclass(frozen=True)
class SimConfig:
    """Engine and world settings; recorded in every run's sidecar."""

    mc_seconds: float = 1.11  # simulated seconds per motion cycle
    substeps: int = 1  # physics steps per control iteration
    solver_iterations: int = 50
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

    @property
    def control_dt(self) -> float:
        return self.mc_seconds / ITERATIONS_PER_MC

    @property
    def physics_dt(self) -> float:
        return self.control_dt / self.substeps

    def as_dict(self) -> dict:
        d = asdict(self)
        d["control_dt"] = self.control_dt
        d["physics_dt"] = self.physics_dt
        return d


@dataclass
class Recording:
    """Raw per-iteration readings of one episode (index k = after control iteration k)."""

    position: np.ndarray  # (n+1, 3) body position; row 0 is the state before iteration 0
    quaternion: np.ndarray  # (n+1, 4) body orientation (x, y, z, w)
    cf_torque: np.ndarray  # (n, 6) applied CF motor torque, N m
    contacts: np.ndarray | None  # (n, 6) bool, foot touching the ground (None: lean sensing)
    body_contact: np.ndarray | None  # (n,) bool, any other link on the ground (None: lean)
    targets: np.ndarray  # (n, 18) joint targets actually commanded (after rate limiting)
    status: str = "ok"  # "ok", "tipped_over" or "blew_up"
    failed_at: int | None = None  # first iteration at which the failure was detected
    joint_positions: np.ndarray | None = None  # (n, 18) measured joint angles

    @property
    def n(self) -> int:
        return len(self.cf_torque)


def _empty_buffers() -> dict[str, list]:
    return {"pos": [], "orn": [], "tau": [], "q": [], "contact": [], "body": []}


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
        self.client = pybullet.connect(pybullet.GUI if self.gui else pybullet.DIRECT)
        if self.client < 0:
            raise RuntimeError("PyBullet could not open its window (no display?)")
        self._urdf = str(urdf_path(self.morphology))
        self._joints = list(range(N_JOINTS))
        s = self.morphology.servo
        self._forces = [s.stall_torque] * N_JOINTS
        self._kp = [s.position_gain] * N_JOINTS
        self._kd = [s.velocity_gain] * N_JOINTS
        self._max_step = s.max_speed * self.config.control_dt
        self.robot = -1
        self.plane = -1
        self._last_target: np.ndarray | None = None

    def close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(self.client):
            pybullet.disconnect(self.client)
        self.client = -1

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- world -------------------------------------------------------------------------
    def reset(self, start_targets: np.ndarray, full: bool = True) -> None:
        """Fresh world with the robot spawned in the ``start_targets`` pose and settled.

        Starts a new recording; ``advance`` appends to it and ``recording`` returns it. With
        ``full=False`` (lean sensing, for fitness evaluations) only the body pose and the CF
        torques are read: no foot contacts and no joint angles, which the reward does not use.
        """
        c, cfg = self.client, self.config
        pybullet.resetSimulation(physicsClientId=c)
        pybullet.setGravity(0, 0, -cfg.gravity, physicsClientId=c)
        pybullet.setPhysicsEngineParameter(
            fixedTimeStep=cfg.physics_dt,
            numSolverIterations=cfg.solver_iterations,
            numSubSteps=0,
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
        start = np.asarray(start_targets, dtype=float)
        for j in self._joints:
            pybullet.resetJointState(self.robot, j, float(start[j]), physicsClientId=c)
        self._last_target = start.copy()
        settle = [start.tolist()] * max(1, round(cfg.settle_seconds / cfg.control_dt))
        self._full = False  # the settling readings are thrown away
        self._drive(settle, _empty_buffers())
        self._full = full
        pos, orn = pybullet.getBasePositionAndOrientation(self.robot, physicsClientId=c)
        self._buf = _empty_buffers()
        self._buf["pos"].append(pos)
        self._buf["orn"].append(orn)
        self._targets: list[np.ndarray] = []
        self.status = "ok"
        self.failed_at: int | None = None

    @property
    def n(self) -> int:
        """Control iterations recorded since the last ``reset``."""
        return len(self._buf["tau"])

    # -- stepping ----------------------------------------------------------------------
    def rate_limit(self, targets: np.ndarray) -> np.ndarray:
        """Servo speed limit: targets move at most max_speed * control_dt per iteration."""
        out = np.empty_like(targets, dtype=float)
        last = self._last_target
        lim = self._max_step
        for k, row in enumerate(targets):
            last = last + np.clip(row - last, -lim, lim)
            out[k] = last
        self._last_target = last
        return out

    def advance(self, targets: np.ndarray, check_every: int = ITERATIONS_PER_MC) -> str:
        """Play joint targets, shape (k, 18), and record; returns the status afterwards.

        Stops early when the robot tips over or the integration blows up. Checks run on every
        call and every ``check_every`` iterations within it: cheap, and early enough.
        """
        if self.status != "ok":
            return self.status
        limited = self.rate_limit(np.asarray(targets, dtype=float).reshape(-1, N_JOINTS))
        rows = limited.tolist()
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
        self._targets.append(limited[:done])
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
        )

    def _drive(self, rows: list[list[float]], buf: dict[str, list]) -> None:
        """The hot loop: command, step, sense. ``rows`` are already rate-limited targets."""
        c, robot, plane = self.client, self.robot, self.plane
        joints, forces, kp, kd = self._joints, self._forces, self._kp, self._kd
        substeps = self.config.substeps
        control = pybullet.setJointMotorControlArray
        step = pybullet.stepSimulation
        states = pybullet.getJointStates
        base = pybullet.getBasePositionAndOrientation
        contacts = pybullet.getContactPoints
        mode = pybullet.POSITION_CONTROL
        cf = list(CF_JOINTS)
        # link index -> foot slot; the body (-1) and every other link count as body contact
        foot_of = {link: leg for leg, link in enumerate(TIBIA_LINKS)}
        pos_l, orn_l, tau_l, q_l = buf["pos"], buf["orn"], buf["tau"], buf["q"]
        con_l, body_l = buf["contact"], buf["body"]
        full = self._full
        pace = self.gui
        if pace:
            import time

            wall0, dt = time.perf_counter(), self.config.control_dt
        for k, row in enumerate(rows):
            control(
                robot,
                joints,
                mode,
                targetPositions=row,
                forces=forces,
                positionGains=kp,
                velocityGains=kd,
                physicsClientId=c,
            )
            for _ in range(substeps):
                step(physicsClientId=c)
            if full:
                js = states(robot, joints, physicsClientId=c)
                feet = [False] * N_LEGS
                body = False
                for pt in contacts(robot, plane, physicsClientId=c):
                    leg = foot_of.get(pt[3])
                    if leg is None:
                        body = True
                    else:
                        feet[leg] = True
                tau_l.append([js[j][3] for j in cf])
                q_l.append([s[0] for s in js])
                con_l.append(feet)
                body_l.append(body)
            else:
                tau_l.append([s[3] for s in states(robot, cf, physicsClientId=c)])
            p, o = base(robot, physicsClientId=c)
            pos_l.append(p)
            orn_l.append(o)
            if pace:  # real time for a watching person; never in headless runs
                lag = wall0 + (k + 1) * dt - time.perf_counter()
                if lag > 0:
                    time.sleep(lag)

    def _check(self, first: int) -> tuple[str, int | None]:
        """Detect blow-up (non-finite or absurd speed) and tip-over from iteration ``first`` on."""
        # positions/orientations hold one more row than iterations (the pre-start state)
        pos = np.asarray(self._buf["pos"][first:], dtype=float)
        orn = np.asarray(self._buf["orn"][first + 1 :], dtype=float)
        if len(orn) == 0:
            return "ok", None
        bad = ~np.isfinite(pos[1:]).all(axis=1) | ~np.isfinite(orn).all(axis=1)
        speed = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        bad |= ~(speed <= self.config.blow_up_speed * self.config.control_dt)
        if bad.any():
            return "blew_up", first + int(np.argmax(bad))
        up_z = 1.0 - 2.0 * (orn[:, 0] ** 2 + orn[:, 1] ** 2)
        tipped = up_z < self.config.tip_over_cos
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
