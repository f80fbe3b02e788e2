"""MuJoCo engine of the hexapod: the ``Engine`` interface, the same measurements as PyBullet's.

One compiled model and one ``MjData`` per process (``episode.simulation`` caches the object);
``reset`` clears the data (``mj_resetData``), so every episode starts from the same state and
the same inputs give identical recordings. The model is the MJCF that ``hexagait.sim.mjcf``
generates from the same ``Morphology`` and ``SimConfig`` as PyBullet's URDF.

The servo is MuJoCo's own (``mjcf.native_servo``: the position loop and its dead band as two
``general`` actuators whose control is the target angle, the back-EMF as joint damping), so the
loop only writes the targets into ``ctrl`` once per control iteration and steps; the recorded
CF torque and the contacts are read from the model's sensors, once per iteration in plain
floats (``RowSensing``, ``row_contacts``: ``mjcf.cf_torque`` and ``mjcf.contacts`` of one row,
bit for bit), with no Python per physics step beyond one array add. Recording, the
tip-over and blow-up checks and ``cf_torque_tail`` are the engine base's
(``hexagait.sim.engine``), fed with the same raw readings as PyBullet's; MuJoCo's quaternions are
w-first and are stored as PyBullet's (x, y, z, w).

The engine is ``batched``: ``play_batch`` runs open-loop episodes together through
``mujoco.rollout`` (``hexagait.sim.mujoco_batch``), recorded as this loop records them.

MuJoCo is an optional extra (``pip install 'hexagait[mujoco]'``) imported only here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from hexagait.model.damage import Damage
from hexagait.sim.engine import Engine
from hexagait.sim.engines import ENGINES
from hexagait.sim.mjcf import (
    ALL_CONTACTS,
    CF_BAND,
    CF_LOOP,
    CF_SPEED,
    FOOT_CONTACTS,
    N_SERVO_JOINTS,
    QPOS_JOINTS,
    NativeServo,
    apply_native_servo,
    native_servo,
    servo_model,
    start_world,
    to_mjcf,
)
from hexagait.sim.recording import Recording

#: qvel layout: the free joint's 6 velocities, then the 18 hinges (qpos: ``mjcf.QPOS_JOINTS``).
_QVEL_JOINTS = 6
#: Per foot in the sensor rows (``mjcf.FOOT_CONTACTS``): contact count, then x, y, z.
_FOOT_FOUND, _FOOT_X, _FOOT_Y = slice(0, None, 4), slice(1, None, 4), slice(2, None, 4)


@dataclass(frozen=True)
class RowSensing:
    """What the per-step loop needs of a ``NativeServo`` to write one iteration's controls
    and read its sensors, in plain Python: built once per servo model, not per ``_drive``
    call (a Gymnasium step is one call, where NumPy's per-call cost on six numbers would be
    most of the sensing's time).

    ``held`` are the controls pinned by a lock (both actuators of a held joint) and
    ``held_at`` their angles, as ``mjcf.control_rows`` pins them; ``cf_damping`` and
    ``cf_enabled`` are ``mjcf.cf_torque``'s."""

    held: np.ndarray
    held_at: np.ndarray
    cf_damping: tuple[float, ...]
    cf_enabled: tuple[bool, ...]

    @classmethod
    def of(cls, servo: NativeServo) -> RowSensing:
        joints = sorted(servo.hold)
        held = np.array([*joints, *(j + N_SERVO_JOINTS for j in joints)], dtype=int)
        held_at = np.array([servo.hold[j] for j in joints] * 2, dtype=float)
        return cls(
            held,
            held_at,
            tuple(servo.cf_damping.tolist()),
            tuple(bool(e) for e in servo.cf_enabled),
        )

    def cf_torque(self, summed: list[float], scale: float) -> list[float]:
        """``mjcf.cf_torque`` of one (summed) sensor row as a list: the same arithmetic in
        the same order, in floats."""
        return [
            ((loop + band) - damping * speed) * scale if on else 0.0
            for loop, band, speed, damping, on in zip(
                summed[CF_LOOP],
                summed[CF_BAND],
                summed[CF_SPEED],
                self.cf_damping,
                self.cf_enabled,
                strict=True,
            )
        ]


def row_contacts(sensed: list[float]) -> tuple[list[bool], list[list[float]], bool]:
    """``mjcf.contacts`` of one sensor row as lists: foot contacts, their ground positions
    ([NaN, NaN] without contact) and body contact."""
    feet = sensed[FOOT_CONTACTS]
    found = feet[_FOOT_FOUND]
    touching = [n > 0 for n in found]
    where = [
        [x, y] if t else [math.nan, math.nan]
        for t, x, y in zip(touching, feet[_FOOT_X], feet[_FOOT_Y], strict=True)
    ]
    return touching, where, sensed[ALL_CONTACTS] > sum(found)


def load_mujoco() -> ModuleType:
    """The ``mujoco`` module, or a one-line ValueError naming the extra to install."""
    try:
        import mujoco
    except ImportError:
        raise ENGINES["mujoco"].missing_library() from None
    return mujoco


def mujoco_version() -> str:
    return str(load_mujoco().__version__)


class MujocoSimulation(Engine):
    """Owns one compiled MuJoCo model and its data; ``reset`` starts a deterministic episode."""

    def _open(self) -> None:
        mj = self._mj = load_mujoco()
        self.model = mj.MjModel.from_xml_string(to_mjcf(self.morphology, self.config))
        self.data = mj.MjData(self.model)
        self._set_native(servo_model(self.model, self.servos, self.damage))
        n = N_SERVO_JOINTS
        # the loop's views of the data's buffers (MjData keeps them for its lifetime)
        self._loop_ctrl, self._band_ctrl = self.data.ctrl[:n], self.data.ctrl[n:]
        self._summed = np.empty(self.model.nsensordata)

    def _set_native(self, native: NativeServo) -> None:
        self.native = native
        self._row = RowSensing.of(native)

    # The model and data are freed with the object: nothing to close.

    def _new_world(self, start: np.ndarray) -> None:
        start_world(self._mj, self.model, self.data, start)

    def _pose(self) -> tuple[list[float], list[float]]:
        return self.data.qpos[0:3].tolist(), self._orientation()

    def _apply_damage(self, previous: Damage, damage: Damage) -> None:
        """The model's actuator and damping parameters from the damaged servos
        (``mjcf.native_servo``). A locked joint is held by a stiff actuator (mjcf.LOCK_STIFFNESS,
        LOCK_DAMPING, at most LOCK_TORQUE) instead of PyBullet's constraint motor; a 1 N m load
        moves it by 0.005 rad. Everything is recomputed from ``damage`` alone."""
        self._set_native(servo_model(self.model, self.servos, damage))

    def _orientation(self) -> list[float]:
        w, x, y, z = self.data.qpos[3:7]  # MuJoCo is w-first; the recording is (x, y, z, w)
        return [float(x), float(y), float(z), float(w)]

    def bare_steps(self, n: int) -> None:
        # unpowered, as PyBullet's bare steps (its torques last one step): both collapse alike
        from hexagait.model.actuator import servo_arrays

        m, d, substeps, step = self.model, self.data, self.config.engine_substeps, self._mj.mj_step
        joints = np.ones(len(d.qpos) - QPOS_JOINTS)
        unpowered = servo_arrays(joints, joints, joints, 0 * joints, enabled=joints == 0)
        apply_native_servo(m, native_servo(unpowered))
        for _ in range(n):
            step(m, d, substeps)
        apply_native_servo(m, self.native)  # the servos back

    def play_batch(
        self,
        targets: Sequence[np.ndarray],
        full: bool = False,
        damage: Damage | None = None,
        threads: int = 1,
    ) -> list[Recording]:
        """Open-loop episodes of this engine's robot with ``damage`` from the start, through
        ``mujoco.rollout`` on ``threads`` threads (``hexagait.sim.mujoco_batch``)."""
        from hexagait.sim.mujoco_batch import Episode, play_batch

        episodes = [Episode(np.asarray(t, dtype=float), self.morphology, damage) for t in targets]
        return play_batch(self.config, episodes, threads, full)

    def _drive(self, rows: np.ndarray, buf: dict[str, list]) -> None:
        """The hot loop: per control iteration one ctrl write and the physics steps (the
        servos are the model's actuators), then sense. ``rows`` are the servos' targets,
        shape (k, 18)."""
        m, d = self.model, self.data
        step = self._mj.mj_step
        steps = self.config.steps_per_iteration
        substeps = self.config.engine_substeps
        row = self._row
        held, held_at = row.held, row.held_at
        inv_steps = 1.0 / steps
        qpos, ctrl, sensed, summed = d.qpos, d.ctrl, d.sensordata, self._summed
        loop_ctrl, band_ctrl = self._loop_ctrl, self._band_ctrl
        angle = qpos[QPOS_JOINTS:]  # views: always the current state
        pos_l, orn_l, tau_l, q_l = buf["pos"], buf["orn"], buf["tau"], buf["q"]
        con_l, body_l, foot_l = buf["contact"], buf["body"], buf["foot_xy"]
        full = self._full
        for target in rows:
            # mjcf.control_rows of the row: the targets twice, held joints pinned
            loop_ctrl[:] = target
            band_ctrl[:] = target
            if len(held):
                ctrl[held] = held_at
            if steps == 1:
                step(m, d, substeps)
                values = sensed.tolist()
                tau_l.append(row.cf_torque(values, inv_steps))
            else:
                summed.fill(0.0)
                for _ in range(steps):
                    step(m, d, substeps)
                    summed += sensed
                values = sensed.tolist()
                tau_l.append(row.cf_torque(summed.tolist(), inv_steps))
            if full:
                feet, foot_xy, body = row_contacts(values)
                q_l.append(angle.tolist())
                con_l.append(feet)
                body_l.append(body)
                foot_l.append(foot_xy)
            pos_l.append(qpos[0:3].tolist())
            w, x, y, z = qpos[3:7].tolist()
            orn_l.append((x, y, z, w))
