"""Open-loop episodes in batches through ``mujoco.rollout``: the per-step loop without Python.

A fixed trajectory needs no sensing while it runs, so many episodes go to MuJoCo at once: the
controls of every physics step (the settle phase as rows of the start pose, then the
trajectory's targets, each held for its iteration's steps; ``mjcf.control_rows``) and the start
states, rolled out on a persistent pool of threads (``mujoco.rollout.Rollout``), one model per
episode (its damage's servo parameters, its shortened legs). What the per-step loop of
``MujocoSimulation`` records is then taken from the returned arrays with NumPy: the body pose
after every control iteration from the states, the CF torque (mean over the iteration's
steps) from the sensors (``mjcf.cf_torque``), and the failure checks applied afterwards at the
per-step path's check points (``Engine.advance``: every ITERATIONS_PER_MC iterations), so
that status, failure iteration and the truncated length match. The physics is the same calls
in the same order, so the recordings equal the per-step path's (tests/test_mujoco_batch.py
states the bound).

With ``full`` sensing the joint angles come from the states and the foot and body contacts
from the model's contact sensors (``mjcf.contacts``), as in the per-step loop.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexagait.model import ITERATIONS_PER_MC, N_LEGS, Damage, Morphology, uniform_servos
from hexagait.sim.config import SimConfig
from hexagait.sim.engine import N_JOINTS
from hexagait.sim.mjcf import (
    cf_torque,
    compile_model,
    contacts,
    control_rows,
    servo_model,
    start_world,
)
from hexagait.sim.recording import Recording, check_failure

#: Episodes per rollout call at most (the state and sensor arrays of 64 five-MC episodes at
#: 5 ms are about 60 MB).
MAX_ROLLOUT = 64
#: qpos in a mjSTATE_FULLPHYSICS row: after the time; the free joint's 7 numbers come first.
_QPOS = 1


@dataclass(frozen=True)
class Episode:
    """One open-loop episode: its joint targets (n, 18), its robot and its joint damage (from
    the start)."""

    targets: np.ndarray
    morphology: Morphology
    damage: Damage | None = None

    @property
    def n(self) -> int:
        return len(self.targets)


def default_threads() -> int:
    """Every core this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class Batcher:
    """Compiled models (one per robot and damage) and a rollout pool of ``threads`` threads,
    kept for reuse by one process (``batcher``)."""

    def __init__(self, config: SimConfig, threads: int) -> None:
        self.config = config
        self.threads = max(1, int(threads))
        import mujoco  # the engine (``mujoco_world``) has checked that the extra is there
        from mujoco import rollout

        self._mj = mujoco

        # nthread 0: the calling thread runs the rollouts (no pool to feed)
        self._pool = rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)
        self._base: dict[Morphology, Any] = {}
        self._models: dict[tuple[Morphology, Damage], tuple[Any, Any]] = {}
        self._datas: dict[Morphology, list[Any]] = {}

    def close(self) -> None:
        self._pool.close()

    def _model(self, morphology: Morphology, damage: Damage) -> tuple[Any, Any]:
        """The model of this robot with this damage's servos, and its native servo."""
        key = (morphology, damage)
        if key not in self._models:
            if morphology not in self._base:
                self._base[morphology] = compile_model(self._mj, morphology, self.config)
                self._datas[morphology] = [
                    self._mj.MjData(self._base[morphology]) for _ in range(self.threads)
                ]
            model = copy.copy(self._base[morphology])
            native = servo_model(model, uniform_servos(morphology.servo, damage), damage)
            self._models[key] = (model, native)
        return self._models[key]

    def _start_state(self, model: Any, data: Any, start: np.ndarray) -> np.ndarray:
        """The state the per-step path starts from: reset, joints at the start targets."""
        mj = self._mj
        start_world(mj, model, data, start)
        spec = mj.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mj.mj_stateSize(model, spec))
        mj.mj_getState(model, data, state, spec)
        return state

    def play(self, episodes: Sequence[Episode], full: bool = False) -> list[Recording]:
        """Roll every episode out (grouped by length) and record it as the per-step path."""
        out: list[Recording | None] = [None] * len(episodes)
        by_length: dict[int, list[int]] = {}
        for i, ep in enumerate(episodes):
            by_length.setdefault(ep.n, []).append(i)
        for n, same in by_length.items():
            for start in range(0, len(same), MAX_ROLLOUT):  # bounded memory per call
                idx = same[start : start + MAX_ROLLOUT]
                group = self._play_group([episodes[i] for i in idx], n, full)
                for i, rec in zip(idx, group, strict=True):
                    out[i] = rec
        return [r for r in out if r is not None]

    def _play_group(self, episodes: Sequence[Episode], n: int, full: bool) -> list[Recording]:
        cfg = self.config
        steps, substeps = cfg.steps_per_iteration, cfg.engine_substeps
        hold = steps * substeps  # physics steps (MuJoCo's) per control iteration
        settle = cfg.settle_iterations
        models, natives, states, controls = [], [], [], []
        for ep in episodes:
            model, native = self._model(ep.morphology, ep.damage or Damage())
            targets = np.asarray(ep.targets, dtype=float).reshape(n, N_JOINTS)
            start = targets[0]
            rows = np.concatenate([np.broadcast_to(start, (settle, N_JOINTS)), targets])
            controls.append(np.repeat(control_rows(rows, native), hold, axis=0))
            states.append(self._start_state(model, self._datas[ep.morphology][0], start))
            models.append(model)
            natives.append(native)
        datas = self._datas[episodes[0].morphology]
        state, sensed = self._pool.rollout(models, datas, np.stack(states), np.stack(controls))
        records = []
        for k, ep in enumerate(episodes):
            # the state after each control iteration (row 0: after the settle phase)
            ends = state[k, (settle - 1) * hold + hold - 1 :: hold]
            qpos = ends[:, _QPOS : _QPOS + 7]
            # the sensors of the last substep of every physics step, summed per iteration
            per_step = sensed[k, settle * hold :].reshape(n, steps, substeps, -1)[:, :, -1]
            tau = cf_torque(per_step.sum(axis=1), natives[k], 1.0 / steps)
            rec = _recording(ep.targets, qpos, tau, cfg)
            if full:
                m = rec.n
                feet, where, body = contacts(per_step[:m, -1])
                rec.contacts, rec.foot_contact_xy, rec.body_contact = feet, where, body
                rec.joint_positions = ends[1 : m + 1, _QPOS + 7 : _QPOS + 7 + N_JOINTS].copy()
            records.append(rec)
        return records


def _recording(
    targets: np.ndarray, qpos: np.ndarray, tau: np.ndarray, config: SimConfig
) -> Recording:
    """The per-step path's lean recording, failure checks included (``Engine.advance``:
    every ITERATIONS_PER_MC iterations; the episode stops after the first failing chunk)."""
    position = qpos[:, 0:3]
    quaternion = qpos[:, [4, 5, 6, 3]]  # MuJoCo is w-first; the recording is (x, y, z, w)
    pos_rows, orn_rows = position.tolist(), quaternion.tolist()
    n, status, failed_at = len(tau), "ok", None
    for first in range(0, n, ITERATIONS_PER_MC):
        last = min(first + ITERATIONS_PER_MC, n)
        status, failed_at = check_failure(pos_rows[: last + 1], orn_rows[: last + 1], first, config)
        if status != "ok":
            n = last
            break
    return Recording(
        position=position[: n + 1],
        quaternion=quaternion[: n + 1],
        cf_torque=tau[:n].reshape(n, N_LEGS),
        contacts=None,
        body_contact=None,
        targets=np.asarray(targets, dtype=float)[:n],
        status=status,
        failed_at=failed_at,
    )


#: This process's batcher (a cache: a new configuration or thread count replaces it).
_BATCHERS: dict[tuple[SimConfig, int], Batcher] = {}


def batcher(config: SimConfig, threads: int) -> Batcher:
    key = (config, threads)
    if key not in _BATCHERS:
        for old in _BATCHERS.values():
            old.close()
        _BATCHERS.clear()
        _BATCHERS[key] = Batcher(config, threads)
    return _BATCHERS[key]


def play_batch(
    config: SimConfig, episodes: Sequence[Episode], threads: int = 1, full: bool = False
) -> list[Recording]:
    """Recordings of open-loop ``episodes`` on ``threads`` threads of this process (lean, or
    ``full``: contacts and joint angles too)."""
    if not episodes:
        return []
    return batcher(config, threads).play(episodes, full)
