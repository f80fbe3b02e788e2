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
from collections.abc import Sequence
from typing import Any

import numpy as np

from hexagait.model import N_LEGS, Damage, servo_torque, urdf_path
from hexagait.sim._pybullet import pybullet
from hexagait.sim.engine import CF_JOINTS, LOCK_TORQUE, N_JOINTS, Engine
from hexagait.sim.terrain import ground as terrain_ground
from hexagait.sim.terrain import parse_terrain, spawn

TIBIA_LINKS = tuple(3 * leg + 2 for leg in range(N_LEGS))
#: Link index -> foot slot; the body (-1) and every other link count as body contact. Built
#: once: ``_drive`` runs once per ``advance`` call, and a Gymnasium step is one call.
_FOOT_OF = {link: leg for leg, link in enumerate(TIBIA_LINKS)}
#: The CF joints (``engine.CF_JOINTS``, 3 * leg + 1) as a slice: a view, not a gather.
_CF = slice(1, N_JOINTS, 3)
assert tuple(range(N_JOINTS)[_CF]) == CF_JOINTS
#: Inertia axis of each joint's child link that the joint turns about: BC about z, CF and FT
#: about y (the URDF's inertial frames are aligned with the joint frames).
_JOINT_AXIS = tuple((2, 1, 1)[j % 3] for j in range(N_JOINTS))


def pybullet_version() -> str:
    """PyBullet's API version (a sidecar's ``environment``)."""
    return str(pybullet.getAPIVersion())


class PyBulletSimulation(Engine):
    """Owns one PyBullet client; ``reset`` builds a fresh, deterministic world.

    ``gui=True`` opens PyBullet's window instead of the headless DIRECT client and paces the
    stepping to real time, so that a person can watch; the physics is the same.
    """

    def _open(self) -> None:
        self.client = pybullet.connect(pybullet.GUI if self.gui else pybullet.DIRECT)
        if self.client < 0:
            raise RuntimeError("PyBullet could not open its window (no display?)")
        self._urdf = str(urdf_path(self.morphology))
        self._joints = list(range(N_JOINTS))
        self.robot = -1
        self.plane = -1  # the ground's body (a plane, a heightfield, a staircase's boxes)
        self._touching = -1  # the body the contacts are read with: the plane on flat ground
        self._field_data: tuple[Any, list[float]] | None = None  # a heightfield's list, kept
        # the hot loop's buffers, built once: a Gymnasium step is one ``_drive`` call
        self._angle = np.empty(N_JOINTS)
        self._speed = np.empty(N_JOINTS)
        self._applied = np.empty(N_JOINTS)

    def _close(self) -> None:
        if self.client >= 0 and pybullet.isConnected(self.client):
            pybullet.disconnect(self.client)
        self.client = -1

    # -- world -------------------------------------------------------------------------
    def _new_world(self, start: np.ndarray) -> None:
        c, cfg = self.client, self.config
        flat = parse_terrain(cfg.terrain).flat
        if flat or self.plane < 0:
            pybullet.resetSimulation(physicsClientId=c)
            pybullet.setGravity(0, 0, -cfg.gravity, physicsClientId=c)
            pybullet.setPhysicsEngineParameter(
                fixedTimeStep=cfg.step_dt,
                numSolverIterations=cfg.solver_iterations,
                numSubSteps=cfg.engine_substeps if cfg.engine_substeps > 1 else 0,
                deterministicOverlappingPairs=1,
                physicsClientId=c,
            )
        position: Sequence[float] = (0, 0, cfg.start_height)
        orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0)
        if flat:
            plane_shape = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=c)
            self.plane = self._touching = pybullet.createMultiBody(
                0, plane_shape, physicsClientId=c
            )
        else:
            # a terrain's ground is built once per object (a heightfield takes a second):
            # later episodes replace the robot only, which tests hold to a fresh world
            if self.plane < 0:
                self.plane = self._terrain()
                self._touching = -1  # contacts with any body: the ground may be two
            else:
                pybullet.removeBody(self.robot, physicsClientId=c)
            position, orientation = spawn(
                cfg.terrain, cfg.terrain_seed, cfg.start_height, self.morphology
            )
        pybullet.changeDynamics(
            self.plane,
            -1,
            lateralFriction=cfg.ground_friction,
            restitution=0.0,
            physicsClientId=c,
        )
        self.robot = pybullet.loadURDF(
            self._urdf,
            basePosition=list(position),
            baseOrientation=list(orientation),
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
        for j in self._joints:
            pybullet.resetJointState(self.robot, j, float(start[j]), physicsClientId=c)

    def _terrain(self) -> int:
        """The ground of a terrain other than flat (``sim.terrain``): a tilted plane, the
        boxes of a staircase, or a GEOM_HEIGHTFIELD of the terrain's samples (the last two
        on a horizontal plane, the floor). Bullet's
        heightfield is centred on its grid's middle and on the middle of its height range,
        with numHeightfieldRows samples along x: data index i + nx j for column i (x) and
        row j (y)."""
        c, cfg = self.client, self.config
        ground = terrain_ground(cfg.terrain, cfg.terrain_seed)
        field = ground.field
        if ground.floor is not None:  # the horizontal plane under a heightfield or boxes
            floor = pybullet.createCollisionShape(pybullet.GEOM_PLANE, physicsClientId=c)
            body = pybullet.createMultiBody(
                0, floor, basePosition=[0, 0, ground.floor], physicsClientId=c
            )
            pybullet.changeDynamics(
                body, -1, lateralFriction=cfg.ground_friction, restitution=0.0, physicsClientId=c
            )
        if ground.boxes:  # a staircase: one static body, a box per link (a compound shape
            # holds at most 16), so that the contact query with the ground is one call
            shapes = [
                pybullet.createCollisionShape(
                    pybullet.GEOM_BOX, halfExtents=list(b.half_extents), physicsClientId=c
                )
                for b in ground.boxes
            ]
            n = len(shapes) - 1
            body = pybullet.createMultiBody(
                0,
                shapes[0],
                basePosition=list(ground.boxes[0].centre),
                linkMasses=[0.0] * n,
                linkCollisionShapeIndices=shapes[1:],
                linkVisualShapeIndices=[-1] * n,
                linkPositions=[
                    [a - b for a, b in zip(box.centre, ground.boxes[0].centre, strict=True)]
                    for box in ground.boxes[1:]
                ],
                linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
                linkInertialFramePositions=[[0.0, 0.0, 0.0]] * n,
                linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
                linkParentIndices=[0] * n,
                linkJointTypes=[pybullet.JOINT_FIXED] * n,
                linkJointAxis=[[0.0, 0.0, 1.0]] * n,
                physicsClientId=c,
            )
            for link in range(n):  # the base's friction is set with the plane's
                pybullet.changeDynamics(
                    body, link, lateralFriction=cfg.ground_friction, restitution=0.0,
                    physicsClientId=c,
                )  # fmt: skip
            return body
        if field is None:  # a slope: the plane through the origin with the slope's normal
            shape = pybullet.createCollisionShape(
                pybullet.GEOM_PLANE, planeNormal=list(ground.normal), physicsClientId=c
            )
            return pybullet.createMultiBody(0, shape, physicsClientId=c)
        if self._field_data is None or self._field_data[0] is not field:
            self._field_data = (field, field.heights.ravel().tolist())
        shape = pybullet.createCollisionShape(
            pybullet.GEOM_HEIGHTFIELD,
            meshScale=[field.dx, field.dy, 1.0],
            heightfieldData=self._field_data[1],
            numHeightfieldRows=field.nx,
            numHeightfieldColumns=field.ny,
            physicsClientId=c,
        )
        cx, cy = field.centre
        middle = (field.low + field.high) / 2
        return pybullet.createMultiBody(0, shape, basePosition=[cx, cy, middle], physicsClientId=c)

    def _pose(self) -> tuple[Any, Any]:
        return pybullet.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)

    def contact_count(self) -> int:
        return len(pybullet.getContactPoints(bodyA=self.robot, physicsClientId=self.client))

    def _apply_damage(self, previous: Damage, damage: Damage) -> None:
        """A locked joint is held at its angle by a stiff constraint motor of LOCK_TORQUE
        (Bullet's position motor); a joint no longer locked gets its zero-force motor back."""
        released = sorted(set(previous.locked()) - set(damage.locked()))
        if released:  # joints locked before and not now: no hold any more
            pybullet.setJointMotorControlArray(
                self.robot,
                released,
                pybullet.VELOCITY_CONTROL,
                targetVelocities=[0.0] * len(released),
                forces=[0.0] * len(released),
                physicsClientId=self.client,
            )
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

    # -- stepping ----------------------------------------------------------------------
    def bare_steps(self, n: int) -> None:
        # the torques of TORQUE_CONTROL last one step, so these steps are unpowered
        c, step = self.client, pybullet.stepSimulation
        for _ in range(n):
            step(physicsClientId=c)

    def _drive(self, rows: np.ndarray, buf: dict[str, list]) -> None:
        """The hot loop: per physics step read the joints, apply the servo torques, step;
        per control iteration sense. ``rows`` are the servos' targets, shape (k, 18)."""
        c, robot, plane = self.client, self.robot, self._touching
        joints, servos = self._joints, self.servos
        steps = self.config.steps_per_iteration
        inv_steps = 1.0 / steps
        control = pybullet.setJointMotorControlArray
        step = pybullet.stepSimulation
        states = pybullet.getJointStates
        base = pybullet.getBasePositionAndOrientation
        contacts = pybullet.getContactPoints
        torque_mode = pybullet.TORQUE_CONTROL
        foot_of = _FOOT_OF
        pos_l, orn_l, tau_l, q_l = buf["pos"], buf["orn"], buf["tau"], buf["q"]
        con_l, body_l, foot_l = buf["contact"], buf["body"], buf["foot_xy"]
        full = self._full
        pace = self.gui
        if pace:
            import time

            wall0, dt = time.perf_counter(), self.config.control_dt
        angle, speed, applied = self._angle, self._speed, self._applied
        cf = applied[_CF]  # a view of the summed torques
        for k, target in enumerate(rows):
            applied.fill(0.0)
            for _ in range(steps):
                # a joint state is (angle, speed, reaction forces, torque): zip transposes
                column = zip(*states(robot, joints, physicsClientId=c), strict=True)
                angle[:] = next(column)
                speed[:] = next(column)
                tau = servo_torque(target, angle, speed, servos)
                control(robot, joints, torque_mode, forces=tau.tolist(), physicsClientId=c)
                step(physicsClientId=c)
                applied += tau
            tau_l.append((cf * inv_steps).tolist())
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


#: The name other modules know the PyBullet engine by (``hexagait.sim.Simulation``).
Simulation = PyBulletSimulation
