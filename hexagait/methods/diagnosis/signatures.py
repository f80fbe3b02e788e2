"""What each kind of damage looks like to the diagnoser: signature centroids, learned.

A signature (``diagnoser.signature_vector``) is side- and row-normalised, so centroids
learned on the left legs 0, 4, 2 (``TUNE_LEGS``) apply to their mirror legs 1, 5, 3 as
they are. ``learn`` walks the tripod, strikes each training damage at a seeded instant of
MC 3, runs the diagnoser, and takes the damaged leg's signature when the alarm is raised
(or one MC after the strike when it is not). The kind is the
nearest centroid in units of the pooled within-kind spread (a locked or free joint has one
centroid per joint, which names the joint); the severity of weak, slow and short a ridge
regression on the signature; a locked joint's angle its measured mean.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.methods.diagnosis import diagnoser as dg
from hexagait.methods.diagnosis import templates as tpl
from hexagait.methods.diagnosis.episodes import untold_walk
from hexagait.methods.diagnosis.observation import observations
from hexagait.model import (
    FRACTION_KINDS,
    ITERATIONS_PER_MC,
    JOINTS,
    KINDS,
    LOCK_RANGE,
    TRIPOD,
    Damage,
)
from hexagait.sim import Setup, log_columns

PATH = Path(__file__).with_name("signatures.json")
#: The legs the diagnoser is tuned on; their mirror legs are held out.
TUNE_LEGS = (0, 4, 2)
#: The training damages of a leg J (``{J}`` is replaced).
TRAINING = (
    "lost:{J}",
    "weak:{J}=0.3",
    "weak:{J}=0.5",
    "weak:{J}=0.7",
    "slow:{J}=0.3",
    "slow:{J}=0.5",
    "slow:{J}=0.7",
    "short:{J}=0.4",
    "short:{J}=0.6",
    "short:{J}=0.8",
    "locked:{J}.bc=0.3",
    "locked:{J}.cf=0.0",
    "locked:{J}.cf=0.6",
    "locked:{J}.ft=-0.6",
    "free:{J}.bc",
    "free:{J}.cf",
    "free:{J}.ft",
)
#: MCs of a training walk; the strike falls in MC 3 (index 2), at ONSETS instants.
WALK_CYCLES = 5
ONSETS = 2
#: A training damage that raises no alarm gives its signature this many MCs after the strike
#: (after the start-up MC for a shortened leg): the longest detector window
#: (``DiagnoserParams.contact_window``), so that its evidence window is as long as an alarmed
#: one's can be.
SAMPLE_AFTER_MCS = 2
RIDGE = 1.0
N_F = len(dg.FEATURES)


@dataclass(frozen=True)
class Signatures:
    """Kind centroids, the within-kind spread, severity regressions."""

    kinds: tuple[str, ...]  # labels: a kind, or kind.joint for locked and free
    centroids: np.ndarray  # (K, 2F)
    scale: np.ndarray  # (2F,)
    severity: dict[str, np.ndarray]  # kind -> (2F + 1,) ridge coefficients (last: intercept)

    def classify(
        self, vector: np.ndarray, q_mean: np.ndarray
    ) -> tuple[str, str | None, float | None, float]:
        """(kind, joint, severity, confidence) of one signature."""
        seen = np.isfinite(vector)
        diff = (vector[seen] - self.centroids[:, seen]) / self.scale[seen]
        d2 = np.nan_to_num(diff, nan=0.0) ** 2
        d2 = d2.sum(axis=1)
        best = int(np.argmin(d2))
        w = np.exp(-0.5 * (d2 - d2[best]) / max(int(seen.sum()), 1))
        p = float(w[best] / w.sum())
        label = self.kinds[best]
        kind, _, joint_name = label.partition(".")
        joint = joint_name or None
        severity = None
        if kind == "locked" and joint is not None:
            angle = float(q_mean[JOINTS.index(joint)])
            severity = float(np.clip(angle, -LOCK_RANGE, LOCK_RANGE))
        elif kind in self.severity:
            coef = self.severity[kind]
            x = np.where(np.isfinite(vector), vector, self.centroids[best])
            severity = float(np.clip(np.nan_to_num(x) @ coef[:-1] + coef[-1], 0.2, 1.0))
        return kind, joint, severity, p

    def as_dict(self) -> dict[str, Any]:
        return {
            "features": list(dg.FEATURES) + list(dg.SPREAD_FEATURES),
            "kinds": list(self.kinds),
            "centroids": np.round(self.centroids, 6).tolist(),
            "scale": np.round(self.scale, 6).tolist(),
            "severity": {k: np.round(v, 6).tolist() for k, v in self.severity.items()},
        }


class Unclassified:
    """A classifier that names no kind (while signatures are being learned)."""

    def classify(self, vector, q_mean):  # noqa: ANN001, ANN201
        return None, None, None, 1.0


def fit(samples: list[tuple[str, float | None, np.ndarray]]) -> Signatures:
    """Centroids, spread and severity regressions from (label, severity, signature) samples:
    one centroid per label (a locked or free joint is its own: each joint looks different)."""
    present = {s[0] for s in samples}
    kinds = tuple(
        label
        for kind in KINDS
        for label in [kind, *(f"{kind}.{j}" for j in JOINTS)]
        if label in present
    )
    x = np.array([s[2] for s in samples])
    labels = np.array([s[0] for s in samples])
    centroids = np.array([np.nanmean(x[labels == k], axis=0) for k in kinds])
    centroids = np.nan_to_num(centroids)
    within = np.concatenate([x[labels == k] - centroids[i] for i, k in enumerate(kinds)])
    scale = np.maximum(np.nan_to_num(np.nanstd(within, axis=0), nan=1.0), 0.05)
    x = np.where(np.isfinite(x), x, centroids[[kinds.index(k) for k in labels]])
    severity = {}
    for kind in FRACTION_KINDS:
        rows = [i for i, s in enumerate(samples) if s[0] == kind and s[1] is not None]
        if len(rows) < 2:
            continue
        a = x[rows] / scale
        y = np.array([samples[i][1] for i in rows], dtype=float)
        a1 = np.column_stack([a, np.ones(len(a))])
        reg = RIDGE * np.eye(a1.shape[1])
        reg[-1, -1] = 0.0
        coef = np.linalg.solve(a1.T @ a1 + reg, a1.T @ y)
        severity[kind] = np.concatenate([coef[:-1] / scale, coef[-1:]])
    return Signatures(kinds, centroids, scale, severity)


def strike_iteration(rng: np.random.Generator) -> int:
    """A uniformly random iteration of MC 3 (the adapt protocol's instant)."""
    return 2 * ITERATIONS_PER_MC + int(rng.integers(ITERATIONS_PER_MC))


def training_samples(
    setup: Setup | None = None,
    params: dg.DiagnoserParams | None = None,
    templates: tpl.Templates | None = None,
    legs: tuple[int, ...] = TUNE_LEGS,
) -> list[tuple[str, float | None, np.ndarray]]:
    """(label, severity, signature) of every training damage on ``legs`` (deterministic);
    the label is the kind, with the joint for locked and free ('locked.cf')."""
    setup = setup or Setup()
    params = params or dg.DiagnoserParams()
    templates = templates or tpl.load()
    rng = np.random.default_rng(31)
    samples = []
    start = int(params.startup * ITERATIONS_PER_MC)
    for leg, form, onset in itertools.product(legs, TRAINING, range(ONSETS)):
        damage = Damage.parse([form.replace("{J}", str(leg))])
        injury = damage.injuries[0]
        at = 0 if injury.kind == "short" else strike_iteration(rng)
        if injury.kind == "short" and onset > 0:
            continue  # from the start: one onset only
        result = untold_walk(TRIPOD, damage, at, WALK_CYCLES, setup)
        obs = observations(log_columns(result, setup.sim.control_dt))
        state = dg.DiagnoserState.start()
        taken = None
        for k, o in enumerate(obs):
            state, d = dg.step(params, templates, Unclassified(), state, o)
            if d.alarm or k == max(at, start) + SAMPLE_AFTER_MCS * ITERATIONS_PER_MC:
                # the damaged leg's signature when the alarm is raised (on any leg)
                taken = dg.signature_vector(state, leg)
                break
        if taken is None or not np.isfinite(taken).any():
            continue
        value = injury.value if injury.kind in FRACTION_KINDS else None
        label = injury.kind if injury.joint is None else f"{injury.kind}.{injury.joint}"
        samples.append((label, value, taken))
    return samples


def learn(setup: Setup | None = None) -> Signatures:
    return fit(training_samples(setup))


def save(signatures: Signatures, path: Path = PATH) -> Path:
    """Write the shipped data file (compact JSON, six decimals)."""
    return logs.write_text(path, json.dumps(signatures.as_dict(), separators=(",", ":")) + "\n")


def from_dict(data: dict[str, Any]) -> Signatures:
    if data.get("features") != list(dg.FEATURES) + list(dg.SPREAD_FEATURES):
        raise ValueError("signatures: another feature layout")
    return Signatures(
        tuple(data["kinds"]),
        np.array(data["centroids"], float),
        np.array(data["scale"], float),
        {k: np.array(v, float) for k, v in data["severity"].items()},
    )


def load(path: Path = PATH) -> Signatures:
    return from_dict(logs.read_json(path, "diagnosis signatures file"))
