"""The competitor's CPG and learner: Miguel-Blanco & Manoonpong (2020), as adapted in thesis 5.2.

Every functional leg has its own two-neuron SO(2) oscillator. The oscillators are not coupled
to each other: legs interact only through the body and the ground, via a load signal fed back
into each leg's own oscillator (Tegotae-style phase modulation). A forward model predicts the
load from an efference copy of the oscillator, and the prediction error drives a fast and a
slow learner whose sum is the leg's feedback weight alpha. The equations are below; the
constants are in :class:`MiguelParams`.

One CPG step, per leg (``t`` counts CPG steps, not control iterations)::

    F_m(t)  = gain * max(0, -tau_CF)                     measured load (torque pressing down)
    F~(t)   = 4 * (1.5 * mean(F_m(t), F_m(t-1), F_m(t-2)) - 0.5)      zeros before the start
    N(t)    = (F~(t) + 1) / 2
    a1(t+1) = w11 o1 + w12 o2 + B1 - alpha(t) N(t) cos(a1(t))
    a2(t+1) = w22 o2 + w21 o1 + B2 - alpha(t) N(t) sin(a2(t)),          o = tanh(a)
    G       = 1 if sin(o2(t+1)) >= sin(o2(t)) else 0
    fwd     = 0.5 G + 0.5 fwd                            expected contact
    e       = clip(F~(t), 0, 1) - fwd                    signed error
    slow    = A_s slow + B_s e,   fast = A_f fast + B_f e,   alpha(t+1) = slow + fast

The default learner (``learner="rescaled"``) rectifies the error (|e| drives both learners)
and keeps alpha in [0, 1], as the lab's later dual-rate learners do, and runs with constants
rescaled to our CPG rate: A' = A^(N_orig/N), B' = B (1 - A')/(1 - A), N_orig = 44.7 CPG steps
per period at the original's MI = 0.1, N = 12.33 ours, so each learner forgets and gains the
same per gait cycle as the original (:func:`learner_constants`). ``learner="original"`` keeps
the literal constants, the signed error and an unbounded alpha (docs/deviations.md).

The thesis's changes: the command is the mean of two consecutive outputs,
o^(t) = (o(t) + o(t-1)) / 2, with o1 -> BC and o2 -> CF as relative amplitudes through the
common :class:`~hexagait.model.primitives.JointMapping` (BC +1 forward, CF +1 lifted); the load is
the CF torque times 3, averaged over three samples; and the commands are linearly interpolated
between CPG steps. As in the thesis, 17 commands are interpolated between two computed ones, so
one CPG step spans ``steps_per_cpg = 18`` control iterations, and MI = 0.6482 makes the free
oscillator's period 12.334 CPG steps = 222.0 iterations, one MC. (Keeping the original's
MI = 0.1 with 5 iterations per step instead left the intact robot without a regular rhythm:
docs/deviations.md.)
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.model import N_LEGS, P
from hexagait.sim import SCORE_CYCLES

DEFAULT_CYCLES = 25
#: The learner variants (``MiguelParams.learner``); the first is the default.
LEARNERS = ("rescaled", "original")
#: How the oscillators drive the joints (``MiguelParams.drive``); the first is the default.
DRIVES = ("direct", "primitives")


@dataclass(frozen=True)
class MiguelParams:
    """Every constant of the method; recorded in the sidecar."""

    # SO(2) oscillator (Miguel-Blanco & Manoonpong 2020; the module docstring)
    w_self: float = 1.4  # w11 = w22
    w_cross: float = 0.18  # w12 = w_cross + mi, w21 = -(w_cross + mi)
    #: Frequency parameter, chosen with ``steps_per_cpg`` so that the free period is one MC.
    mi: float = 0.6482
    bias: float = 0.01  # B1 = B2
    #: Control iterations per CPG step (the interpolation factor: 17 interpolated commands
    #: between two computed ones, as in the thesis). 12.334 steps x 18 = 222.0 iterations.
    steps_per_cpg: int = 18
    init_low: float = -1.0  # initial activations a ~ U[init_low, init_high]
    init_high: float = 1.0
    # load signal (thesis 5.2, eq. 29, and the original's rescaling)
    load_gain: float = 3.0  # CF torque -> load, "a scaling factor of 3"
    load_window: int = 3  # samples (CPG steps) averaged
    load_slope: float = 1.5  # F~ = load_scale * (load_slope * F - load_offset)
    load_offset: float = 0.5
    load_scale: float = 4.0
    # forward model
    fwd_decay: float = 0.5  # fwd = (1 - decay) G + decay fwd
    # dual-rate learner: the original's constants, made for its MI (``original_mi``)
    a_fast: float = 0.59
    b_fast: float = 0.005
    a_slow: float = 0.9972
    b_slow: float = 0.0005
    #: "rescaled" (default): the error is rectified (|e|), alpha is kept in [0, 1] as in the
    #: lab's later dual-rate learners, and the constants are rescaled so that the learners'
    #: time constants per gait cycle are the original's at its CPG rate (:func:`learner_constants`).
    #: "original": the literal constants, signed error, unbounded alpha (an ablation).
    learner: str = "rescaled"
    #: The original's frequency parameter, from which its CPG steps per period are derived.
    original_mi: float = 0.1
    #: "direct" (default, thesis 5.2): o^1 -> BC, o^2 -> CF. "primitives" (an ablation): each
    #: leg's oscillator phase is the rhythm and the thesis's motion primitives drive the
    #: joints (:func:`primitive_block`).
    drive: str = param(
        "direct",
        "'direct': the oscillator outputs drive BC and CF (thesis 5.2); 'primitives' (an "
        "ablation): each leg's oscillator phase is its rhythm and the thesis's motion "
        "primitives drive the joints.",
        choices=DRIVES,
    )
    #: Swing duration of the primitives drive: pi, the direct drive's commanded swing (its CF
    #: command is above its midpoint for half of each cycle).
    primitive_swing: float = math.pi
    #: Ablation, as the original's switch that stops the learners from setting the weight:
    #: alpha held at this value (the learners still run and are logged). None = learn.
    fixed_alpha: float | None = None
    # derived rhythm (analysis only, does not act on the controller)
    min_run: int = 5  # iterations: shorter lifts/touches are bounces and scuffs
    rhythm_cycles: int = SCORE_CYCLES  # MCs the derived rhythm is measured over

    def __post_init__(self) -> None:
        if self.steps_per_cpg < 1:
            raise ValueError("steps_per_cpg must be at least 1")
        if self.load_window < 1:
            raise ValueError("load_window must be at least 1")
        if self.min_run < 1 or self.rhythm_cycles < 1:
            raise ValueError("min_run and rhythm_cycles must be at least 1")
        check_ranges(self)
        if not 0.0 < self.primitive_swing < P:
            raise ValueError("primitive_swing must lie in (0, 2 pi)")
        if self.learner not in LEARNERS:
            choices = ", ".join(LEARNERS)
            raise ValueError(f"learner: must be one of {choices}, got {self.learner!r}")

    @property
    def weights(self) -> np.ndarray:
        """The oscillator's 2x2 weight matrix W, a(t+1) = W o(t) + ..."""
        c = self.w_cross + self.mi
        return np.array([[self.w_self, c], [-c, self.w_self]])

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


# -- state and pure updates ---------------------------------------------------------------------
@dataclass(frozen=True)
class MiguelState:
    """The controller's state after a CPG step; arrays have one row per leg."""

    a: np.ndarray  # (6, 2) activations
    o: np.ndarray  # (6, 2) outputs tanh(a)
    o_prev: np.ndarray  # (6, 2) outputs one CPG step earlier
    loads: np.ndarray  # (load_window, 6) last measured loads F_m, oldest first
    fwd: np.ndarray  # (6,) forward model: expected contact
    slow: np.ndarray  # (6,)
    fast: np.ndarray  # (6,)
    alpha: np.ndarray  # (6,) feedback weight = slow + fast (of the previous step)

    @property
    def command(self) -> np.ndarray:
        """o^ = (o(t) + o(t-1)) / 2, shape (6, 2): column 0 -> BC, column 1 -> CF."""
        return 0.5 * (self.o + self.o_prev)


@dataclass(frozen=True)
class Signals:
    """What one CPG step computed besides the new state (logged per iteration)."""

    load: np.ndarray  # F~, the filtered, rescaled load signal
    expected: np.ndarray  # fwd after the step
    error: np.ndarray


def initial_state(a0: np.ndarray, params: MiguelParams) -> MiguelState:
    """State before the first step: activations ``a0`` (6, 2), learners at 0, no load yet."""
    a0 = np.asarray(a0, dtype=float).reshape(N_LEGS, 2)
    o0 = np.tanh(a0)
    zeros = np.zeros(N_LEGS)
    return MiguelState(
        a=a0.copy(),
        o=o0,
        o_prev=o0.copy(),  # no earlier output: the first command is o(0) itself
        loads=np.zeros((params.load_window, N_LEGS)),  # "zeros before the start" (eq. 29)
        fwd=zeros.copy(),
        slow=zeros.copy(),
        fast=zeros.copy(),
        alpha=zeros + (params.fixed_alpha or 0.0),
    )


def random_state(rng: np.random.Generator, params: MiguelParams) -> MiguelState:
    """Activations uniformly random in [init_low, init_high], drawn for all six legs.

    Drawn for every leg whether or not it is amputated, so a seed gives the functional legs
    the same start in every scenario.
    """
    return initial_state(rng.uniform(params.init_low, params.init_high, (N_LEGS, 2)), params)


def measured_load(cf_torque: np.ndarray, params: MiguelParams) -> np.ndarray:
    """Load-sensor emulation: CF torque pressing the foot down, times the gain, never < 0.

    A positive CF angle lifts the foot, so a leg carrying weight pushes with negative torque.
    """
    return params.load_gain * np.maximum(0.0, -np.asarray(cf_torque, dtype=float))


def load_signal(loads: np.ndarray, params: MiguelParams) -> np.ndarray:
    """F~ from the last samples: the mean (eq. 29), then the original's affine rescaling."""
    mean = np.mean(loads, axis=0)
    return params.load_scale * (params.load_slope * mean - params.load_offset)


def feedback_inputs(alpha: np.ndarray, load: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Tegotae-style inputs I = -alpha N (cos a1, sin a2), N = (F~ + 1)/2; shape (6, 2)."""
    gain = -(np.asarray(alpha) * (np.asarray(load) + 1.0) * 0.5)
    return gain[:, None] * np.stack([np.cos(a[:, 0]), np.sin(a[:, 1])], axis=1)


def oscillator_step(
    o: np.ndarray, inputs: np.ndarray, params: MiguelParams
) -> tuple[np.ndarray, np.ndarray]:
    """a(t+1) = W o(t) + B + I(t), o(t+1) = tanh a(t+1); arrays (legs, 2)."""
    a = o @ params.weights.T + params.bias + inputs
    return a, np.tanh(a)


def forward_model(
    fwd: np.ndarray, o2_new: np.ndarray, o2_old: np.ndarray, params: MiguelParams
) -> np.ndarray:
    """Expected contact: a leaky memory of whether the CF output is rising (G = 1)."""
    g = (np.sin(o2_new) >= np.sin(o2_old)).astype(float)
    return (1.0 - params.fwd_decay) * g + params.fwd_decay * fwd


def prediction_error(load: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """e = clip(F~, 0, 1) - fwd (signed; the rescaled learner rectifies it)."""
    return np.clip(load, 0.0, 1.0) - expected


@dataclass(frozen=True)
class LearnerConstants:
    """The dual-rate learner's effective constants: x(t+1) = a x(t) + b e(t)."""

    a_fast: float
    b_fast: float
    a_slow: float
    b_slow: float
    rectified: bool  # e -> |e| and alpha clipped to [0, 1]
    #: the exponent N_orig / N (original's CPG steps per period over ours); 1 for "original"
    rate_ratio: float


def rescale(a: float, b: float, ratio: float) -> tuple[float, float]:
    """A' = A^ratio, B' = B (1 - A') / (1 - A): the same decay and the same steady-state gain
    B / (1 - A) per gait cycle when a cycle has 1/ratio as many steps."""
    a_new = a**ratio
    return a_new, b * (1.0 - a_new) / (1.0 - a)


@functools.lru_cache(maxsize=32)
def learner_constants(params: MiguelParams) -> LearnerConstants:
    """The constants the learner runs with for ``params.learner``.

    "rescaled": ratio = N_orig / N with N_orig the free period (CPG steps) of the oscillator at
    the original's MI and N ours, both measured by :func:`oscillator_period`.
    """
    if params.learner == "original":
        return LearnerConstants(
            params.a_fast, params.b_fast, params.a_slow, params.b_slow, False, 1.0
        )
    ours = oscillator_period(params)
    theirs = oscillator_period(replace(params, mi=params.original_mi))
    if ours is None or theirs is None:
        raise ValueError("the rescaled learner needs an oscillating CPG at both MI values")
    ratio = theirs / ours
    a_f, b_f = rescale(params.a_fast, params.b_fast, ratio)
    a_s, b_s = rescale(params.a_slow, params.b_slow, ratio)
    return LearnerConstants(a_f, b_f, a_s, b_s, True, ratio)


def learner_step(
    slow: np.ndarray, fast: np.ndarray, error: np.ndarray, params: MiguelParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dual-rate learner: returns (slow, fast, alpha = slow + fast).

    The rescaled learner feeds |error| and keeps alpha in [0, 1]; the original feeds the
    signed error and leaves alpha unbounded.
    """
    c = learner_constants(params)
    if c.rectified:
        error = np.abs(error)
    slow = c.a_slow * slow + c.b_slow * error
    fast = c.a_fast * fast + c.b_fast * error
    alpha = slow + fast
    return slow, fast, np.clip(alpha, 0.0, 1.0) if c.rectified else alpha


def step(
    state: MiguelState,
    load_sample: np.ndarray,
    functional: np.ndarray,
    params: MiguelParams,
) -> tuple[MiguelState, Signals]:
    """One CPG step for all legs; an amputated leg's controller is frozen (it is removed)."""
    loads = np.vstack([state.loads[1:], load_sample[None, :]])
    load = load_signal(loads, params)
    inputs = feedback_inputs(state.alpha, load, state.a)
    a, o = oscillator_step(state.o, inputs, params)
    fwd = forward_model(state.fwd, o[:, 1], state.o[:, 1], params)
    error = prediction_error(load, fwd)
    slow, fast, alpha = learner_step(state.slow, state.fast, error, params)
    if params.fixed_alpha is not None:
        alpha = np.full(N_LEGS, float(params.fixed_alpha))
    keep = np.asarray(functional, dtype=bool)
    k2 = keep[:, None]
    new = MiguelState(
        a=np.where(k2, a, state.a),
        o=np.where(k2, o, state.o),
        o_prev=np.where(k2, state.o, state.o_prev),
        loads=np.where(keep[None, :], loads, state.loads),
        fwd=np.where(keep, fwd, state.fwd),
        slow=np.where(keep, slow, state.slow),
        fast=np.where(keep, fast, state.fast),
        alpha=np.where(keep, alpha, state.alpha),
    )
    return new, Signals(load, fwd, error)


def interpolate(start: np.ndarray, stop: np.ndarray, k: int) -> np.ndarray:
    """k commands moving linearly from ``start`` (excluded) to ``stop`` (included)."""
    f = (np.arange(1, k + 1) / k).reshape(k, *([1] * np.ndim(start)))
    return start + f * (stop - start)


def oscillator_period(params: MiguelParams, steps: int = 4000) -> float | None:
    """Period of the free oscillator (alpha = 0) in CPG steps; None if it does not oscillate.

    Measured from the upward zero crossings of o1 after a transient, interpolated between
    steps. A period longer than a quarter of ``steps`` counts as not oscillating.
    """
    o = np.tanh(np.array([[0.5, -0.5]]))
    no_input = np.zeros((1, 2))
    trace = np.empty(steps)
    for t in range(steps):
        _, o = oscillator_step(o, no_input, params)
        trace[t] = o[0, 0]
    x = trace[steps // 4 :]
    up = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))
    if len(up) < 3 or np.ptp(x) < 1e-3:
        return None
    crossings = up + x[up] / (x[up] - x[up + 1])
    period = float(np.mean(np.diff(crossings)))
    return period if period < steps / 4 else None
