"""What the intact robot senses, per leg and step phase: the diagnoser's expectation.

A template is, for each reference gait (wave, ripple, tripod: swing durations P/6, P/3,
P/2), each leg, each part of its step (swing, stance) and each of ``BINS`` bins of the step
phase (``observation.step_phase``), the mean and the spread of every channel the robot
senses: foot contact, CF torque, the three joint angles, body roll and pitch. A rhythm
between two reference gaits is expected to sense the linear interpolation of the two by
swing duration. Learned once, deterministically, from intact walks of the reference gaits
(``learn``) and shipped as ``templates.json`` (``make diagnosis-learn`` rewrites it and the
signatures).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.methods.diagnosis.observation import Observation, PhaseState, step_phase
from hexagait.model import ITERATIONS_PER_MC, N_LEGS, REFERENCE_GAITS, fixed_rhythm
from hexagait.sim import Setup, log_columns, play, score

#: Step-phase bins per part.
BINS = 20
CHANNELS = ("contact", "tau_cf", "q_bc", "q_cf", "q_ft", "roll", "pitch")
#: The reference gaits the templates are learned from, by increasing swing duration.
GAITS = ("wave", "ripple", "tripod")
#: MCs walked per gait, and the first ones left out (the start-up from rest).
LEARN_CYCLES = 10
SKIP_CYCLES = 2
PATH = Path(__file__).with_name("templates.json")
NOMINAL = "nominal"
#: Ground frictions whose walks widen the spread (the study tests on 0.6 and 1.5, outside).
LEARN_FRICTIONS = (0.8, 1.25)


@dataclass(frozen=True)
class Templates:
    """Mean and spread (gait, leg, part, bin, channel) of intact sensing."""

    swings: np.ndarray  # (G,) the gaits' swing durations, increasing
    mean: np.ndarray  # (G, 6, 2, BINS, C)
    spread: np.ndarray  # (G, 6, 2, BINS, C)

    def expected(
        self, swing: float, part: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mean and spread (6, C) for the legs at (part, u) under swing duration ``swing``."""
        s = float(np.clip(swing, self.swings[0], self.swings[-1]))
        g = int(np.clip(np.searchsorted(self.swings, s) - 1, 0, len(self.swings) - 2))
        w = (s - self.swings[g]) / (self.swings[g + 1] - self.swings[g])
        b = np.minimum((np.asarray(u) * BINS).astype(int), BINS - 1)
        legs = np.arange(N_LEGS)
        lo_m, hi_m = self.mean[g, legs, part, b], self.mean[g + 1, legs, part, b]
        lo_s, hi_s = self.spread[g, legs, part, b], self.spread[g + 1, legs, part, b]
        return (1 - w) * lo_m + w * hi_m, (1 - w) * lo_s + w * hi_s

    def slope(self, swing: float, part: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(6, C) how the expected channels change over one bin of the step phase at
        (part, u): the next bin's mean less this one's (the last bin: less the one before)."""
        b = np.minimum((np.asarray(u) * BINS).astype(int), BINS - 1)
        lo = np.where(b == BINS - 1, b - 1, b)
        ahead, _ = self.expected(swing, part, (lo + 1.5) / BINS)
        here, _ = self.expected(swing, part, (lo + 0.5) / BINS)
        return np.asarray(ahead - here)

    def as_dict(self) -> dict[str, Any]:
        return {
            "bins": BINS,
            "channels": list(CHANNELS),
            "gaits": list(GAITS),
            "swings": self.swings.tolist(),
            "mean": np.round(self.mean, 6).tolist(),
            "spread": np.round(self.spread, 6).tolist(),
        }


def channels(obs: Observation) -> np.ndarray:
    """(6, C) the channels of one observation (joint angles NaN when not sensed)."""
    q = obs.q if obs.q is not None else np.full((N_LEGS, 3), np.nan)
    return np.column_stack(
        [
            obs.contact.astype(float),
            obs.tau_cf,
            q,
            np.full(N_LEGS, obs.roll),
            np.full(N_LEGS, obs.pitch),
        ]
    )


def indexed(observations: list[Observation]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n, 6) parts, (n, 6) bins and (n, 6, C) channels of a sequence of observations."""
    state = PhaseState.start()
    parts, bins, values = [], [], []
    for obs in observations:
        state, part, u = step_phase(state, obs)
        parts.append(part)
        bins.append(np.minimum((u * BINS).astype(int), BINS - 1))
        values.append(channels(obs))
    return np.array(parts), np.array(bins), np.array(values)


def _bin_stats(observations: list[Observation]) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance (6, 2, BINS, C) of one intact walk per leg, part and bin."""
    parts, bins, values = indexed(observations)
    parts, bins, values = (a[SKIP_CYCLES * ITERATIONS_PER_MC :] for a in (parts, bins, values))
    mean = np.zeros((N_LEGS, 2, BINS, len(CHANNELS)))
    var = np.zeros_like(mean)
    for leg in range(N_LEGS):
        for part in (0, 1):
            for b in range(BINS):
                rows = values[(parts[:, leg] == part) & (bins[:, leg] == b), leg]
                if len(rows) == 0:  # an empty bin borrows its neighbour's
                    mean[leg, part, b] = mean[leg, part, max(b - 1, 0)]
                    var[leg, part, b] = var[leg, part, max(b - 1, 0)]
                    continue
                mean[leg, part, b] = rows.mean(axis=0)
                var[leg, part, b] = rows.var(axis=0)
    return mean, var


def fit(walks: dict[str, dict[str, list[Observation]]]) -> Templates:
    """Templates from intact walks: ``walks[condition][gait]``, condition ``NOMINAL`` first.

    The mean is the nominal ground's; the spread also holds how far the other grounds'
    means lie from it (the root mean square over the conditions of the within-bin spread
    and the shift), so that a change of ground alone is not read as damage."""
    mean = np.zeros((len(GAITS), N_LEGS, 2, BINS, len(CHANNELS)))
    spread = np.zeros_like(mean)
    for g, name in enumerate(GAITS):
        stats = [_bin_stats(walks[c][name]) for c in walks]
        nominal = stats[0][0]
        mean[g] = nominal
        spread[g] = np.sqrt(np.mean([v + (m - nominal) ** 2 for m, v in stats], axis=0))
    swings = np.array([REFERENCE_GAITS[name].swing for name in GAITS])
    return Templates(swings, mean, spread)


def intact_walks(setup: Setup) -> dict[str, list[Observation]]:
    """The intact robot walking each reference gait for ``LEARN_CYCLES`` MCs, sensed."""
    from hexagait.methods.diagnosis.observation import observations

    out = {}
    for name in GAITS:
        tr = fixed_rhythm(
            REFERENCE_GAITS[name],
            LEARN_CYCLES * ITERATIONS_PER_MC,
            np.zeros(N_LEGS, bool),
            setup.mapping,
        )
        result = score(tr, play(tr, setup, True), setup)
        out[name] = observations(log_columns(result, setup.sim.control_dt))
    return out


def learn(setup: Setup | None = None) -> Templates:
    """Templates learned from the intact reference gaits under ``setup`` and the grounds of
    ``LEARN_FRICTIONS`` (deterministic)."""
    setup = setup or Setup()
    walks = {NOMINAL: intact_walks(setup)}
    for mu in LEARN_FRICTIONS:
        ground = replace(setup, sim=replace(setup.sim, ground_friction=mu))
        walks[f"friction={mu:g}"] = intact_walks(ground)
    return fit(walks)


def save(templates: Templates, path: Path = PATH) -> Path:
    """Write the shipped data file (compact JSON, six decimals)."""
    return logs.write_text(path, json.dumps(templates.as_dict(), separators=(",", ":")) + "\n")


def from_dict(data: dict[str, Any]) -> Templates:
    if data.get("bins") != BINS or data.get("channels") != list(CHANNELS):
        raise ValueError("templates: another layout (bins or channels differ)")
    return Templates(
        np.array(data["swings"], float),
        np.array(data["mean"], float),
        np.array(data["spread"], float),
    )


def load(path: Path = PATH) -> Templates:
    """The shipped templates (or another file written by ``save``)."""
    return from_dict(logs.read_json(path, "diagnosis templates file"))
