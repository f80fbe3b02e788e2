"""The reward that scores a gait (thesis 5.4), one function per term.

Per control iteration k (the body moved from p_k to p_{k+1} during it):

* r1 forward speed signed by heading alignment  <o_k, v_k>            (eq. 35)
* r2 acceleration magnitude                      |v_k - v_{k-1}|       (eqs. 32, 36)
* r3 effort                                      sum_functional |tau_cf|  (eq. 37)
* r4 heading change                              |o_{k+1} - o_k|       (eq. 38)
* r5 unwanted displacement                       |v_k . lateral_k| + |v_k,z|  (eq. 39)

with v_k = p_{k+1} - p_k in metres per iteration, o the unit forward vector of the body on the
ground plane and lateral its left-pointing normal. r(k) = sum alpha_j beta_j r_j(k) (eq. 33),
r_GP = mean over the last MC of a 5-MC window of the cumulative sum of r over the window
(eqs. 40-42).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from itertools import compress
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.model import ITERATIONS_PER_MC
from hexagait.sim.recording import Recording, heading

#: What each term measures, in the order r1..r5 (the keys of ``reward_terms`` in the JSON).
TERM_NAMES = ("forward", "acceleration", "effort", "heading", "unwanted")
#: Their columns in the study's results.csv.
TERM_COLUMNS = tuple(f"r_gp_{name}" for name in TERM_NAMES)
#: Their columns in a run's log: raw per iteration (r_j of eq. 33) and weighted (α_jβ_j r_j).
RAW_COLUMNS = tuple(f"r_{name}" for name in TERM_NAMES)
WEIGHTED_COLUMNS = tuple(f"w_{name}" for name in TERM_NAMES)
ALPHA = (5.0, -0.2, -0.5, -1.0, -0.5)
THESIS_BETA = (1e2, 1e1, 1e0, 1e1, 1e3)
#: Normalisers derived by ``hexagait calibrate`` for our model (docs/deviations.md).
CALIBRATED_BETA = (1e3, 1e4, 1e-1, 1e3, 1e3)


@dataclass(frozen=True)
class RewardWeights:
    alpha: tuple[float, ...] = ALPHA
    beta: tuple[float, ...] = CALIBRATED_BETA
    name: str = "calibrated"

    @property
    def weights(self) -> np.ndarray:
        return np.asarray(self.alpha) * np.asarray(self.beta)

    def as_dict(self) -> dict:
        return {"alpha": list(self.alpha), "beta": list(self.beta), "name": self.name}


THESIS_WEIGHTS = RewardWeights(beta=THESIS_BETA, name="thesis")
CALIBRATED_WEIGHTS = RewardWeights()


def load_weights(spec: str | None) -> RewardWeights:
    """'calibrated' (default), 'thesis', or a JSON file written by ``hexagait calibrate``."""
    if spec in (None, "", "calibrated"):
        return CALIBRATED_WEIGHTS
    if spec == "thesis":
        return THESIS_WEIGHTS
    path = Path(spec)
    try:
        data = json.loads(path.read_bytes())
        if not isinstance(data, dict):
            raise TypeError("expected a JSON object with beta (and alpha)")
        beta = _five(data["beta"], "beta")
        alpha = _five(data.get("alpha", list(ALPHA)), "alpha")
    except KeyError as e:
        raise ValueError(f"cannot read reward weights from {spec}: no {e}") from None
    except (OSError, ValueError, TypeError, RecursionError) as e:
        msg = str(e).splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"cannot read reward weights from {spec}: {msg}") from None
    return RewardWeights(alpha=alpha, beta=beta, name=str(path))


def _five(values: Any, name: str) -> tuple[float, ...]:
    """Five finite numbers (a weights file's alpha or beta)."""
    ok = isinstance(values, list) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in values
    )
    if not ok or len(values) != 5:
        raise ValueError(f"{name} needs five numbers")
    try:
        out = tuple(float(v) for v in values)
    except OverflowError:
        raise ValueError(f"{name} holds a number too large for a float") from None
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} needs finite numbers")
    return out


# -- kinematics shared by the terms ---------------------------------------------------------
def velocities(position: np.ndarray) -> np.ndarray:
    """v_k = p_{k+1} - p_k, shape (n, 3) for n + 1 positions."""
    return np.diff(position, axis=0)


def r1_forward(v: np.ndarray, o: np.ndarray) -> np.ndarray:
    """Forward displacement: <o, v/|v|> |v| = <o, v> on the ground plane (eq. 35)."""
    return np.einsum("ij,ij->i", o[:-1], v[:, :2])


def r2_acceleration(v: np.ndarray, v_before: np.ndarray | None = None) -> np.ndarray:
    """|v_k - v_{k-1}|; ``v_before`` is the velocity of the iteration before the first one."""
    prev = np.concatenate([v[:1] if v_before is None else v_before[None], v[:-1]])
    return np.linalg.norm(v - prev, axis=1)


def r3_effort(cf_torque: np.ndarray, functional: np.ndarray) -> np.ndarray:
    """Sum of |CF torque| over functional legs (eq. 37)."""
    return np.sum(np.abs(cf_torque) * functional, axis=1)


def r4_heading_change(o: np.ndarray) -> np.ndarray:
    """|o_{k+1} - o_k| (eq. 38)."""
    return np.linalg.norm(np.diff(o, axis=0), axis=1)


def r5_unwanted(v: np.ndarray, o: np.ndarray) -> np.ndarray:
    """|sideways| + |vertical| displacement in the body frame (eq. 39)."""
    lateral = np.stack([-o[:-1, 1], o[:-1, 0]], axis=1)
    return np.abs(np.einsum("ij,ij->i", lateral, v[:, :2])) + np.abs(v[:, 2])


def reward_terms(
    rec: Recording, functional: np.ndarray, v_before: np.ndarray | None = None
) -> np.ndarray:
    """All five raw terms per iteration, shape (n, 5).

    ``functional`` is (n, 6) or (6,) bool; ``v_before`` the velocity of the iteration just
    before ``rec`` starts (when ``rec`` is a window cut out of a longer run).
    """
    v = velocities(rec.position)
    o = heading(rec.quaternion)
    functional = np.broadcast_to(functional, rec.cf_torque.shape)
    return np.stack(
        [
            r1_forward(v, o),
            r2_acceleration(v, v_before),
            r3_effort(rec.cf_torque, functional),
            r4_heading_change(o),
            r5_unwanted(v, o),
        ],
        axis=1,
    )


def weighted_terms(terms: np.ndarray, weights: RewardWeights) -> np.ndarray:
    """alpha_j beta_j r_j per iteration; the reward r(k) is their sum along axis 1."""
    return terms * weights.weights


def total_reward(weighted: np.ndarray) -> np.ndarray:
    """r(k) = <r(k) | alpha beta> (eq. 33) from the weighted terms.

    Summed left to right, so the same sum over a log's weighted columns reproduces it exactly.
    """
    total = weighted[:, 0].copy()
    for j in range(1, weighted.shape[1]):
        total = total + weighted[:, j]
    return total


def r_gp(reward: np.ndarray, mc: int = ITERATIONS_PER_MC, cycles: int = 5) -> float:
    """Mean over the last MC of the cumulative reward of the final ``cycles``-MC window.

    ``reward`` must hold at least ``cycles`` MCs; only its last ``cycles`` MCs count.
    """
    window = np.asarray(reward)[-cycles * mc :]
    if len(window) < cycles * mc:
        raise ValueError(f"r_GP needs {cycles} full MCs ({cycles * mc} iterations)")
    return float(np.mean(np.cumsum(window)[-mc:]))


def term_contributions(
    weighted: np.ndarray, mc: int = ITERATIONS_PER_MC, cycles: int = 5
) -> dict[str, float]:
    """Each term's share of r_GP: :func:`r_gp` applied to that weighted term alone.

    r_GP is linear in the reward, so the five shares add up to r_GP (to rounding). Keys are
    :data:`TERM_NAMES`; ``weighted`` is (n, 5), alpha_j beta_j r_j per iteration.
    """
    weighted = np.asarray(weighted, dtype=float)
    return {name: r_gp(weighted[:, j], mc, cycles) for j, name in enumerate(TERM_NAMES)}


def _unit_heading(q: Any) -> tuple[float, float]:
    """``heading`` of one (x, y, z, w) quaternion."""
    x, y, z, w = q
    fx = 1.0 - 2.0 * (y * y + z * z)
    fy = 2.0 * (x * y + w * z)
    norm = math.hypot(fx, fy)
    if not norm > 1e-12:
        norm = 1.0
    return fx / norm, fy / norm


def step_terms(
    p0: Any,
    p1: Any,
    q0: Any,
    q1: Any,
    cf_torque: Any,
    functional: Any,
    v_before: Any = None,
) -> tuple[float, float, float, float, float]:
    """The five raw terms of one iteration, from its start and end pose (``p0``, ``q0``;
    ``p1``, ``q1``), its six CF torques and which legs are functional; ``v_before`` is the
    previous iteration's displacement (None: the first iteration, r2 = 0).

    The same numbers as a row of :func:`reward_terms` (to rounding), in plain floats: a
    Gymnasium step scores one iteration, where NumPy's per-call cost would dominate (the
    array terms of one iteration cost several times the whole step's Python)."""
    v0, v1, v2 = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
    ox, oy = _unit_heading(q0)
    nx, ny = _unit_heading(q1)
    if v_before is None:
        acceleration = 0.0
    else:
        d0, d1, d2 = v0 - v_before[0], v1 - v_before[1], v2 - v_before[2]
        acceleration = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    # Python's sum (compensated from 3.12 on): NumPy's row sum to rounding, as every term is
    effort = sum(map(abs, compress(cf_torque, functional)), 0.0)
    return (
        ox * v0 + oy * v1,
        acceleration,
        effort,
        math.sqrt((nx - ox) ** 2 + (ny - oy) ** 2),
        abs(-oy * v0 + ox * v1) + abs(v2),
    )
