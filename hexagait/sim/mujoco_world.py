"""MuJoCo engine of the hexapod: the ``Engine`` interface, the same measurements as PyBullet's.

One compiled model and one ``MjData`` per process (``episode.simulation`` caches the object);
``reset`` clears the data (``mj_resetData``), so every episode starts from the same state and
the same inputs give identical recordings. The model is the MJCF that ``hexagait.sim.mjcf``
generates from the same ``Morphology`` and ``SimConfig`` as PyBullet's URDF.

The servo is MuJoCo's own (``mjcf.native_servo``: the position loop and its dead band as two
``general`` actuators whose control is the target angle, the back-EMF as joint damping), so the
loop only writes the targets into ``ctrl`` once per control iteration and steps; the recorded
CF torque and the contacts are read from the model's sensors (``mjcf.cf_torque``,
``mjcf.contacts``), with no Python per physics step beyond one array add. Recording, the
tip-over and blow-up checks and ``cf_torque_tail`` are the engine base's
(``hexagait.sim.engine``), fed with the same raw readings as PyBullet's; MuJoCo's quaternions are
w-first and are stored as PyBullet's (x, y, z, w).

The engine is ``batched``: ``play_batch`` runs open-loop episodes together through
``mujoco.rollout`` (``hexagait.sim.mujoco_batch``), recorded as this loop records them.

MuJoCo is an optional extra (``pip install 'hexagait[mujoco]'``) imported only here.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType

import numpy as np

from hexagait.model.damage import Damage
from hexagait.sim.engine import Engine
from hexagait.sim.engines import ENGINES
from hexagait.sim.mjcf import (
    QPOS_JOINTS,
    apply_native_servo,
    cf_torque,
    contacts,
    control_rows,
    native_servo,
    servo_model,
    start_world,
    to_mjcf,
)
from hexagait.sim.recording import Recording

#: qvel layout: the free joint's 6 velocities, then the 18 hinges (qpos: ``mjcf.QPOS_JOINTS``).
_QVEL_JOINTS = 6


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
        self.native = servo_model(self.model, self.servos, self.damage)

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
        self.native = servo_model(self.model, self.servos, damage)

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
        native = self.native
        ctrl_rows = control_rows(rows, native)
        inv_steps = 1.0 / steps
        qpos, ctrl, sensed = d.qpos, d.ctrl, d.sensordata
        angle = qpos[QPOS_JOINTS:]  # views: always the current state
        pos_l, orn_l, tau_l, q_l = buf["pos"], buf["orn"], buf["tau"], buf["q"]
        con_l, body_l, foot_l = buf["contact"], buf["body"], buf["foot_xy"]
        full = self._full
        for target in ctrl_rows:
            ctrl[:] = target
            if steps == 1:
                step(m, d, substeps)
                summed = sensed.copy()
            else:
                summed = np.zeros(len(sensed))
                for _ in range(steps):
                    step(m, d, substeps)
                    summed += sensed
            tau_l.append(cf_torque(summed, native, inv_steps).tolist())
            if full:
                feet, foot_xy, body = contacts(sensed)
                q_l.append(angle.tolist())
                con_l.append(feet.tolist())
                body_l.append(bool(body))
                foot_l.append(foot_xy.tolist())
            pos_l.append(qpos[0:3].tolist())
            w, x, y, z = qpos[3:7].tolist()
            orn_l.append((x, y, z, w))
