"""What the robot senses in one control iteration, and where each leg is in its own step.

An :class:`Observation` holds only proprioception and what the controller itself commands:
the swing indicators s_sw (the stance the CPG expects), the swing duration in force, the
foot contacts, the CF servo torques, the measured joint angles (when sensed) and the body's
roll and pitch. Never the damage vector: a log's ``amp*`` columns are the oracle the
diagnoser replaces, and nothing here reads them.

A leg's **step phase** is its progress through its own swing or stance, each measured from
the swing indicator's last switch and scaled by the nominal duration of that part (Δφ for
the swing, P − Δφ for the stance), so a template indexed by it holds across rhythms. When the
indicator stays on or off for longer than a whole MC (the controller has lifted a leg it
treats as lost, or a rhythm stalls), the step phase runs on with the MC from the last switch,
as if the leg kept the rhythm it had.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from hexagait.model import DT, ITERATIONS_PER_MC, JOINTS, N_LEGS, P

#: The log columns the diagnoser reads (besides the optional joint angles).
REQUIRED_COLUMNS = (
    ("iteration", "swing", "roll", "pitch")
    + tuple(f"sw{leg}" for leg in range(N_LEGS))
    + tuple(f"contact{leg}" for leg in range(N_LEGS))
    + tuple(f"tau_cf{leg}" for leg in range(N_LEGS))
)
#: The measured joint angles, read when a log has them (full sensing always writes them).
JOINT_COLUMNS = tuple(f"q{leg}_{j}" for leg in range(N_LEGS) for j in JOINTS)
#: Swing duration assumed while none is in force (a log's empty swing cells): the tripod's.
DEFAULT_SWING = math.pi


@dataclass(frozen=True)
class Observation:
    """One control iteration's sensing (arrays of the six legs)."""

    sw: np.ndarray  # (6,) bool, the controller's swing indicators
    swing: float  # swing duration in force (rad of MC phase); NaN: none
    contact: np.ndarray  # (6,) bool, foot on the ground
    tau_cf: np.ndarray  # (6,) CF servo torque, N m
    q: np.ndarray | None  # (6, 3) measured joint angles bc, cf, ft (None: not sensed)
    roll: float
    pitch: float


def missing_columns(columns: Mapping[str, np.ndarray]) -> list[str]:
    """The columns a diagnosis needs that ``columns`` lacks (empty: it can be diagnosed)."""
    return [c for c in REQUIRED_COLUMNS if c not in columns]


def observations(columns: Mapping[str, np.ndarray]) -> list[Observation]:
    """Every row of a run log as an observation (``missing_columns`` must be empty)."""
    missing = missing_columns(columns)
    if missing:
        raise ValueError(f"missing columns {', '.join(missing)}")
    n = len(columns["iteration"])
    sw = np.column_stack([columns[f"sw{leg}"] for leg in range(N_LEGS)]) > 0.5
    contact = np.column_stack([columns[f"contact{leg}"] for leg in range(N_LEGS)]) > 0.5
    tau = np.column_stack([columns[f"tau_cf{leg}"] for leg in range(N_LEGS)]).astype(float)
    q = None
    if all(c in columns for c in JOINT_COLUMNS):
        q = np.column_stack([columns[c] for c in JOINT_COLUMNS]).astype(float)
        q = q.reshape(n, N_LEGS, len(JOINTS))
    swing = np.asarray(columns["swing"], dtype=float)
    roll = np.asarray(columns["roll"], dtype=float)
    pitch = np.asarray(columns["pitch"], dtype=float)
    return [
        Observation(
            sw[k],
            float(swing[k]),
            contact[k],
            tau[k],
            None if q is None else q[k],
            float(roll[k]),
            float(pitch[k]),
        )
        for k in range(n)
    ]


@dataclass(frozen=True)
class PhaseState:
    """Per leg: the swing indicator last seen, the iteration of its last switch, and the
    nominal part durations (iterations) at that switch."""

    k: int  # iterations seen
    sw: np.ndarray  # (6,) bool
    since: np.ndarray  # (6,) iterations since the last switch (or since the start)
    swing_iters: float  # nominal swing duration in iterations

    @classmethod
    def start(cls) -> PhaseState:
        return cls(0, np.zeros(N_LEGS, bool), np.zeros(N_LEGS), DEFAULT_SWING / DT)


def swing_iterations(swing: float, previous: float) -> float:
    """The nominal swing duration (iterations) for a swing duration in force (NaN: keep)."""
    if not math.isfinite(swing) or swing <= 0:
        return previous
    return min(max(swing, P / 12), P - P / 12) / DT


def step_phase(state: PhaseState, obs: Observation) -> tuple[PhaseState, np.ndarray, np.ndarray]:
    """The legs' step phases at this iteration: (state, part, u); part 0 swing, 1 stance, u in
    [0, 1) the fraction of that part elapsed."""
    swing_iters = swing_iterations(obs.swing, state.swing_iters)
    sw = np.asarray(obs.sw, bool)
    switched = sw != state.sw if state.k > 0 else np.ones(N_LEGS, bool)
    since = np.where(switched, 0.0, state.since + 1.0)
    stance_iters = ITERATIONS_PER_MC - swing_iters
    own = np.where(sw, swing_iters, stance_iters)
    # a part that lasts longer than an MC: the rhythm runs on from the last switch
    stuck = since >= ITERATIONS_PER_MC
    cyc = np.mod(since + np.where(sw, 0.0, swing_iters), ITERATIONS_PER_MC)  # 0 = swing start
    in_swing = np.where(stuck, cyc < swing_iters, sw)
    elapsed = np.where(stuck, np.where(in_swing, cyc, cyc - swing_iters), since)
    length = np.where(stuck, np.where(in_swing, swing_iters, stance_iters), own)
    u = np.clip(elapsed / length, 0.0, 1.0 - 1e-9)
    part = np.where(in_swing, 0, 1)
    return PhaseState(state.k + 1, sw, since, swing_iters), part, u
