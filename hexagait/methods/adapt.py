"""The coordination-rule method (thesis ch. 4): online rhythm adaptation without sensors.

After an amputation the controller knows only the damage vector. It detects, from its own
RBF neurons, when a leg swings while a conflicting leg swings (contralateral or consecutive
after the CCARs, or leaving fewer than three legs in stance) and shifts that leg's swing start
away from the conflict (eqs. 11-19). Two leaky integrate-and-fire neurons, one fed by
violations and one by the over-safe state, shorten or lengthen the shared swing duration
(eqs. 20-22).

The controller reads no sensor, so the whole adaptation is computed first, in CPG time
(``simulate_rhythm``); the physics then plays the resulting trajectory (``run_adapt``).

Readings of the printed equations (docs/deviations.md, tests/test_adapt.py):

* eq. 21 integrates c_o, not c_v (a typesetting slip);
* the reset depth theta = 100 dt / P = 0.45 never reaches the -0.8 of eq. 22 as printed; the
  swing duration changes while a neuron's potential is below -0.8 * theta, i.e. during the
  refractory dip right after firing ("the rapid drop drives the change");
* "c_v ~ 0" is |c_v| < 0.05;
* swing starts are updated one leg after another within a step, each leg seeing the
  already-updated starts of the legs before it (``update_order``: label order for a left-side
  loss, its mirror image for a right-side loss), which breaks the in-phase tie of new
  contralateral partners deterministically and keeps mirrored losses mirror images.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.methods.scoring import summary
from hexagait.model import (
    DT,
    ITERATIONS_PER_MC,
    LIMP,
    N_LEGS,
    RBF_GAMMA,
    SIDE,
    SWING_MAX,
    SWING_MIN,
    TRIPOD,
    Condition,
    Damage,
    GaitRhythm,
    JointMapping,
    P,
    PrimitiveState,
    Relations,
    Trajectory,
    aligned,
    build,
    damage_vector,
    danger,
    in_violation,
    leg_limps,
    mc_phases,
    ominus,
    over_safe,
    posture_targets,
    rbf_activations,
    relations,
    swing_from_phase,
    update_swing_indicator,
)
from hexagait.sim import RunResult, Setup, damaged_setup, phases_json, play, score, window_start


@dataclass(frozen=True)
class AdaptParams:
    """Hyper-parameters of the dynamic system (thesis values) and of the protocol."""

    delta: float = 10.0  # violation filter rate (eqs. 13-14)
    eps1: float = 0.1  # dead zone of the violation push (eq. 15)
    eps2: float = 0.1  # dead zone of the contralateral antiphase term (eq. 16)
    eta_v: float = 8.0  # violation neuron input weight (eq. 20)
    eta_o: float = 10.0  # over-safe neuron input weight (eq. 21)
    theta: float = 100.0 * DT / P  # reset depth after firing (eqs. 20-21)
    refractory_fraction: float = 0.8  # eq. 22 acts while c < -0.8 * theta
    near_zero: float = 0.05  # "c_v ~ 0"
    psi: float = 8.0  # swing-duration change rate (eq. 22)
    # protocol (thesis 5.5)
    warmup_cycles: int = 2  # tripod MCs before the MC of the amputation
    max_cycles: int = param(50, "Stop adapting after this many MCs even if not settled.", low=1)
    settle_cycles: int = 5  # swing starts unchanged for this many consecutive MCs
    settle_tolerance: float = param(
        1e-3, "Largest change (rad) of any swing start over one MC that counts as unchanged.", low=0
    )

    def __post_init__(self) -> None:
        check_ranges(self)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class AdaptState:
    """Everything the controller carries from one iteration to the next."""

    phases: np.ndarray  # (6,) swing starts phi_i
    swing: float  # swing duration dphi
    s_sw: np.ndarray  # (6,) swing indicators (latch)
    v_s: np.ndarray  # (6,) filtered early-lift violations
    v_e: np.ndarray  # (6,) filtered late-support violations
    c_v: float  # violation LIF neuron potential
    c_o: float  # over-safe LIF neuron potential

    @classmethod
    def walking(cls, rhythm: GaitRhythm, phi_mc: float) -> AdaptState:
        z = np.zeros(N_LEGS)
        s = swing_from_phase(phi_mc, rhythm.array, rhythm.swing)
        return cls(rhythm.array.copy(), rhythm.swing, s, z, z.copy(), 0.0, 0.0)


@dataclass(frozen=True)
class StepInfo:
    """What the controller detected in one iteration (for logs and tests)."""

    a_s: np.ndarray
    a_e: np.ndarray
    violation: np.ndarray  # legs swinging while in danger
    oss: bool
    fired_v: bool
    fired_o: bool


def dead_zone(x: np.ndarray | float, eps: float) -> np.ndarray:
    """g_eps(x) = x [|x| >= eps] (eq. 17)."""
    x = np.asarray(x, dtype=float)
    return np.where(np.abs(x) >= eps, x, 0.0)


@functools.cache
def update_order(amputated: tuple[int, ...]) -> tuple[int, ...]:
    """Order in which the swing starts are updated within one iteration.

    Row by row (front, hind, middle: the label order of the thesis), and within a row the leg
    on the damaged side first: the side of the lowest-labelled amputated leg. For a left-side
    loss this is the label order 0..5; for the mirror-image loss it is the mirror-image order,
    so mirrored amputations adapt as mirror images.
    """
    side = SIDE[min(amputated)] if amputated else 1
    return tuple(sorted(range(N_LEGS), key=lambda leg: (leg // 2, 0 if SIDE[leg] == side else 1)))


def _lif(c: float, drive: float, params: AdaptParams) -> tuple[float, bool]:
    """One Euler step of a leaky integrate-and-fire neuron (eqs. 20-21): fire at 1, reset."""
    if c >= 1.0:
        return -params.theta, True
    return c + DT * (drive - c), False


def swing_rate(state: AdaptState, params: AdaptParams) -> float:
    """d(dphi)/dt of eq. 22 under our reading of its thresholds."""
    dip = -params.refractory_fraction * params.theta
    if state.c_v < dip:
        return -state.swing / params.psi
    if abs(state.c_v) < params.near_zero and state.c_o < dip:
        return state.swing / params.psi
    return 0.0


def step(
    state: AdaptState, phi_mc: float, rel: Relations, params: AdaptParams
) -> tuple[AdaptState, StepInfo]:
    """Advance the dynamic system by one control iteration (dt = 2 pi / 222).

    The returned state's swing indicators are the ones in force at ``phi_mc``; its phases and
    swing duration are those for the next iteration.
    """
    amputated = ~rel.functional
    act = rbf_activations(phi_mc, state.phases, state.swing)
    s_sw = update_swing_indicator(state.s_sw, act) | amputated
    # Detection counts the iteration in which a neuron switches a leg into or out of swing as
    # part of that swing: the end neuron that flags late support (eq. 12) is the one that
    # ends the swing, so with the updated indicator alone eq. 12 could never fire, and with
    # the previous one alone eq. 11 would miss the lift-off (docs/deviations.md).
    s_det = s_sw | state.s_sw
    d = danger(s_det, rel)
    early = (act[0] > RBF_GAMMA) | (act[1] > RBF_GAMMA)
    a_s = (d & s_det & early).astype(float)  # eq. 11
    a_e = (d & s_det & (act[2] > RBF_GAMMA)).astype(float)  # eq. 12
    v_s = state.v_s + DT * params.delta * (a_s - state.v_s)  # eq. 13
    v_e = state.v_e + DT * params.delta * (a_e - state.v_e)  # eq. 14

    # eqs. 15-19 leg by leg in plain floats (six legs: NumPy calls would cost more than the
    # arithmetic); ``phases`` is updated in place so later legs see earlier legs' new starts
    phases = state.phases.tolist()
    push = dead_zone(state.v_s - state.v_e, params.eps1).tolist()
    half, eps2 = P / 2, params.eps2
    for leg in update_order(rel.amputated):
        if amputated[leg]:
            continue
        partner = rel.contralateral[leg]
        phi = 0.0
        if partner is not None:
            # eq. 16: shift that would put the leg in antiphase with its partner, (-P/2, P/2]
            d = (phases[partner] + half) % P - phases[leg]
            d -= P * math.ceil(d / P - 0.5)
            phi = d if abs(d) >= eps2 else 0.0
        rate = push[leg] + math.copysign(phi * phi, phi)  # eq. 15
        phases[leg] = (phases[leg] + DT * rate) % P
    phases = np.array(phases)

    oss = bool(over_safe(s_sw, rel))
    functional = rel.functional
    c_v, fired_v = _lif(state.c_v, params.eta_v * float(state.v_s[functional].sum()), params)
    c_o, fired_o = _lif(state.c_o, params.eta_o * float(oss), params)  # eq. 21 with c_o
    swing = state.swing + DT * swing_rate(state, params)
    swing = min(max(swing, SWING_MIN), SWING_MAX)

    new = AdaptState(phases, swing, s_sw, v_s, v_e, c_v, c_o)
    info = StepInfo(a_s, a_e, in_violation(s_sw, rel), oss, fired_v, fired_o)
    return new, info


@dataclass
class RhythmRun:
    """The controller's side of an adaptation run, iteration by iteration."""

    amputated: tuple[int, ...]
    amputation_iteration: int
    phases: np.ndarray  # (n, 6) swing starts in force at each iteration
    swing: np.ndarray  # (n,)
    s_sw: np.ndarray  # (n, 6)
    violation: np.ndarray  # (n, 6)
    oss: np.ndarray  # (n,)
    v_s: np.ndarray  # (n, 6)
    v_e: np.ndarray  # (n, 6)
    c_v: np.ndarray  # (n,)
    c_o: np.ndarray  # (n,)
    settled: bool
    settled_at_mc: int | None  # first MC of the unchanged window
    last_change_mc: int  # last MC in which a swing start moved by more than the tolerance
    params: AdaptParams = field(default_factory=AdaptParams)

    @property
    def n(self) -> int:
        return len(self.swing)

    @property
    def cycles(self) -> int:
        return self.n // ITERATIONS_PER_MC

    @property
    def amputation_phase(self) -> float:
        return strike_phase(self.amputation_iteration)

    @property
    def adaptation_cycles(self) -> int:
        """MCs from the one in which the leg was lost to the last one that changed the rhythm."""
        return self.last_change_mc - self.amputation_iteration // ITERATIONS_PER_MC + 1

    def final_rhythm(self) -> tuple[np.ndarray, float]:
        return self.phases[-1].copy(), float(self.swing[-1])


def strike_phase(at: int) -> float:
    """The MC phase (rad) at which iteration ``at`` falls."""
    return (at % ITERATIONS_PER_MC) * DT


def amputation_iteration(rng: np.random.Generator, params: AdaptParams) -> int:
    """A uniformly random iteration of the MC that follows the warm-up (thesis 5.5)."""
    start = params.warmup_cycles * ITERATIONS_PER_MC
    return start + int(rng.integers(ITERATIONS_PER_MC))


def simulate_rhythm(
    amputated: Iterable[int],
    amputation_at: int,
    params: AdaptParams | None = None,
    start: GaitRhythm = TRIPOD,
) -> RhythmRun:
    """Run the dynamic system alone: walk ``start``, lose the legs at iteration ``amputation_at``,
    adapt until the swing starts are unchanged for ``settle_cycles`` MCs or ``max_cycles`` end.
    """
    params = params or AdaptParams()
    amp = tuple(sorted(amputated))
    rel_intact, rel_damaged = relations(()), relations(amp)
    n_max = params.max_cycles * ITERATIONS_PER_MC
    if not 0 <= amputation_at < n_max:
        raise ValueError(f"amputation iteration {amputation_at} is outside the run")
    phi = mc_phases(n_max)
    state = AdaptState.walking(start, phi[0] - DT)
    keys = ("phases", "swing", "s_sw", "violation", "oss", "v_s", "v_e", "c_v", "c_o")
    rows: dict[str, list] = {k: [] for k in keys}
    mc_end_phases: list[np.ndarray] = []
    functional = ~damage_vector(amp)
    unchanged = 0
    last_change = amputation_at // ITERATIONS_PER_MC
    settled_at = None
    for k in range(n_max):
        rel = rel_damaged if k >= amputation_at else rel_intact
        in_force = state
        state, info = (
            step(state, phi[k], rel, params)
            if k >= amputation_at
            else (_walk_unchanged(state, phi[k], rel), None)
        )
        rows["phases"].append(in_force.phases)
        rows["swing"].append(in_force.swing)
        rows["s_sw"].append(state.s_sw)
        rows["violation"].append(info.violation if info else np.zeros(N_LEGS, bool))
        rows["oss"].append(info.oss if info else False)
        rows["v_s"].append(state.v_s)
        rows["v_e"].append(state.v_e)
        rows["c_v"].append(state.c_v)
        rows["c_o"].append(state.c_o)
        if (k + 1) % ITERATIONS_PER_MC:
            continue
        mc = k // ITERATIONS_PER_MC
        mc_end_phases.append(state.phases.copy())
        if k < amputation_at or len(mc_end_phases) < 2:
            continue
        moved = np.abs(ominus(mc_end_phases[-1], mc_end_phases[-2]))[functional].max()
        if moved > params.settle_tolerance or mc == amputation_at // ITERATIONS_PER_MC:
            unchanged, last_change = 0, mc
        else:
            unchanged += 1
        if unchanged >= params.settle_cycles:
            settled_at = mc - params.settle_cycles + 1
            break
    arrays = {k: np.array(v) for k, v in rows.items()}
    return RhythmRun(
        amputated=amp,
        amputation_iteration=amputation_at,
        settled=settled_at is not None,
        settled_at_mc=settled_at,
        last_change_mc=last_change,
        params=params,
        **arrays,
    )


def _walk_unchanged(state: AdaptState, phi_mc: float, rel: Relations) -> AdaptState:
    """Before the amputation the rhythm is walked as it is: only the latch moves."""
    act = rbf_activations(phi_mc, state.phases, state.swing)
    return replace(state, s_sw=update_swing_indicator(state.s_sw, act))


def trajectory_of(run: RhythmRun, mapping: JointMapping, start: GaitRhythm = TRIPOD) -> Trajectory:
    """Motion primitives and joint targets for an adaptation run."""
    n = run.n
    phi = mc_phases(n)
    amputated = np.zeros((n, N_LEGS), dtype=bool)
    amputated[run.amputation_iteration :, list(run.amputated)] = True
    init = PrimitiveState.at_phase(phi[0] - DT, start.array, start.swing)
    return build(phi, run.phases, run.swing, run.s_sw, amputated, init, mapping)


def log_columns(run: RhythmRun) -> dict[str, np.ndarray]:
    """Controller internals for the per-iteration CSV."""
    cols: dict[str, np.ndarray] = {}
    for leg in range(N_LEGS):
        cols[f"viol{leg}"] = run.violation[:, leg]
    cols["oss"] = run.oss
    for leg in range(N_LEGS):
        cols[f"vs{leg}"] = run.v_s[:, leg]
    for leg in range(N_LEGS):
        cols[f"ve{leg}"] = run.v_e[:, leg]
    cols["c_v"] = run.c_v
    cols["c_o"] = run.c_o
    cols["adapting"] = np.arange(run.n) >= run.amputation_iteration
    return cols


def validate(condition: Condition, params: AdaptParams) -> tuple[int, ...]:
    """The legs the controller is told lost (``Condition.told``); with no lost leg some other
    damage must strike (the method then walks on, told of nothing to adapt to)."""
    amp = condition.told()
    if not amp and not condition.injured:
        raise ValueError("adapt needs at least one amputated leg (`amputated` J) or a `damage`")
    minimum = params.warmup_cycles + 1 + params.settle_cycles
    if params.max_cycles < minimum:
        raise ValueError(
            f"max_cycles: must be at least {minimum}: {params.warmup_cycles} tripod MCs, the MC "
            f"of the amputation and {params.settle_cycles} MCs to settle and score"
        )
    return amp


def run_adapt(
    condition: Condition,
    seed: int,
    setup: Setup | None = None,
    params: AdaptParams | None = None,
) -> tuple[RunResult, dict[str, Any]]:
    """The thesis protocol (5.5): tripod, amputation at a random instant of MC 3, adapt, score.

    The amputation instant is the only random draw; it comes from ``seed``. The condition's
    damage strikes at the same instant (a shortened leg, which needs another robot, from the
    start); the method is told only of the lost legs, under policy 'drop' of the damaged ones,
    and under 'limp' of the damage itself (``model.limp``): from that instant the legs it
    walks on take their posture, and the ones it gives up are adapted to as lost.
    """
    params = params or AdaptParams()
    damage = condition.injury
    policy = condition.policy
    design = setup or Setup()
    setup = damaged_setup(design, damage)
    amp = validate(condition, params)
    rng = np.random.default_rng(seed)
    at = amputation_iteration(rng, params)
    rhythm = simulate_rhythm(amp, at, params)
    trajectory = trajectory_of(rhythm, setup.mapping)
    if policy == LIMP and damage is not None:
        trajectory = limp_trajectory(trajectory, damage, at, design)
    recording = play(trajectory, setup, True, damage, at)
    result = score(trajectory, recording, setup, log_columns(rhythm))
    data = {
        **rhythm_summary(result, rhythm, seed, setup, rhythm.amputation_phase, at),
        "damage": condition.spec,
        "policy": policy,
        "damage_from_start": bool(damage is not None and damage.changes_geometry),
    }
    return result, data


def rhythm_summary(
    result: RunResult, rhythm: RhythmRun, seed: int, setup: Setup, phase: float, at: int
) -> dict[str, Any]:
    """A rule-method run's summary: the scored episode's (``scoring.summary``), the final
    rhythm, the damage's instant (its MC ``phase`` and iteration ``at``) and how the
    adaptation went (settling, rule violations, conflicts and support over the scored
    window)."""
    amp = rhythm.amputated
    phases, swing = rhythm.final_rhythm()
    tail = slice(window_start(rhythm.n), rhythm.n)
    rel = relations(amp)
    return {
        **summary(result, amp, rhythm.cycles, seed, setup.morphology),
        "swing": swing,  # the final rhythm's (summary's is the last iteration's)
        "amputation_phase": phase,
        "amputation_iteration": at,
        "adaptation_cycles": rhythm.adaptation_cycles,
        "settled": rhythm.settled,
        "settled_at_mc": rhythm.settled_at_mc,
        "phases_aligned": phases_json(aligned(phases, amp), damage_vector(amp)),
        "violation_fraction": float(rhythm.violation[tail].any(axis=1).mean()),
        "conflict_overlap": conflict_overlap(rhythm.s_sw[tail], rel),
        "support_fraction": float((((~rhythm.s_sw[tail]) & rel.functional).sum(1) >= 3).mean()),
    }


def limp_trajectory(trajectory: Trajectory, damage: Damage, at: int, design: Setup) -> Trajectory:
    """``trajectory`` with the limped legs' posture from iteration ``at`` on (``model.limp``);
    ``design``: the robot before the damage (the intact leg's foot path is solved for)."""
    limps = leg_limps(damage, design.morphology, design.mapping)
    if not any(limp.posture and not limp.given_up for limp in limps):
        return trajectory
    targets = trajectory.targets.copy()
    targets[at:] = posture_targets(targets[at:], limps, design.morphology)
    return replace(trajectory, targets=targets)


def conflict_overlap(s_sw: np.ndarray, rel: Relations) -> dict[str, float]:
    """Fraction of the iterations in which each conflicting pair swings together."""
    return {f"{a}-{b}": float((s_sw[:, a] & s_sw[:, b]).mean()) for a, b in rel.conflict_pairs()}
