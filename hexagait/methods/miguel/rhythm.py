"""The competitor's effective rhythm, estimated from the feet (Miguel-Blanco & Manoonpong 2020 as
adapted in thesis 5.2), and the oscillator phase that drives the primitives ablation.

**The effective rhythm.** The method has no swing starts, so we derive them from the feet.
A leg is *lifted* while its foot is off the ground (the recording's measured contacts, with
lifts and touches shorter than ``min_run`` iterations dropped as bounces and scuffs); that
mask is the trajectory's swing indicator ``s_sw`` (amputated legs count as swinging). Over a
window of MCs the time base is the oscillators' own: a leg's period is the window length over
the turns its oscillator made, the stepping period T the mean over the functional legs. A
leg's swing start is the circular mean of its lift-off times as phases 2 pi t / T (each
lift-off weighted by the length of its lift, so a brief passive lift counts little), shifted
so that leg 3 (leg 2 when leg 3 is amputated) is at 0, the convention of the evolution; the
resultant length (``locking``, 1 = every lift-off at the same phase) says how regular the
rhythm is. A leg's swing duration is its lifted fraction over whole periods of the window
times 2 pi; the shared ``swing`` is the mean over the functional legs. The trajectory's
``phases``/``swing`` carry, for the rows of MC m, the rhythm derived from the (up to) five
MCs ending with MC m, so the final row holds the rhythm of the scored window.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from hexagait.methods.miguel.dynamics import MiguelParams, oscillator_step
from hexagait.model import (
    ITERATIONS_PER_MC,
    N_LEGS,
    RBF_WINDOW,
    P,
    PrimitiveState,
    aligned,
    cf_swing,
    primitive_step,
    reference_leg,
)


# -- derived rhythm -----------------------------------------------------------------------------
def _runs(column: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run-length encoding of a 1-D bool array: (starts, lengths, values)."""
    n = len(column)
    if n == 0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0, bool)
    change = np.flatnonzero(column[1:] != column[:-1]) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [n]]))
    return starts, lengths, column[starts]


def debounce(mask: np.ndarray, min_run: int) -> np.ndarray:
    """Drop lifts shorter than ``min_run`` (bounces), then touches shorter than it (scuffs).

    Runs at the ends of the record are kept: they may be cut by the record, not short.
    """
    out = np.array(mask, dtype=bool, copy=True)
    for value in (True, False):
        for leg in range(out.shape[1]):
            starts, lengths, values = _runs(out[:, leg])
            inner = np.ones(len(starts), bool)
            inner[[0, -1]] = False
            for s, length in zip(
                starts[inner & (values == value) & (lengths < min_run)],
                lengths[inner & (values == value) & (lengths < min_run)],
                strict=True,
            ):
                out[s : s + length, leg] = not value
    return out


@dataclass(frozen=True)
class DerivedRhythm:
    """The gait rhythm a run expressed, measured from its feet (see the module docstring)."""

    phases: np.ndarray  # (6,) swing starts in [0, P), reference leg at 0; NaN if unknown
    durations: np.ndarray  # (6,) lifted fraction over whole cycles of the window, times P
    period: float  # stepping period in control iterations (mean oscillator period)
    periods: np.ndarray  # (6,) each leg's oscillator period in iterations (NaN: stalled)
    locking: np.ndarray  # (6,) resultant length of the lift-off phases: 1 = perfectly regular
    reference: int  # the leg whose swing start is 0
    #: (6,) True where the swing start is the commanded one: the foot never lifted off in the
    #: window (always up or always down), so the feet give no phase (locking is then NaN)
    commanded: np.ndarray = field(default_factory=lambda: np.zeros(N_LEGS, bool))

    @property
    def swing(self) -> float:
        d = self.durations[np.isfinite(self.durations)]
        return float(np.mean(d)) if len(d) else math.nan


def oscillator_phase(o: np.ndarray) -> np.ndarray:
    """Unwrapped oscillator phase, increasing with time: -atan2(o2, o1) (W turns clockwise).

    ``o`` is (n, legs, 2); the result (n, legs).
    """
    return np.unwrap(-np.arctan2(o[..., 1], o[..., 0]), axis=0)


@functools.lru_cache(maxsize=8)
def _phase_map(params: MiguelParams) -> tuple[np.ndarray, np.ndarray]:
    """Deviation d(a) of the free limit cycle's angle from its uniform phase, tabulated over
    the angle a in [0, P): sorted angles and d at them."""
    o = np.tanh(np.array([[0.5, -0.5]]))
    none = np.zeros((1, 2))
    for _ in range(500):  # onto the limit cycle
        _, o = oscillator_step(o, none, params)
    steps = 6000
    trace = np.empty((steps, 2))
    for t in range(steps):
        _, o = oscillator_step(o, none, params)
        trace[t] = o[0]
    angle = np.unwrap(-np.arctan2(trace[:, 1], trace[:, 0]))
    k = np.arange(steps)
    omega = (angle[-1] - angle[0]) / (steps - 1)  # the rotation number: 2 pi / period
    if omega <= 0.0:
        raise ValueError("the primitives drive needs an oscillating CPG")
    d = angle - omega * k
    d -= np.mean(d)
    a = np.mod(angle, P)
    order = np.argsort(a)
    return a[order], d[order]


def uniform_phase(o: np.ndarray, params: MiguelParams) -> np.ndarray:
    """The oscillators' phase in [0, P): the angle -atan2(o2, o1) mapped through the free
    limit cycle so that the phase advances by the same 2 pi / period every CPG step.

    The raw angle does not: the tanh oscillator turns 0.34-0.69 rad per step over a cycle.
    ``o`` is (..., 2).
    """
    xp, fp = _phase_map(params)
    a = np.mod(-np.arctan2(o[..., 1], o[..., 0]), P)
    return np.mod(a - np.interp(a, xp, fp, period=P), P)


def lift_phase(params: MiguelParams) -> float:
    """Uniform phase at which the direct drive commands the lift: o2 rising through 0."""
    return float(uniform_phase(np.array([-1.0, 0.0]), params))


def primitive_block(
    pstate: PrimitiveState,
    theta_from: np.ndarray,
    theta_to: np.ndarray,
    k: int,
    params: MiguelParams,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The primitives drive for one block of ``k`` iterations; returns (bc, cf, swinging),
    each (k, 6). ``pstate`` is advanced in place (as :func:`primitive_step` does).

    The leg phase moves linearly from ``theta_from`` to ``theta_to`` (unwrapped uniform
    phases, :func:`uniform_phase`) and reaches it on the block's last iteration; a leg swings
    while (theta - lift_phase) mod P < primitive_swing. The primitives are those of the
    fixed rhythms and the rule method, fed each leg's own phase: the leg phase of eq. 4 with
    phi_MC = 0 and phi_i = RBF_WINDOW - lambda_i, so swing progress is lambda_i / swing.
    """
    swing = params.primitive_swing
    lift = lift_phase(params)
    f = (np.arange(1, k + 1) / k)[:, None]
    theta = theta_from[None, :] + f * (theta_to - theta_from)[None, :]
    lam = np.mod(theta - lift, P)
    bc = np.empty((k, N_LEGS))
    cf = np.empty((k, N_LEGS))
    swinging = lam < swing
    for j in range(k):
        bc[j], cf[j] = primitive_step(pstate, 0.0, RBF_WINDOW - lam[j], swing, swinging[j])
    return bc, cf, swinging


def primitive_start(theta: np.ndarray, params: MiguelParams) -> tuple[PrimitiveState, np.ndarray]:
    """Primitive state of legs that have walked their phases ``theta`` for ever, and their
    (bc, cf) command there, shape (6, 2)."""
    swing = params.primitive_swing
    lam = np.mod(theta - lift_phase(params), P)
    pstate = PrimitiveState.at_phase(0.0, RBF_WINDOW - lam, swing)
    cf = np.where(pstate.swinging, cf_swing(np.clip(lam / swing, 0.0, 1.0)), -1.0)
    return pstate, np.stack([pstate.bc, cf], axis=1)


def derive_rhythm(
    lifted: np.ndarray,
    phase: np.ndarray,
    amputated: np.ndarray,
    start: int,
    stop: int,
    commanded: np.ndarray | None = None,
) -> DerivedRhythm:
    """Rhythm expressed over iterations [start, stop) by a debounced lifted-foot mask (n, 6).

    ``phase`` (n, 6) is the unwrapped oscillator phase, which gives the time base: a leg's
    period is the window length over the cycles its oscillator made in it. Lift-offs are
    weighted by the length of the lift they start, so a brief passive lift (the body rolling
    off a foot) counts for little next to a real swing. ``commanded`` (n, 6), the commanded
    lift (CF command above its midpoint), stands in for a leg whose foot made no lift-off in
    the window, so every leg whose oscillator runs gets a swing start.
    """
    amputated = np.asarray(amputated, dtype=bool)
    ref = reference_leg(np.flatnonzero(amputated))
    nan6 = np.full(N_LEGS, np.nan)
    phases, durations, periods, locking = (nan6.copy() for _ in range(4))
    from_command = np.zeros(N_LEGS, bool)
    length = stop - start
    if length < 2:
        return DerivedRhythm(phases, durations, math.nan, periods, locking, ref, from_command)
    turns = (phase[stop - 1] - phase[start]) / P
    for leg in range(N_LEGS):
        if not amputated[leg] and turns[leg] > 0.5:
            periods[leg] = (length - 1) / turns[leg]
    ok = np.isfinite(periods)
    period = float(np.mean(periods[ok])) if ok.any() else math.nan
    if not math.isfinite(period):
        return DerivedRhythm(phases, durations, period, periods, locking, ref, from_command)
    for leg in range(N_LEGS):
        if amputated[leg]:
            continue
        # a leg whose oscillator stalled still has feet to measure, on the common time base
        own = periods[leg] if math.isfinite(periods[leg]) else period
        # lifted fraction over whole cycles only, so the window's edges cause no bias
        if length >= own:
            span = int(round(own * math.floor(length / own)))
            durations[leg] = P * float(np.mean(lifted[stop - span : stop, leg]))
        z = _lift_off_mean(lifted[:, leg], start, stop, period)
        if z is None and commanded is not None:
            z = _lift_off_mean(commanded[:, leg], start, stop, period)
            from_command[leg] = z is not None
        if z is None:
            continue
        phases[leg] = np.angle(z)
        locking[leg] = math.nan if from_command[leg] else abs(z)
    if math.isfinite(phases[ref]):
        phases = aligned(phases, np.flatnonzero(amputated))
    else:  # the reference leg never lifted: no common origin
        phases[:] = np.nan
    return DerivedRhythm(phases, durations, period, periods, locking, ref, from_command)


def _lift_off_mean(column: np.ndarray, start: int, stop: int, period: float) -> complex | None:
    """Lift-length-weighted mean of exp(i 2 pi t / period) over the lift-offs in the window."""
    starts, runs, values = _runs(column)
    # a lift-off needs the stance before it on record and must lie in the window
    pick = values & (starts > 0) & (starts >= start) & (starts < stop)
    if not pick.any():
        return None
    weights = runs[pick].astype(float)
    return complex(np.sum(weights * np.exp(1j * P * starts[pick] / period)) / np.sum(weights))


def rhythm_per_mc(
    lifted: np.ndarray,
    phase: np.ndarray,
    amputated: np.ndarray,
    cycles: int,
    commanded: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, DerivedRhythm]:
    """Per-iteration phases (n, 6) and swing (n,): MC m's rows carry the rhythm of the window
    of up to ``cycles`` MCs ending with MC m. Also returns the rhythm of the final window."""
    n = len(lifted)
    phases = np.full((n, N_LEGS), np.nan)
    swing = np.full(n, np.nan)
    window = cycles * ITERATIONS_PER_MC
    last = derive_rhythm(lifted, phase, amputated, max(0, n - window), n, commanded)
    for m in range(-(-n // ITERATIONS_PER_MC)):
        stop = min(n, (m + 1) * ITERATIONS_PER_MC)
        start = max(0, stop - window)
        r = last if stop == n else derive_rhythm(lifted, phase, amputated, start, stop, commanded)
        rows = slice(m * ITERATIONS_PER_MC, stop)
        phases[rows] = r.phases
        swing[rows] = r.swing
    return phases, swing, last
