"""The engine base: the episode bookkeeping every physics engine shares.

As Gymnasium's ``MujocoEnv``: one base owns the episode (the buffers, ``reset`` -> settle ->
a new recording, ``advance`` with the failure checks, ``cf_torque_tail``, ``recording``, the
common part of ``set_damage``, closing), and an engine implements a few hooks:

* ``_open()``: connect to the engine or compile its model, once per object;
* ``_new_world(start)``: a fresh world with the robot in the ``start`` pose, at rest;
* ``_apply_damage(previous, damage)``: the engine's part of a joint damage (holding locked
  joints, releasing those no longer locked);
* ``_pose()``: the body position and (x, y, z, w) orientation now;
* ``_drive(rows, buf)``: the hot loop, servo torques per physics step and sensing per control
  iteration, appended to ``buf``;
* ``bare_steps(n)``: ``n`` unpowered physics steps and nothing else (``throughput`` times them);
* optionally ``_close()``, and ``play_batch`` where the engine is ``batched``.

What an engine can do is data in its registry entry (``hexagait.sim.engines``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from hexagait.model import (
    ITERATIONS_PER_MC,
    N_LEGS,
    Damage,
    Morphology,
    ServoArrays,
    uniform_servos,
)
from hexagait.sim.config import SimConfig
from hexagait.sim.engines import ENGINES, EngineCapabilities, EngineEntry
from hexagait.sim.recording import Recording, check_failure

N_JOINTS = 3 * N_LEGS
CF_JOINTS = tuple(3 * leg + 1 for leg in range(N_LEGS))
#: Torque limit of the hold that keeps a locked joint at its angle (a seized gearbox).
LOCK_TORQUE = 50.0
#: A batch of episodes: each one's joint targets, shape (k, 18) (``Engine.play_batch``).
Targets = Sequence[np.ndarray]


def empty_buffers() -> dict[str, list]:
    """The raw readings ``_drive`` appends to, one list per kind."""
    return {"pos": [], "orn": [], "tau": [], "q": [], "contact": [], "body": [], "foot_xy": []}


class Readings(NamedTuple):
    """What the engine sensed over the last control iteration played, as it recorded it
    (plain sequences of floats; ``joint_angles`` and ``contacts`` are None in lean sensing).
    Right after ``reset`` it is the settle's last iteration: the state the episode starts in.
    """

    position_before: Sequence[float]
    position: Sequence[float]
    orientation_before: Sequence[float]  # (x, y, z, w)
    orientation: Sequence[float]
    cf_torque: Sequence[float]  # mean over the iteration's physics steps, N m
    joint_angles: Sequence[float] | None
    joint_angles_before: Sequence[float] | None
    contacts: Sequence[bool] | None


class Engine(ABC):
    """One physics engine's world in this process; ``reset`` starts a deterministic episode.

    Build it through ``hexagait.sim.episode.simulation(setup)``, which keeps one per process.
    ``gui=True`` shows the world in a window, paced to real time (engines whose capabilities
    have ``gui``); the physics is the same.
    """

    def __init__(
        self,
        config: SimConfig | None = None,
        morphology: Morphology | None = None,
        gui: bool = False,
    ) -> None:
        self.config = config or SimConfig()
        self.morphology = morphology or Morphology()
        self.gui = gui
        entry = self.entry
        if entry.load() is not type(self):
            raise ValueError(
                f"{type(self).__name__} is not the {entry.title} engine; use "
                "episode.simulation(setup), which picks the engine's class"
            )
        if gui and not entry.capabilities.gui:
            windowed = " or ".join(n for n, e in ENGINES.items() if e.capabilities.gui)
            raise ValueError(
                f"gui: needs `engine` {windowed}: the {entry.title} engine runs headless"
            )
        self.damage = Damage()
        self.servos: ServoArrays = uniform_servos(self.morphology.servo)
        self._full = False
        self._buf = empty_buffers()
        self._settled = empty_buffers()
        self._targets: list[np.ndarray] = []
        self.status = "ok"
        self.failed_at: int | None = None
        self._open()

    @property
    def entry(self) -> EngineEntry:
        """This engine's registry entry (the one named by ``config.engine``)."""
        return ENGINES[self.config.engine]

    @property
    def capabilities(self) -> EngineCapabilities:
        return self.entry.capabilities

    def close(self) -> None:
        """Free the engine's resources; the object is unusable afterwards."""
        self._close()

    def __enter__(self) -> Engine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- episodes ----------------------------------------------------------------------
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
        start = np.asarray(start_targets, dtype=float)
        self._new_world(start)
        self.damage = Damage()  # a new world holds no lock yet
        self.set_damage(damage or Damage())
        self._settle(start, full)

    def _settle(self, start: np.ndarray, full: bool) -> None:
        """Stand in the ``start`` pose, then start a new recording. The settle's readings
        are kept for ``last_readings`` (its last two iterations sensed fully when ``full``;
        sensing moves nothing, so the physics is the same), the rest thrown away."""
        n = self.config.settle_iterations
        settle = empty_buffers()
        pos, orn = self._pose()
        settle["pos"].append(pos)
        settle["orn"].append(orn)
        settle["q"].append(start.tolist())  # the world was built with the joints there
        sensed = min(n, 2) if full else 0
        self._full = False
        if n > sensed:
            self._drive(np.broadcast_to(start, (n - sensed, N_JOINTS)), settle)
        self._full = full
        if sensed:
            self._drive(np.broadcast_to(start, (sensed, N_JOINTS)), settle)
        self._settled = settle
        pos, orn = self._pose()
        self._buf = empty_buffers()
        self._buf["pos"].append(pos)
        self._buf["orn"].append(orn)
        self._targets = []
        self.status = "ok"
        self.failed_at = None

    def set_damage(self, damage: Damage) -> None:
        """Weaken, slow, free or lock joints from now on (``hexagait.model.damage``).

        The servos lose power, torque or speed here; the engine holds a locked joint at its
        angle (``_apply_damage``: a seized gearbox does not yield to the servo's compliance).
        """
        previous = self.damage
        self.damage = damage
        self.servos = uniform_servos(self.morphology.servo, damage)
        self._apply_damage(previous, damage)

    @property
    def n(self) -> int:
        """Control iterations recorded since the last ``reset``."""
        return len(self._buf["tau"])

    def advance(self, targets: np.ndarray, check_every: int = ITERATIONS_PER_MC) -> str:
        """Play joint targets, shape (k, 18), and record; returns the status afterwards.

        Stops early when the robot tips over or the integration blows up. Checks run on every
        call and every ``check_every`` iterations within it: cheap, and early enough.
        """
        if self.status != "ok":
            return self.status
        rows = np.asarray(targets, dtype=float).reshape(-1, N_JOINTS)
        buf, total, done = self._buf, len(rows), 0
        while done < total:
            # one chunk (a Gymnasium step is a chunk of one row) is played unsliced
            chunk = rows if total <= check_every else rows[done : done + check_every]
            first = len(buf["tau"])
            self._drive(chunk, buf)
            status, at = check_failure(buf["pos"], buf["orn"], first, self.config)
            done += len(chunk)
            if status != "ok":
                self.status, self.failed_at = status, at
                break
        self._targets.append(rows if done == total else rows[:done])
        return self.status

    def cf_torque_tail(self, m: int = 1) -> np.ndarray:
        """The last ``m`` CF torque readings, shape (m, 6) (zeros before the first one)."""
        tail = self._buf["tau"][-m:]
        out = np.zeros((m, N_LEGS))
        if tail:
            out[m - len(tail) :] = tail
        return out

    def last_readings(self) -> Readings:
        """The readings of the last control iteration played (after ``reset``: the settle's
        last), read in place: cheap enough for once per iteration, where ``recording``
        would copy the whole episode."""
        b, settled = self._buf, self._settled
        if not b["tau"]:  # nothing played since reset: the settle's last iteration
            b = settled
            if not b["tau"]:
                raise RuntimeError("no readings yet: reset() the engine first")
        angles = before = contacts = None
        if self._full:
            q = b["q"]
            angles, contacts = q[-1], b["contact"][-1]
            before = q[-2] if len(q) > 1 else settled["q"][-1]
        pos, orn = b["pos"], b["orn"]
        return Readings(pos[-2], pos[-1], orn[-2], orn[-1], b["tau"][-1], angles, before, contacts)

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

    def play_batch(
        self, targets: Targets, full: bool = False, damage: Damage | None = None, threads: int = 1
    ) -> list[Recording]:
        """Several episodes, each from a fresh world with its targets (shape (k, 18)) and
        ``damage`` from the start, in one call on ``threads`` threads, recorded as ``reset`` +
        ``advance`` record them; only engines whose capabilities are ``batched`` have it."""
        raise NotImplementedError(
            f"the {self.entry.title} engine plays one episode at a time (not batched)"
        )

    def contact_count(self) -> int:
        """The robot's contact points with the ground now, as the engine's constraint solver
        gets them (PyBullet: the points of the robot's persistent contact manifolds, up to
        four per pair, those within the contact-breaking threshold included; MuJoCo:
        ``MjData.ncon``). ``throughput`` averages it over a walk (docs/terrain.md, Cost)."""
        raise NotImplementedError(f"the {self.entry.title} engine does not count its contacts")

    # -- the hooks ---------------------------------------------------------------------
    @abstractmethod
    def _open(self) -> None:
        """Connect to the engine or compile its model for ``config`` and ``morphology``."""

    @abstractmethod
    def _new_world(self, start: np.ndarray) -> None:
        """A fresh world: the robot in the ``start`` joint pose at the spawn height, at rest."""

    @abstractmethod
    def _apply_damage(self, previous: Damage, damage: Damage) -> None:
        """The engine's part of ``set_damage``: hold ``damage``'s locked joints at their
        angles (at most LOCK_TORQUE), release those ``previous`` locked and it does not."""

    @abstractmethod
    def _pose(self) -> tuple[Any, Any]:
        """Body position and (x, y, z, w) orientation now."""

    @abstractmethod
    def _drive(self, rows: np.ndarray, buf: dict[str, list]) -> None:
        """The hot loop: per physics step the servo torques from the joint state, applied,
        one step; per control iteration the readings appended to ``buf`` (always the CF
        torques averaged over the steps, "pos" and "orn"; with ``self._full`` also "q",
        "contact", "body" and "foot_xy"). ``rows`` are the servos' targets, shape (k, 18)."""

    @abstractmethod
    def bare_steps(self, n: int) -> None:
        """``n`` physics steps of the current world, unpowered and unrecorded: the engine's
        own cost, which ``throughput`` compares the scoring loop with."""

    def _close(self) -> None:  # noqa: B027 (an optional hook: most engines hold nothing)
        """Release what the engine holds (a connection, a window); nothing by default."""
