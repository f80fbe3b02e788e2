"""``hexagait/Hexapod-v0``: joint-level control of the (damaged) hexapod, one control
iteration per step.

* **Action**: the 18 joint targets of the iteration (URDF joint order 3*leg + k: BC, CF, FT),
  a Box within the joint mapping's ranges (``JointMapping.joint_ranges``). With
  ``residual=True`` the action is added to the CPG's targets (the fixed ``rhythm``'s
  ``Trajectory``, the tripod by default) and the sum clipped into the ranges. A lost leg is
  held in the amputated pose whatever the action says.
* **Observation** (55 numbers, ``OBSERVATION_PARTS``): joint angles, joint speeds (the angles'
  change over the iteration), the body's (x, y, z, w) quaternion and height, its linear and
  angular velocity (world frame, from the pose's change over the iteration), foot contacts
  and the CPG phase of the next iteration as (sin, cos).
* **Reward**: per iteration, the thesis's weighted reward terms summed (eq. 33,
  ``hexagait.sim.reward``); ``info`` names the five weighted terms (``reward_forward``, ...)
  as ``ant_v5`` does. At the episode's end ``info["r_gp"]`` is ``hexagait.sim.episode.score``'s
  r_GP of the episode's final five MCs (NaN when the episode failed or is shorter).
* **End**: terminated when the engine reports a failure (tipped over, blew up); truncated
  after ``max_cycles`` MCs (222 steps each).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import gymnasium
import numpy as np

from hexagait.gym.base import HexapodBase, count
from hexagait.model import (
    DT,
    ITERATIONS_PER_MC,
    N_LEGS,
    REFERENCE_GAITS,
    GaitRhythm,
    Trajectory,
    damage_vector,
    fixed_rhythm,
)
from hexagait.sim import SCORE_CYCLES, TERM_NAMES, Readings, score, step_terms

N_JOINTS = 3 * N_LEGS
#: The observation's parts in order, with their sizes.
OBSERVATION_PARTS = (
    ("joint_angles", N_JOINTS),
    ("joint_speeds", N_JOINTS),
    ("quaternion", 4),
    ("height", 1),
    ("linear_velocity", 3),
    ("angular_velocity", 3),
    ("contacts", N_LEGS),
    ("cpg_phase", 2),
)
OBSERVATION_SIZE = sum(n for _, n in OBSERVATION_PARTS)
#: ``info`` keys of the weighted reward terms, in the order of ``TERM_NAMES``.
INFO_TERMS = tuple(f"reward_{name}" for name in TERM_NAMES)
#: (sin, cos) of the CPG phase of each iteration of an MC.
_PHASE = [(math.sin(k * DT), math.cos(k * DT)) for k in range(ITERATIONS_PER_MC)]


def angular_velocity(q0: Any, q1: Any, dt: float) -> tuple[float, float, float]:
    """World-frame angular velocity turning (x, y, z, w) quaternion ``q0`` into ``q1`` in
    ``dt``: twice the vector part of q1 q0^-1 over dt (small-angle), sign fixed by its w."""
    x0, y0, z0, w0 = q0
    x1, y1, z1, w1 = q1
    # q1 * conj(q0)
    w = w1 * w0 + x1 * x0 + y1 * y0 + z1 * z0
    x = -w1 * x0 + x1 * w0 - y1 * z0 + z1 * y0
    y = -w1 * y0 + y1 * w0 - z1 * x0 + x1 * z0
    z = -w1 * z0 + z1 * w0 - x1 * y0 + y1 * x0
    s = (2.0 if w >= 0.0 else -2.0) / dt
    return s * x, s * y, s * z


class HexapodEnv(HexapodBase):
    """Joint-level control, one control iteration (Δt = 2π/222 of CPG time) per step.

    ``rhythm`` is the CPG's gait (a ``GaitRhythm`` or 'tripod', 'ripple', 'wave'): its
    targets are what ``residual=True`` adds to, and its phase is observed. ``damage`` /
    ``damage_at`` (control iterations) as in ``HexapodBase``; joint damage and lost legs
    strike before iteration ``damage_at`` (``hexagait.sim.episode.play``'s rule), a shortened
    leg from the start. ``start_noise`` (radians) perturbs the start pose uniformly, drawn
    from ``self.np_random`` (so ``reset(seed=s)`` repeats it); 0 starts as ``score`` does.
    """

    def __init__(
        self,
        engine: str | None = None,
        max_cycles: int = SCORE_CYCLES,
        residual: bool = False,
        rhythm: GaitRhythm | str = "tripod",
        start_noise: float = 0.0,
        **world: Any,
    ) -> None:
        super().__init__(engine, **world)
        count(max_cycles, "max_cycles")
        if not (math.isfinite(start_noise) and start_noise >= 0):
            raise ValueError(f"start_noise must be a non-negative number, got {start_noise!r}")
        if isinstance(rhythm, str):
            if rhythm not in REFERENCE_GAITS:
                raise ValueError(
                    f"rhythm must be a GaitRhythm or one of {', '.join(REFERENCE_GAITS)}, "
                    f"got {rhythm!r}"
                )
            rhythm = REFERENCE_GAITS[rhythm]
        self.rhythm = rhythm
        self.max_cycles = max_cycles
        self.residual = bool(residual)
        self.start_noise = float(start_noise)
        self.iterations = max_cycles * ITERATIONS_PER_MC
        low, high = self.setup.mapping.joint_ranges()
        self.low, self.high = low, high
        if self.residual:
            half = 0.5 * (high - low)
            self.action_space = gymnasium.spaces.Box(-half, half, dtype=np.float64)
        else:
            self.action_space = gymnasium.spaces.Box(low, high, dtype=np.float64)
        self.observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (OBSERVATION_SIZE,), dtype=np.float64
        )
        mapping = self.setup.mapping
        self._pose = mapping.joint_targets(
            np.zeros(N_LEGS), np.zeros(N_LEGS), np.ones(N_LEGS, bool)
        )  # the amputated pose of every joint
        self._sim: Any = None
        self._k = 0
        self._obs = np.zeros(OBSERVATION_SIZE)
        self._angles, self._speeds = self._obs[:N_JOINTS], self._obs[N_JOINTS : 2 * N_JOINTS]

    # -- episode ---------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        ep = self.episode_damage(options)
        setup = self.world(ep.damage, self.episode_ground(options))
        n, at = self.iterations, ep.at
        lost = damage_vector(ep.lost)
        amputated = np.zeros((n, N_LEGS), bool)
        amputated[min(at, n) :] = lost
        cpg = fixed_rhythm(self.rhythm, n, amputated, setup.mapping)
        start = cpg.targets[0].copy()
        if self.start_noise > 0:
            noise = self.np_random.uniform(-self.start_noise, self.start_noise, N_JOINTS)
            start = np.clip(start + noise, self.low, self.high)
            start = np.where(np.repeat(amputated[0], 3), cpg.targets[0], start)
        sim = self.claim(setup)
        if at <= 0:
            sim.reset(start, True, ep.damage)
        else:
            sim.reset(start, True)
        self._sim, self._episode_setup, self._damage, self._at = sim, setup, ep.damage, at
        self._cpg = cpg
        self._cpg_targets = cpg.targets
        self._lost_joints = np.repeat(lost, 3)
        self._any_lost = bool(lost.any())
        self._functional = ((~lost).tolist(), [True] * N_LEGS)  # after, before the damage
        self._weights = tuple(self.setup.weights.weights.tolist())
        self._dt = setup.sim.control_dt
        self._k = 0
        # every commanded row, written in place by step (no allocation per step)
        self._commanded = np.empty((n, N_JOINTS))
        # the settle's last iteration: the true state the episode starts in
        r = sim.last_readings()
        self._origin = r.position
        v = _difference(r.position_before, r.position)
        self._v_before: tuple[float, float, float] | None = None
        obs = self._observe(r, v, 0)
        return obs, {"x_position": r.position[0], "y_position": r.position[1], "iteration": 0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        sim, k = self._sim, self._k
        if sim is None or k >= self.iterations or sim.status != "ok":
            raise RuntimeError("the episode is over (or never started): call reset()")
        if not self.holds(sim):
            raise RuntimeError(
                "another environment in this process reset the shared engine instance; "
                "run several environments in their own processes (AsyncVectorEnv)"
            )
        target = self._commanded[k]
        # clipped into the ranges in place (np.clip costs three times as much)
        if self.residual:
            np.add(action, self._cpg_targets[k], out=target)
            np.maximum(target, self.low, out=target)
        else:
            np.maximum(action, self.low, out=target)
        np.minimum(target, self.high, out=target)
        after = k >= self._at
        if after and self._any_lost:
            np.copyto(target, self._pose, where=self._lost_joints)
        if k == self._at and k > 0:
            sim.set_damage(self._damage)
        status = sim.advance(target)
        self._k = k = k + 1
        r = sim.last_readings()
        p1 = r.position
        forward, acceleration, effort, turn, unwanted = step_terms(
            r.position_before,
            p1,
            r.orientation_before,
            r.orientation,
            r.cf_torque,
            self._functional[0 if after else 1],
            self._v_before,
        )
        w0, w1, w2, w3, w4 = self._weights
        forward, acceleration, effort = forward * w0, acceleration * w1, effort * w2
        turn, unwanted = turn * w3, unwanted * w4
        reward = forward + acceleration + effort + turn + unwanted
        v = _difference(r.position_before, p1)
        self._v_before = v
        obs = self._observe(r, v, k)
        terminated = status != "ok"
        truncated = not terminated and k >= self.iterations
        origin = self._origin
        info: dict[str, Any] = {
            "reward_forward": forward,
            "reward_acceleration": acceleration,
            "reward_effort": effort,
            "reward_heading": turn,
            "reward_unwanted": unwanted,
            "x_position": p1[0],
            "y_position": p1[1],
            "distance_from_origin": math.hypot(p1[0] - origin[0], p1[1] - origin[1]),
            "iteration": k,
            "status": status,
        }
        if terminated or truncated:
            result = self.result()
            info["r_gp"] = math.nan if result.r_gp is None else result.r_gp
        return obs, reward, terminated, truncated, info

    def _observe(self, r: Readings, v: tuple[float, float, float], k: int) -> np.ndarray:
        """The observation of readings ``r`` (body displacement ``v`` over the iteration)
        before iteration ``k``: assembled in the preallocated buffer, returned as a copy
        (callers keep observations)."""
        angles, before, contacts = r.joint_angles, r.joint_angles_before, r.contacts
        assert angles is not None and before is not None and contacts is not None  # full
        dt = self._dt
        q1 = r.orientation
        obs = self._obs
        # the previous angles go in the speeds' slots; one array operation turns them
        obs[:] = [
            *angles,
            *before,
            *q1,
            r.position[2],
            v[0] / dt,
            v[1] / dt,
            v[2] / dt,
            *angular_velocity(r.orientation_before, q1, dt),
            *contacts,
            *_PHASE[k % ITERATIONS_PER_MC],
        ]
        speeds = self._speeds
        np.subtract(self._angles, speeds, out=speeds)
        speeds *= 1.0 / dt
        return obs.copy()

    def result(self) -> Any:
        """The episode so far scored as every run is (``hexagait.sim.episode.score``): a
        ``RunResult`` whose trajectory is the CPG's with the commanded targets."""
        if self._sim is None:
            raise RuntimeError("no episode yet: call reset()")
        n = self._k
        played: Trajectory = replace(
            _head(self._cpg, n),
            targets=self._commanded[:n].copy(),
        )
        return score(played, self._sim.recording(), self._episode_setup)


def _difference(p0: Any, p1: Any) -> tuple[float, float, float]:
    """``p1 - p0`` of two 3-vectors, in plain floats."""
    return p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]


def _head(tr: Trajectory, n: int) -> Trajectory:
    """The trajectory's first ``n`` iterations."""
    return Trajectory(
        tr.phi_mc[:n],
        tr.phases[:n],
        tr.swing[:n],
        tr.s_sw[:n],
        tr.amputated[:n],
        tr.bc[:n],
        tr.cf[:n],
        tr.targets[:n],
    )
