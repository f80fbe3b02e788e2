"""The competitor's closed-loop episode (``run_miguel``): CPG steps between blocks of
interpolated commands, on the simulation that reads the CF torques.

**Timing of an episode.** The robot is settled in the pose of o(0). Each CPG step reads the
CF torque of the last played iteration (there is none before the first step, which therefore
sees zero load), updates every functional leg, and the next ``steps_per_cpg`` iterations move
the commands linearly from the previous o^ to the new one, reaching it on the block's last
iteration. An amputated leg's controller is removed: its state stays frozen and its log
columns are empty. Each CSV row carries the values of the CPG step its block heads towards.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from hexagait.methods.miguel.dynamics import (
    DEFAULT_CYCLES,
    MiguelParams,
    MiguelState,
    Signals,
    interpolate,
    learner_constants,
    measured_load,
    oscillator_period,
    random_state,
    step,
)
from hexagait.methods.miguel.rhythm import (
    DerivedRhythm,
    debounce,
    oscillator_phase,
    primitive_block,
    primitive_start,
    rhythm_per_mc,
    uniform_phase,
)
from hexagait.model import (
    ITERATIONS_PER_MC,
    N_LEGS,
    NO_DAMAGE,
    Condition,
    P,
    Trajectory,
    damage_vector,
    mc_phases,
)
from hexagait.sim import RunResult, Setup, check_cycles, damaged_setup, score, simulation


# -- an episode ---------------------------------------------------------------------------------
@dataclass
class _Log:
    """Per-CPG-step values, expanded to iterations at the end."""

    rows: list[int] = field(default_factory=list)  # iterations in the block
    o: list[np.ndarray] = field(default_factory=list)
    load: list[np.ndarray] = field(default_factory=list)
    expected: list[np.ndarray] = field(default_factory=list)
    error: list[np.ndarray] = field(default_factory=list)
    slow: list[np.ndarray] = field(default_factory=list)
    fast: list[np.ndarray] = field(default_factory=list)
    alpha: list[np.ndarray] = field(default_factory=list)

    def add(self, k: int, state: MiguelState, sig: Signals) -> None:
        self.rows.append(k)
        self.o.append(state.o)
        self.load.append(sig.load)
        self.expected.append(sig.expected)
        self.error.append(sig.error)
        self.slow.append(state.slow)
        self.fast.append(state.fast)
        self.alpha.append(state.alpha)

    def per_iteration(self, name: str) -> np.ndarray:
        return np.repeat(np.asarray(getattr(self, name)), self.rows, axis=0)


def run_miguel(
    condition: Condition = NO_DAMAGE,
    seed: int = 0,
    cycles: int = DEFAULT_CYCLES,
    setup: Setup | None = None,
    params: MiguelParams | None = None,
) -> tuple[RunResult, dict[str, Any]]:
    """Walk ``cycles`` MCs with the competitor, legs already amputated; score the last five.

    Returns the scored run and its summary: the fields of ``score`` (phases and swing
    are the derived rhythm of the final five MCs), the per-leg final alpha, the per-leg swing
    durations, the stepping period and the forward speed over the scored window. The
    condition's damage acts from the start, as amputation does: the controllers of the legs
    it treats as lost (``Condition.told``: under drop the damaged legs too) are removed, its
    other injuries are for the load feedback to cope with.
    """
    from hexagait.methods.scoring import summary as common_summary

    check_cycles(cycles)
    damage = condition.injury
    setup = damaged_setup(setup or Setup(), damage)
    params = params or MiguelParams()
    legs = condition.told()
    amp = damage_vector(legs)
    functional = ~amp
    n = cycles * ITERATIONS_PER_MC
    k_per = params.steps_per_cpg

    state = random_state(np.random.default_rng(seed), params)
    mapping = setup.mapping
    sim = simulation(setup)
    primitives = params.drive == "primitives"
    if primitives:
        theta = uniform_phase(state.o, params)  # unwrapped over the run
        pstate, command = primitive_start(theta, params)
    else:
        command = state.command
    sim.reset(mapping.joint_targets(command[:, 0], command[:, 1], amp), True, damage)

    commands = np.empty((n, N_LEGS, 2))
    lifting = np.empty((n, N_LEGS), bool)  # the commanded lift
    log = _Log()
    done = 0
    while done < n:
        # the load at the last played iteration (zeros before the first: eq. 29)
        sample = measured_load(sim.cf_torque_tail(1)[0], params)
        state, sig = step(state, sample, functional, params)
        k = min(k_per, n - done)
        if primitives:
            turn = np.mod(uniform_phase(state.o, params) - theta + math.pi, P) - math.pi
            bc, cf, swinging = primitive_block(pstate, theta, theta + turn, k_per, params)
            theta = theta + turn
            block = np.stack([bc, cf], axis=-1)[:k]
            lifting[done : done + k] = swinging[:k]
        else:
            block = interpolate(command, state.command, k_per)[:k]
            command = state.command
            lifting[done : done + k] = block[..., 1] > 0.0  # CF above its midpoint
        commands[done : done + k] = block
        log.add(k, state, sig)
        status = sim.advance(mapping.joint_targets(block[..., 0], block[..., 1], amp))
        done += k
        if status != "ok":
            break
    commands = commands[:done]
    recording = sim.recording()
    assert recording.contacts is not None  # the competitor runs with full sensing

    lifted = debounce(~recording.contacts, params.min_run)
    played = recording.n
    s_sw = np.zeros((done, N_LEGS), bool)
    s_sw[:played] = lifted
    s_sw |= amp
    phase = oscillator_phase(log.per_iteration("o")[:played])
    phases, swing, rhythm = rhythm_per_mc(
        lifted, phase, amp, params.rhythm_cycles, lifting[:played]
    )
    full_phases = np.full((done, N_LEGS), np.nan)
    full_swing = np.full(done, np.nan)
    full_phases[:played], full_swing[:played] = phases, swing
    trajectory = Trajectory(
        phi_mc=mc_phases(done),
        phases=full_phases,
        swing=full_swing,
        s_sw=s_sw,
        amputated=np.broadcast_to(amp, (done, N_LEGS)).copy(),
        bc=commands[..., 0],
        cf=commands[..., 1],
        targets=mapping.joint_targets(commands[..., 0], commands[..., 1], amp),
    )
    result = score(trajectory, recording, setup, _extra_columns(log, commands, amp))
    data = {
        **common_summary(result, legs, cycles, seed, setup.morphology),
        **_method_summary(result, rhythm, state, amp),
        "damage": condition.spec,
    }
    return result, data


def _leg_values(values: np.ndarray, amp: np.ndarray) -> list[float | None]:
    return [None if amp[i] or not math.isfinite(v) else float(v) for i, v in enumerate(values)]


def _method_summary(
    result: RunResult, rhythm: DerivedRhythm, state: MiguelState, amp: np.ndarray
) -> dict[str, Any]:
    return {
        # the derived rhythm of the final window replaces what ``summary`` read from row -1
        "phases": _leg_values(rhythm.phases, amp),
        "swing": None if not math.isfinite(rhythm.swing) else rhythm.swing,
        "swing_durations": _leg_values(rhythm.durations, amp),
        "phase_locking": _leg_values(rhythm.locking, amp),
        "period_iterations": None if not math.isfinite(rhythm.period) else rhythm.period,
        "oscillator_periods": _leg_values(rhythm.periods, amp),
        "phase_reference_leg": rhythm.reference,
        # "command" where the foot made no lift-off in the window and the commanded lift
        # gave the swing start instead
        "phase_source": [
            None
            if amp[i] or not math.isfinite(rhythm.phases[i])
            else "command"
            if rhythm.commanded[i]
            else "feet"
            for i in range(N_LEGS)
        ],
        "alpha": _leg_values(state.alpha, amp),
        # like r_GP, a failed run gets no speed
        "speed_m_per_mc": result.speed,
    }


def _extra_columns(log: _Log, commands: np.ndarray, amp: np.ndarray) -> dict[str, np.ndarray]:
    """Per-iteration method columns; amputated legs' columns are empty (NaN)."""
    o = log.per_iteration("o")
    series = {
        "o1_": o[..., 0],
        "o2_": o[..., 1],
        "bc": commands[..., 0],
        "cf": commands[..., 1],
        "load": log.per_iteration("load"),
        "fwd": log.per_iteration("expected"),
        "err": log.per_iteration("error"),
        "fast": log.per_iteration("fast"),
        "slow": log.per_iteration("slow"),
        "alpha": log.per_iteration("alpha"),
    }
    cols: dict[str, np.ndarray] = {}
    for prefix, values in series.items():
        values = np.where(amp[None, :], np.nan, values)
        for leg in range(N_LEGS):
            cols[f"{prefix}{leg}"] = values[:, leg]
    return cols


def config(params: MiguelParams, amputated: Iterable[int], seed: int, cycles: int) -> dict:
    """The sidecar's configuration block: every constant plus the chosen timing."""
    period = oscillator_period(params)
    return {
        "command": "miguel",
        "amputated": sorted(int(i) for i in amputated),
        "seed": seed,
        "cycles": cycles,
        "params": params.as_dict(),
        "free_period_cpg_steps": period,
        "free_period_iterations": None if period is None else period * params.steps_per_cpg,
        "learner_constants": asdict(learner_constants(params)),
        "timing_choice": (
            "MI and steps_per_cpg are chosen together so that the free oscillator's period is "
            "one MC of 222 iterations: 12.33 CPG steps of 18 iterations per period, where the "
            "original's MI = 0.1 gives about 44.7 steps per period, for which its learner "
            "constants were made; the 'rescaled' learner rescales them to 12.33 steps "
            "(learner_constants), the 'original' learner keeps them as they are"
        ),
    }
