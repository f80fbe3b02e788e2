"""MuJoCo engine of the hexapod: the ``Engine`` interface, the same measurements as PyBullet's.

One compiled model and one ``MjData`` per process (``episode.simulation`` caches the object);
``reset`` clears the data (``mj_resetData``), so every episode starts from the same state and
the same inputs give identical recordings. The model is the MJCF that ``hexagait.sim.mjcf``
generates from the same ``Morphology`` and ``SimConfig`` as PyBullet's URDF.

The servo is MuJoCo's own (``mjcf.native_servo``: the position loop and its dead band as two
``general`` actuators whose control is the target angle, the back-EMF as joint damping), so the
loop only writes the targets into ``ctrl`` once per control iteration and steps; the recorded
CF torque and the contacts are read from the model's sensors (``mjcf.cf_torque``,
``mjcf.contacts``), with no Python per physics step beyond one array add. The loop's buffers
are built once per object; an ``advance`` of one row (a Gymnasium step) is read in plain floats
(``mjcf.RowReader``), where the array calls' fixed cost would be most of its time. Recording, the
tip-over and blow-up checks and ``cf_torque_tail`` are the engine base's
(``hexagait.sim.engine``), fed with the same raw readings as PyBullet's; MuJoCo's quaternions are
w-first and are stored as PyBullet's (x, y, z, w).

The engine is ``batched``: ``play_batch`` runs open-loop episodes together through
``mujoco.rollout`` (``hexagait.sim.mujoco_batch``), recorded as this loop records them.

MuJoCo is an optional extra (``pip install 'hexagait[mujoco]'``) imported only here.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from hexagait.model import ITERATIONS_PER_MC, Damage
from hexagait.sim.engine import Engine, Targets
from hexagait.sim.engines import ENGINES
from hexagait.sim.mjcf import (
    QPOS_JOINTS,
    NativeServo,
    RowReader,
    apply_native_servo,
    cf_torque,
    compile_model,
    contacts,
    control_rows,
    native_servo,
    servo_model,
    start_world,
)
from hexagait.sim.recording import Recording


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
        self.model = compile_model(mj, self.morphology, self.config)
        self.data = mj.MjData(self.model)
        self._set_servo(servo_model(self.model, self.servos, self.damage))
        # the hot loop's buffers, built once (``_chunk_buffers``): a Gymnasium step is one
        # ``_drive`` call; sized for the settle and an MC, the usual chunks
        self._chunk_buffers(max(self.config.settle_iterations, ITERATIONS_PER_MC))
        self._steps = self.config.steps_per_iteration  # the config is the object's, fixed
        self._substeps = self.config.engine_substeps
        self._scale = 1.0 / self._steps
        # views of the data's arrays (MuJoCo keeps them where they are for the data's life)
        self._ctrl, self._qpos, self._sensed = self.data.ctrl, self.data.qpos, self.data.sensordata

    # The model and data are freed with the object: nothing to close.

    def _new_world(self, start: np.ndarray) -> None:
        start_world(self._mj, self.model, self.data, start)

    def _pose(self) -> tuple[list[float], list[float]]:
        return self.data.qpos[0:3].tolist(), self._orientation()

    def contact_count(self) -> int:
        return int(self.data.ncon)  # the robot's geoms collide with the ground only

    def _apply_damage(self, previous: Damage, damage: Damage) -> None:
        """The model's actuator and damping parameters from the damaged servos
        (``mjcf.native_servo``). A locked joint is held by a stiff actuator (mjcf.LOCK_STIFFNESS,
        LOCK_DAMPING, at most LOCK_TORQUE) instead of PyBullet's constraint motor; a 1 N m load
        moves it by 0.005 rad. Everything is recomputed from ``damage`` alone."""
        self._set_servo(servo_model(self.model, self.servos, damage))

    def _set_servo(self, native: NativeServo) -> None:
        """The servo state the loop controls and reads through (built once per damage)."""
        self.native = native
        self._reader = RowReader.of(native)

    def _orientation(self) -> list[float]:
        w, x, y, z = self.data.qpos[3:7]  # MuJoCo is w-first; the recording is (x, y, z, w)
        return [float(x), float(y), float(z), float(w)]

    def bare_steps(self, n: int) -> None:
        # unpowered, as PyBullet's bare steps (its torques last one step): both collapse alike
        from hexagait.model import servo_arrays

        m, d, substeps, step = self.model, self.data, self.config.engine_substeps, self._mj.mj_step
        joints = np.ones(len(d.qpos) - QPOS_JOINTS)
        unpowered = servo_arrays(joints, joints, joints, 0 * joints, enabled=joints == 0)
        apply_native_servo(m, native_servo(unpowered))
        for _ in range(n):
            step(m, d, substeps)
        apply_native_servo(m, self.native)  # the servos back

    def play_batch(
        self, targets: Targets, full: bool = False, damage: Damage | None = None, threads: int = 1
    ) -> list[Recording]:
        """Open-loop episodes of this engine's robot with ``damage`` from the start, through
        ``mujoco.rollout`` on ``threads`` threads (``hexagait.sim.mujoco_batch``)."""
        from hexagait.sim.mujoco_batch import Episode, play_batch

        episodes = [Episode(np.asarray(t, dtype=float), self.morphology, damage) for t in targets]
        return play_batch(self.config, episodes, threads, full)

    def _drive(self, rows: np.ndarray, buf: dict[str, list]) -> None:
        """The hot loop: per control iteration one ctrl write and the physics steps (the
        servos are the model's actuators), then the readings. ``rows`` are the servos'
        targets, shape (k, 18). One row (a Gymnasium step, a closed-loop controller's
        iteration) is read in plain floats (``_drive_row``); longer chunks copy the state and
        the sensors per iteration and compute the chunk's readings with array calls
        afterwards, the same arithmetic per row (so the same numbers as row by row)."""
        k = len(rows)
        if k == 1:
            self._drive_row(rows[0], buf)
            return
        m, d = self.model, self.data
        step = self._mj.mj_step
        steps, substeps = self._steps, self._substeps
        native = self.native
        if k > len(self._states):  # the buffers grow to the longest chunk, once
            self._chunk_buffers(k)
        ctrl_rows = control_rows(rows, native, self._ctrl_rows[:k])
        qpos, ctrl, sensed = d.qpos, d.ctrl, d.sensordata
        states = self._states[:k]
        last = self._last[:k]  # the sensors after the iteration's last step
        summed = last
        if steps > 1:
            summed = self._summed[:k]
            summed.fill(0.0)
        for i in range(k):
            ctrl[:] = ctrl_rows[i]
            if steps == 1:
                step(m, d, substeps)
            else:
                for _ in range(steps):
                    step(m, d, substeps)
                    summed[i] += sensed
            last[i] = sensed
            states[i] = qpos
        buf["tau"].extend(cf_torque(summed, native, 1.0 / steps).tolist())
        buf["pos"].extend(states[:, 0:3].tolist())
        buf["orn"].extend(states[:, [4, 5, 6, 3]].tolist())  # w-first to (x, y, z, w)
        if self._full:
            feet, foot_xy, body = contacts(last)
            buf["q"].extend(states[:, QPOS_JOINTS:].tolist())
            buf["contact"].extend(feet.tolist())
            buf["body"].extend(body.tolist())
            buf["foot_xy"].extend(foot_xy.tolist())

    def _drive_row(self, row: np.ndarray, buf: dict[str, list]) -> None:
        """``_drive`` of one row: the controls written into ``MjData.ctrl`` itself, the
        state and the sensors read with one ``tolist`` each, the readings in plain floats
        (``mjcf.RowReader``, held to the array code by tests)."""
        m, d, sensed = self.model, self.data, self._sensed
        step = self._mj.mj_step
        steps, substeps = self._steps, self._substeps
        control_rows(row, self.native, self._ctrl)
        if steps == 1:
            step(m, d, substeps)
            summed = last = sensed.tolist()
        else:
            acc = self._summed[0]
            acc.fill(0.0)
            for _ in range(steps):
                step(m, d, substeps)
                acc += sensed
            summed, last = acc.tolist(), sensed.tolist()
        q = self._qpos.tolist()
        reader = self._reader
        buf["tau"].append(reader.cf_torque(summed, self._scale))
        buf["pos"].append(q[0:3])
        buf["orn"].append([q[4], q[5], q[6], q[3]])  # w-first to (x, y, z, w)
        if self._full:
            feet, foot_xy, body = reader.contacts(last)
            buf["q"].append(q[QPOS_JOINTS:])
            buf["contact"].append(feet)
            buf["body"].append(body)
            buf["foot_xy"].append(foot_xy)

    def _chunk_buffers(self, k: int) -> None:
        """The chunk path's buffers for chunks of up to ``k`` rows (kept: no allocation per
        ``advance`` call once the longest chunk has been seen)."""
        d = self.data
        self._ctrl_rows = np.empty((k, len(d.ctrl)))
        self._states = np.empty((k, len(d.qpos)))
        self._last = np.empty((k, len(d.sensordata)))
        self._summed = np.empty((k, len(d.sensordata)))
