"""**The** format of an IT&E adaptation's files: trials.csv (one row per trial) and ite.json
(summary, history, configuration, setup, versions), the writer and a trial's row."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import STATUS_CODES, logs
from hexagait.model import N_LEGS
from hexagait.sim import Setup, environment

TRIALS_CSV = "trials.csv"
SIDECAR = "ite.json"
FORMAT = "hexagait-ite/1"


def trial_row(
    j: int,
    cell: int,
    duty: Sequence[float],
    prior: float,
    predicted: float,
    sigma: float,
    out: Any,
) -> dict[str, Any]:
    """A trials.csv row but its trial, best and max_predicted (``mboa_run.run_ite`` adds them)."""
    return {
        "trial": 0,
        "map_row": j,
        "cell": cell,
        **{f"duty{k}": float(duty[k]) for k in range(N_LEGS)},
        "prior": float(prior),
        "predicted": float(predicted),
        "sigma": float(sigma),
        "r_gp": None if out.r_gp is None else float(out.r_gp),
        "speed": None if out.speed is None else float(out.speed),
        "status": out.status,
    }


TRIAL_COLUMNS = (
    ("trial", "map_row", "cell")
    + tuple(f"duty{k}" for k in range(N_LEGS))
    + ("prior", "predicted", "sigma", "r_gp", "speed", "status", "best_r_gp", "max_predicted")
)


def write_ite(
    out: Path,
    summary: dict[str, Any],
    history: list[dict[str, Any]],
    config: dict[str, Any],
    setup: Setup,
    columns: Sequence[str] = TRIAL_COLUMNS,
) -> dict[str, Path]:
    """``trials.csv`` (one row per trial; NaN for a failed trial's r_GP and speed; status as
    ``STATUS_CODES``) and ``ite.json`` (summary, history, configuration, Setup, versions).
    ``columns``: trials.csv's (a prior set of several maps adds ``prior_map``)."""
    out = logs.ensure_dir(out)
    cols = {}
    for c in columns:
        vals = [h[c] for h in history]
        if c == "status":
            vals = [STATUS_CODES.get(v, 3) for v in vals]
        cols[c] = np.array([math.nan if v is None else v for v in vals], dtype=float)
    csv_path = logs.write_columns(out / TRIALS_CSV, cols)
    json_path = logs.write_sidecar(
        out / SIDECAR,
        FORMAT,
        summary=summary,
        history=history,
        config={"command": "ite", **config},
        setup=setup.as_dict(),
        environment=environment(setup.sim.engine),
        status_codes=STATUS_CODES,
        files={"trials": TRIALS_CSV},
    )
    return {"csv": csv_path, "json": json_path}
