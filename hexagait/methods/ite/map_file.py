"""The behaviour map's files, writer and reader: the one owner of their format.

* ``map.csv``: one row per elite, ordered by cell (``MAP_COLUMNS``, docs/ite.md): the flat
  ``GridArchive`` index, the decoded gait, the six duty factors, r_GP and speed;
* ``map.json``: the sidecar (``FORMAT``; summary, configuration, Setup, versions, progress);
* ``centroids.csv`` (a cvt map's, once its archive exists): one row per cell, ``d0``..``d5``,
  the cell's centroid in duty factors (row k is cell k of ``map.csv``).

``read_map`` gives a :class:`BehaviourMap`, what ``ite`` and the study walk on the damaged
robot; ``map_columns`` turns an archive's elites into ``map.csv``'s columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.methods.ite.genome import Gait, decode
from hexagait.model import N_LEGS, GaitRhythm

MAP_CSV = "map.csv"
CENTROIDS_CSV = "centroids.csv"
SIDECAR = "map.json"
FORMAT = "hexagait-map/1"

MAP_COLUMNS = (
    ("cell",)
    + tuple(f"phi{leg}" for leg in range(N_LEGS))
    + ("swing",)
    + tuple(f"stride{leg}" for leg in range(N_LEGS))
    + tuple(f"lift{leg}" for leg in range(N_LEGS))
    + tuple(f"duty{leg}" for leg in range(N_LEGS))
    + ("r_gp", "speed")
)


@dataclass(frozen=True)
class BehaviourMap:
    """The elites of a map, ordered by cell (``read_map``)."""

    cell: np.ndarray  # (N,) flat GridArchive index
    genome: str
    gaits: tuple[Gait, ...]
    duty: np.ndarray  # (N, 6)
    r_gp: np.ndarray  # (N,)
    speed: np.ndarray  # (N,)
    config: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.cell)

    @property
    def best(self) -> int:
        """Index of the elite with the highest r_GP (the first of equals)."""
        return int(np.argmax(self.r_gp))


# -- the file format --------------------------------------------------------------------------
def write_map(
    out: Path,
    columns: dict[str, np.ndarray],
    sidecar: dict[str, Any],
    centroids: np.ndarray | None = None,
) -> None:
    """``map.csv`` and ``map.json`` (the sidecar) into ``out``; ``centroids.csv`` too when
    there are centroids."""
    if centroids is not None:
        c = np.asarray(centroids, dtype=float)
        logs.write_columns(Path(out) / CENTROIDS_CSV, {f"d{k}": c[:, k] for k in range(N_LEGS)})
    logs.write_columns(Path(out) / MAP_CSV, columns)
    logs.write_sidecar(Path(out) / SIDECAR, FORMAT, **sidecar)


def read_map(path: Path) -> BehaviourMap:
    """A map from ``map.csv`` (or its directory); the sidecar beside it gives the genome."""
    path = Path(path)
    if path.is_dir():
        path = path / MAP_CSV
    cols = logs.read_columns(path)
    missing = [c for c in MAP_COLUMNS if c not in cols]
    if missing:
        raise ValueError(f"{path}: not a hexagait map (missing columns {', '.join(missing)})")
    if not len(cols["cell"]):
        raise ValueError(f"{path}: the map holds no elite")
    config: dict[str, Any] = {}
    side = path.with_name(SIDECAR)
    if side.exists():
        try:
            config = logs.read_sidecar(side, FORMAT, "map sidecar").get("config", {})
        except ValueError:
            config = {}
    genome = config.get("map", {}).get("genome", "unknown")
    gaits = []
    for j in range(len(cols["cell"])):
        rhythm = GaitRhythm(
            tuple(cols[f"phi{k}"][j] for k in range(N_LEGS)), cols["swing"][j], "map"
        )
        stride = tuple(cols[f"stride{k}"][j] for k in range(N_LEGS))
        lift = tuple(cols[f"lift{k}"][j] for k in range(N_LEGS))
        gaits.append(Gait(rhythm, stride, lift))
    return BehaviourMap(
        cell=cols["cell"].astype(int),
        genome=genome,
        gaits=tuple(gaits),
        duty=np.column_stack([cols[f"duty{k}"] for k in range(N_LEGS)]),
        r_gp=cols["r_gp"],
        speed=cols["speed"],
        config=config,
    )


def map_columns(
    index: np.ndarray,
    solution: np.ndarray,
    measures: np.ndarray,
    objective: np.ndarray,
    speed: np.ndarray,
    genome: str,
) -> dict[str, np.ndarray]:
    """An archive's elites (one row each, any order) as ``map.csv`` columns, ordered by cell."""
    order = np.argsort(index, kind="stable")
    cols: dict[str, list[float]] = {c: [] for c in MAP_COLUMNS}
    for j in order:
        g = decode(solution[j], genome)
        row = [float(index[j]), *g.rhythm.phases, g.rhythm.swing, *g.stride, *g.lift]
        row += [*measures[j], objective[j], speed[j]]
        for c, v in zip(MAP_COLUMNS, row, strict=True):
            cols[c].append(float(v))
    return {c: np.array(v, dtype=float) for c, v in cols.items()}
