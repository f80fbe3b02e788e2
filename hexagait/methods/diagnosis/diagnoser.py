"""The online diagnoser: one control iteration at a time, ``step(params, state, obs)``.

Per iteration and leg, each sensed channel is compared with the intact template at the leg's
step phase (``templates``): z = (x − mean) / max(spread, floor). A leg's anomaly is the
weighted sum of its clipped z² over its own channels (contact, CF torque, three joint
angles). Three detectors run side by side: coarse (the angle floor ``floor_angle``), fine
(``fine_floor_angle``, which sees a slow servo's lag and a weak one's sag) and contact (a foot
the stance expects on the ground and that is not). Each averages its anomaly over its
window (coarse: the last MC, so a lost leg is named fast; fine and contact: longer, so that
one step onto a bump or a stair edge weighs less than a damage that is there at every step);
a leg's evidence is that mean less the larger of the legs' median and its mirror leg's,
divided by the ground's noise floor 1 + gain × the median (what every leg shows at once is
the ground's, not one leg's). A one-sided CUSUM per leg and detector accumulates the
evidence less a drift, S ← max(0, S + e − drift); a leg's level is the largest of its three,
and the alarm is raised when one leg's level crosses ``threshold`` and the leg's evidence
window (since its CUSUMs last stood at zero) is at least ``min_window`` long: a transient (a
pit, a slip) that ends before that is forgotten, a damage keeps feeding the CUSUM. Once
raised, the alarm and its leg stay: the diagnoser reports a damage, it does not retract one.

The kind and severity come from the alarmed leg's **signature**: the means of its signed
residuals in swing and in stance over its evidence window (since its CUSUM last left zero):
foot contact, load (CF torque towards the intact load's sign), the joint angles' deviation,
body roll towards the leg's side and pitch towards its row, the fine joint residuals towards
the intact motion (lag) and the CF one against the intact torque (sag). They are compared with the
signatures of known damages (``signatures``); the kind is the nearest centroid, its
confidence the share of the soft-min weight times the alarmed leg's share of the evidence.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from hexagait.infra import check_ranges, param
from hexagait.methods.diagnosis import templates as tpl
from hexagait.methods.diagnosis.observation import Observation, PhaseState, step_phase
from hexagait.model import ITERATIONS_PER_MC, MIRROR, N_LEGS, ROW, SIDE

#: Leg-local channels (indices into ``templates.CHANNELS``): contact, CF torque, q bc/cf/ft.
LOCAL = (0, 1, 2, 3, 4)
#: Signature layout: per part (swing, stance) these features. ``lag_*``: a joint's fine
#: residual towards the way its intact angle is moving (negative: it lags); ``sag_cf``: the
#: CF joint's fine residual against the intact CF torque (positive: it yields to the load).
FEATURES = (
    "contact",
    "load",
    "q_bc",
    "q_cf",
    "q_ft",
    "roll",
    "pitch",
    "lag_bc",
    "lag_cf",
    "lag_ft",
    "sag_cf",
)
#: After the two parts' features: how much each joint's angle varied over the window
#: (log10 of its standard deviation in rad; a locked joint's does not vary, a free one's does).
SPREAD_FEATURES = ("spread_bc", "spread_cf", "spread_ft")
#: The detectors: coarse, fine, contact (``DiagnoserState``).
DETECTORS = 3
#: The smallest spread told apart (rad).
SPREAD_FLOOR = 1e-3
#: The longest window a detector may average over (MCs): the ring of past anomalies holds it.
RING_MCS = 3.0
RING = int(RING_MCS * ITERATIONS_PER_MC)


@dataclass(frozen=True)
class DiagnoserParams:
    """The diagnoser's settings (docs/diagnosis.md says how they were measured)."""

    floor_contact: float = param(0.25, "Smallest spread of a foot contact (0/1).", low=1e-6)
    floor_torque: float = param(0.08, "Smallest spread of a CF torque (N m).", low=1e-6)
    floor_angle: float = param(0.06, "Smallest spread of a joint angle (rad).", low=1e-6)
    floor_tilt: float = param(0.02, "Smallest spread of body roll or pitch (rad).", low=1e-6)
    weight_torque: float = param(0.3, "Weight of the CF torque in a leg's evidence.", low=0)
    clip: float = param(4.0, "Largest |z| one channel contributes in one iteration.", low=0)
    drift: float = param(2.5, "CUSUM drift: evidence per iteration an intact leg may show.", low=0)
    threshold: float = param(25.0, "CUSUM level that raises the alarm.", low=1e-6)
    noise_gain: float = param(
        1.0, "Evidence is divided by 1 + this x the legs' median one-MC anomaly.", low=0
    )
    fine_floor_angle: float = param(
        0.015, "Smallest spread of a joint angle in the fine evidence (rad).", low=1e-6
    )
    fine_drift: float = param(1.2, "CUSUM drift of the fine evidence.", low=0)
    fine_noise_gain: float = param(
        2.0, "Fine evidence is divided by 1 + this x the legs' median fine anomaly.", low=0
    )
    contact_weight: float = param(
        16.0,
        "Weight of a stance foot's missing contact (per iteration, 0..1) in the contact evidence.",
        low=0,
    )
    contact_drift: float = param(5.5, "CUSUM drift of the contact evidence.", low=0)
    contact_noise_gain: float = param(
        1.0, "Contact evidence is divided by 1 + this x the legs' median contact anomaly.", low=0
    )
    fine_window: float = param(
        1.5,
        "MCs the fine anomaly is averaged over (the coarse one: one MC).",
        low=0.1,
        high=RING_MCS,
    )
    contact_window: float = param(
        2.0, "MCs the contact anomaly is averaged over.", low=0.1, high=RING_MCS
    )
    startup: float = param(
        1.0, "MCs from the start of a walk (from rest) whose evidence is not accumulated.", low=0
    )
    min_window: float = param(
        0.25, "Shortest evidence window (MCs) the alarmed leg's signature is read from.", low=0
    )

    def __post_init__(self) -> None:
        check_ranges(self)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def floors(self) -> np.ndarray:
        t = self.floor_tilt
        a = self.floor_angle
        return np.array([self.floor_contact, self.floor_torque, a, a, a, t, t])

    def windows(self) -> np.ndarray:
        """(D,) the iterations each detector averages its anomaly over: coarse one MC (a lost
        leg's latency), fine and contact their windows."""
        mcs = (1.0, self.fine_window, self.contact_window)
        return np.array([max(1, round(m * ITERATIONS_PER_MC)) for m in mcs])

    def fine_floors(self) -> np.ndarray:
        a = self.fine_floor_angle
        t = self.floor_tilt
        return np.array([self.floor_contact, self.floor_torque, a, a, a, t, t])


@dataclass(frozen=True)
class Diagnosis:
    """What the diagnoser says after one iteration."""

    iteration: int
    alarm: bool
    legs: tuple[int, ...]  # the diagnosed leg (empty: none)
    kind: str | None  # lost, weak, slow, short, locked, free
    joint: str | None  # for locked and free
    severity: float | None  # the fraction F (weak, slow, short) or the locked angle
    confidence: float  # in [0, 1]
    evidence: tuple[float, ...]  # the six CUSUMs
    alarm_iteration: int | None  # the iteration the alarm was raised

    @property
    def spec(self) -> str:
        """The diagnosed damage as a damage spec ('intact' without an alarm)."""
        if not self.alarm or not self.legs or self.kind is None:
            return "intact"
        leg = self.legs[0]
        if self.kind == "lost":
            return f"lost:{leg}"
        if self.kind == "free":
            return f"free:{leg}.{self.joint}"
        if self.kind == "locked":
            return f"locked:{leg}.{self.joint}={(self.severity or 0.0):.3g}"
        return f"{self.kind}:{leg}={min(max(self.severity or 1.0, 0.2), 1.0):.2g}"

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["legs"] = list(self.legs)
        d["evidence"] = [round(e, 6) for e in self.evidence]
        d["spec"] = self.spec
        return d


@dataclass(frozen=True)
class DiagnoserState:
    """Everything the diagnoser carries from one iteration to the next. Three detectors
    share it (index 0, 1, 2 of ``window``, ``total`` and ``cusum``): the coarse one (angle
    floor ``floor_angle``), the fine one (``fine_floor_angle``) and the contact one (a
    foot that the stance expects on the ground and is not)."""

    phase: PhaseState
    window: np.ndarray  # (RING, D, 6) past anomalies, a ring indexed by iteration mod RING
    total: np.ndarray  # (D, 6) their sums over each detector's window
    cusum: np.ndarray  # (D, 6)
    signature: np.ndarray  # (6, 2, F) feature sums per part over the evidence window
    weight: np.ndarray  # (6, 2) iterations in those sums
    q_sum: np.ndarray  # (6, 3) measured joint angles summed over the evidence window
    q_sq: np.ndarray  # (6, 3) their squares summed
    alarm: Diagnosis | None  # the first alarm (kept)

    @classmethod
    def start(cls) -> DiagnoserState:
        f = len(FEATURES)
        return cls(
            PhaseState.start(),
            np.zeros((RING, DETECTORS, N_LEGS)),
            np.zeros((DETECTORS, N_LEGS)),
            np.zeros((DETECTORS, N_LEGS)),
            np.zeros((N_LEGS, 2, f)),
            np.zeros((N_LEGS, 2)),
            np.zeros((N_LEGS, 3)),
            np.zeros((N_LEGS, 3)),
            None,
        )

    @property
    def evidence(self) -> np.ndarray:
        """(6,) each leg's CUSUM, the largest of the detectors'."""
        return np.asarray(self.cusum.max(axis=0))


def residuals(
    params: DiagnoserParams, templates: tpl.Templates, obs: Observation, part, u
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(6, C) standardised residuals of one observation (coarse and fine floors), the
    templates' means and the signs of the intact channels' slopes along the step phase."""
    swing = obs.swing if math.isfinite(obs.swing) else math.pi
    mean, spread = templates.expected(swing, part, u)
    x = tpl.channels(obs) - mean
    z = np.nan_to_num(x / np.maximum(spread, params.floors()), nan=0.0)
    fine = np.nan_to_num(x / np.maximum(spread, params.fine_floors()), nan=0.0)
    return z, fine, mean, np.sign(templates.slope(swing, part, u))


def anomaly(params: DiagnoserParams, z: np.ndarray) -> np.ndarray:
    """(6,) each leg's anomaly in one iteration: its weighted clipped z² over its own
    channels."""
    z2 = np.minimum(z[:, LOCAL] ** 2, params.clip**2)
    w = np.ones(len(LOCAL))
    w[1] = params.weight_torque
    return np.asarray(z2 @ w)


def contrast(mean_anomaly: np.ndarray, noise_gain: float = 0.0) -> np.ndarray:
    """(6,) a leg's evidence: its anomaly averaged over the last MC less the larger of the
    legs' median and its mirror leg's (a ground or load change strikes both sides alike),
    divided by 1 + ``noise_gain`` x that median (the ground's noise floor: on a ground
    where every leg strays, one leg's excess counts for less)."""
    median = np.median(mean_anomaly)
    excess = mean_anomaly - np.maximum(median, mean_anomaly[list(MIRROR)])
    return np.asarray(excess / (1.0 + noise_gain * max(median, 0.0)))


def features(z: np.ndarray, fine: np.ndarray, mean: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """(6, F) the signed residuals a signature averages: contact, load towards the intact
    torque's sign, |joint deviations|, roll towards the leg's side, pitch towards its row;
    the fine joint residuals towards the intact motion (lag) and the CF one against the
    intact torque (sag)."""
    load = z[:, 1] * np.sign(mean[:, 1])
    row_sign = np.where(ROW == 0, 1.0, np.where(ROW == 2, -1.0, 0.0))
    lag = fine[:, 2:5] * slope[:, 2:5]
    sag = -fine[:, 3] * np.sign(mean[:, 1])
    return np.column_stack(
        [z[:, 0], load, np.abs(z[:, 2:5]), z[:, 5] * SIDE, z[:, 6] * row_sign, lag, sag]
    )


def step(
    params: DiagnoserParams,
    templates: tpl.Templates,
    signatures: Any,
    state: DiagnoserState,
    obs: Observation,
) -> tuple[DiagnoserState, Diagnosis]:
    """One control iteration: the new state and the diagnosis in force after it.

    ``signatures`` classifies a signature (``signatures.Signatures``)."""
    k = state.phase.k
    phase, part, u = step_phase(state.phase, obs)
    z, fine, mean, slope = residuals(params, templates, obs, part, u)
    if k >= params.startup * ITERATIONS_PER_MC:
        missing = np.where(part == 1, mean[:, 0] - obs.contact, 0.0)  # stance foot not down
        a = np.stack([anomaly(params, z), anomaly(params, fine), params.contact_weight * missing])
    else:
        a = np.zeros((DETECTORS, N_LEGS))
    widths = params.windows()
    window = state.window.copy()
    # each detector's sum loses the anomaly that leaves its window (zeros before the start)
    leaving = window[(k - widths) % RING, np.arange(DETECTORS)]
    total = state.total + a - leaving
    window[k % RING] = a
    mean_a = total / widths[:, None]
    evidence = np.stack(
        [
            contrast(mean_a[0], params.noise_gain) - params.drift,
            contrast(mean_a[1], params.fine_noise_gain) - params.fine_drift,
            contrast(mean_a[2], params.contact_noise_gain) - params.contact_drift,
        ]
    )
    cusum = np.maximum(0.0, state.cusum + evidence)
    # the signature averages the features over the evidence window: since the leg's CUSUMs
    # last left zero
    active = (cusum > 0).any(axis=0)
    legs = np.arange(N_LEGS)
    f = np.clip(features(z, fine, mean, slope), -params.clip, params.clip)
    sig = np.where(active[:, None, None], state.signature, 0.0)
    weight = np.where(active[:, None], state.weight, 0.0)
    sig[legs, part] += np.where(active[:, None], f, 0.0)
    weight[legs, part] += active
    q_sum = np.where(active[:, None], state.q_sum, 0.0)
    q_sq = np.where(active[:, None], state.q_sq, 0.0)
    if obs.q is not None:
        q_sum = q_sum + np.where(active[:, None], obs.q, 0.0)
        q_sq = q_sq + np.where(active[:, None], obs.q**2, 0.0)
    new = DiagnoserState(phase, window, total, cusum, sig, weight, q_sum, q_sq, state.alarm)
    alarm = state.alarm
    level = new.evidence
    lead = int(np.argmax(level))
    long_enough = weight[lead].sum() >= params.min_window * ITERATIONS_PER_MC
    if alarm is None and level[lead] > params.threshold and long_enough:
        alarm = classify(params, signatures, new, k)
        new = replace(new, alarm=alarm)
    if alarm is not None:
        return new, replace(alarm, iteration=k, evidence=tuple(level.tolist()))
    return new, Diagnosis(k, False, (), None, None, None, 0.0, tuple(level.tolist()), None)


def classify(params: DiagnoserParams, signatures: Any, state: DiagnoserState, k: int) -> Diagnosis:
    """The alarm: the leg with the most evidence, its kind, joint, severity, confidence."""
    level = state.evidence
    leg = int(np.argmax(level))
    share = float(level[leg] / max(level.sum(), 1e-12))
    vector = signature_vector(state, leg)
    q_mean = state.q_sum[leg] / max(float(state.weight[leg].sum()), 1.0)
    kind, joint, severity, p = signatures.classify(vector, q_mean)
    return Diagnosis(k, True, (leg,), kind, joint, severity, share * p, (), k)


def signature_vector(state: DiagnoserState, leg: int) -> np.ndarray:
    """The leg's signature as one vector (swing features, then stance features, then the
    joints' spreads): the mean features over its evidence window, NaN for a part the window
    has not seen (and for the spreads of a log without joint angles)."""
    n = state.weight[leg][:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, state.signature[leg] / np.maximum(n, 1), np.nan)
    total = float(state.weight[leg].sum())
    spread = np.full(len(SPREAD_FEATURES), np.nan)
    if total > 1 and state.q_sq[leg].any():
        var = state.q_sq[leg] / total - (state.q_sum[leg] / total) ** 2
        spread = np.log10(np.sqrt(np.maximum(var, 0.0)) + SPREAD_FLOOR)
    return np.concatenate([mean.reshape(-1), spread])
