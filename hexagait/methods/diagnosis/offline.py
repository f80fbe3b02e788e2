"""A run log diagnosed after the fact: the online diagnoser stepped over its rows.

``diagnose`` is ``diagnoser.step`` in a loop, so the offline verdict of a log and the online
one of the same walk agree iteration by iteration (a log's floats round-trip exactly).
``read`` checks that a file is a run log and holds every column the diagnoser reads.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.methods.diagnosis import diagnoser as dg
from hexagait.methods.diagnosis import signatures as sigs
from hexagait.methods.diagnosis import templates as tpl
from hexagait.methods.diagnosis.observation import Observation, missing_columns, observations
from hexagait.model import ITERATIONS_PER_MC
from hexagait.sim import LOG_REQUIRED


@dataclass(frozen=True)
class Diagnoser:
    """The diagnoser's parts: its settings, the intact templates, the kinds' signatures."""

    params: dg.DiagnoserParams
    templates: tpl.Templates
    signatures: sigs.Signatures

    @classmethod
    def shipped(cls, params: dg.DiagnoserParams | None = None) -> Diagnoser:
        return cls(params or dg.DiagnoserParams(), tpl.load(), sigs.load())

    def start(self) -> dg.DiagnoserState:
        return dg.DiagnoserState.start()

    def step(
        self, state: dg.DiagnoserState, obs: Observation
    ) -> tuple[dg.DiagnoserState, dg.Diagnosis]:
        return dg.step(self.params, self.templates, self.signatures, state, obs)


def diagnose(
    observed: Sequence[Observation], diagnoser: Diagnoser | None = None
) -> list[dg.Diagnosis]:
    """The diagnosis after every iteration of ``observed``."""
    diagnoser = diagnoser or Diagnoser.shipped()
    state = diagnoser.start()
    out = []
    for obs in observed:
        state, d = diagnoser.step(state, obs)
        out.append(d)
    return out


def read(path: Path) -> dict[str, np.ndarray]:
    """A run log with every column the diagnoser reads; one ValueError line otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    cols = logs.read_columns(path)
    not_log = [c for c in LOG_REQUIRED if c not in cols]
    if not_log:
        raise ValueError(f"{path}: not a hexagait run log (missing columns {', '.join(not_log)})")
    missing = missing_columns(cols)
    if missing:
        raise ValueError(
            f"{path}: the log lacks what the diagnoser reads (missing columns "
            f"{', '.join(missing)}; a fully sensed run writes them)"
        )
    if len(cols["iteration"]) == 0:
        raise ValueError(f"{path}: the log has no iterations")
    return cols


def verdict(
    timeline: Sequence[dg.Diagnosis], columns: Mapping[str, np.ndarray], control_dt: float | None
) -> dict[str, Any]:
    """The final diagnosis, when it was made, and one line per MC (the leg with the most
    evidence and its CUSUM, the alarm in force)."""
    final = timeline[-1]
    time = columns.get("time")
    at = final.alarm_iteration
    when = None
    if at is not None:
        when = float(time[at]) if time is not None else (at + 1) * (control_dt or float("nan"))
    per_mc = []
    for start in range(0, len(timeline), ITERATIONS_PER_MC):
        last = timeline[min(start + ITERATIONS_PER_MC, len(timeline)) - 1]
        ev = np.array(last.evidence)
        per_mc.append(
            {
                "mc": start // ITERATIONS_PER_MC,
                "lead_leg": int(np.argmax(ev)),
                "lead_evidence": float(ev.max()),
                "alarm": last.alarm,
                "spec": last.spec,
            }
        )
    return {
        "alarm": final.alarm,
        "diagnosis": final.spec,
        "legs": list(final.legs),
        "kind": final.kind,
        "joint": final.joint,
        "severity": final.severity,
        "confidence": final.confidence,
        "alarm_iteration": at,
        "alarm_mc": None if at is None else at / ITERATIONS_PER_MC,
        "alarm_time_s": when,
        "iterations": len(timeline),
        "timeline": per_mc,
    }


def diagnose_log(path: Path, diagnoser: Diagnoser | None = None) -> dict[str, Any]:
    """``hexagait diagnose``: a log file's verdict and its timeline."""
    cols = read(path)
    timeline = diagnose(observations(cols), diagnoser)
    return {"log": str(path), **verdict(timeline, cols, None)}
