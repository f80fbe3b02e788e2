"""The study's files: the one owner of their format, for the writer and for every reader.

A study directory (``hexagait experiment`` writes it, ``hexagait plot`` and ``findings`` read
it; docs/architecture.md lists it):

    results.csv                          one row per run (``RESULT_COLUMNS``)
    paths/<method>-<scenario>-run<NN>.csv  each run's scored window (``PATH_COLUMNS``)
    runs/<method>-<scenario>-run<NN>.json  each run's record: seed, identity, row, summary
                                         (an ite run's summary holds its trials: history)
    evolve/<scenario>/individuals.csv    every individual an evolution evaluated
    reference/<gait>.csv                 full logs of the intact tripod, ripple and wave
    experiment.json                      configuration, seeds, setup, versions, wall times

``<scenario>`` is :attr:`Scenario.file_tag` ('leg0', 'leg0+3'; a damage point of the severity
study 'weak4=0.6-keep', its evolutions ``evolve/<scenario>-evo<NN>/``). Readers check
everything before anyone uses it; a damaged file is one ValueError naming it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.methods.evolution import COLUMNS as INDIVIDUAL_FILE_COLUMNS
from hexagait.model import (
    FAILURE_CLASSES,
    ITERATIONS_PER_MC,
    N_LEGS,
    REFERENCE_GAITS,
    THESIS_SCENARIOS,
    Damage,
    Scenario,
)
from hexagait.sim import TERM_COLUMNS, TERM_NAMES
from hexagait.study.methods import (
    BY_TRIALS,
    HYBRID,
    METHODS,
    UPPER_BOUND,
    by_role,
    evolution_bests,
    table_order,
)

FORMAT = "hexagait-study/1"
RESULT_COLUMNS = (
    ("method", "legs", "run", "seed", "r_gp", "status")
    + tuple(f"phi{leg}" for leg in range(N_LEGS))
    + ("swing", "amputation_phase", "adaptation_cycles", "settled", "cycles", "speed", "path")
    + TERM_COLUMNS  # each reward term's contribution to r_GP (reward.term_contributions)
    + ("damage", "policy")  # a damage point's canonical spec and policy; empty otherwise
    + ("trials",)  # trials spent on the damaged robot (study.tasks: what counts as one)
    + ("replicate",)  # evolve: which independent evolution the individual comes from
)
#: The severity study's columns: empty for the thesis's amputation scenarios.
DAMAGE_COLUMNS = ("damage", "policy")
#: Columns holding text; every other column is a number or empty.
TEXT_COLUMNS = ("method", "legs", "status", "path") + DAMAGE_COLUMNS
#: Columns a reader may miss: studies (and run records) written before the reward terms, the
#: damage columns or the trials were recorded; missing damage columns read as empty, missing
#: trials as empty (nan).
OPTIONAL_COLUMNS = TERM_COLUMNS + DAMAGE_COLUMNS + ("trials", "replicate")
#: Columns a run record's row may miss and read as None (records written before ``trials``
#: or ``replicate``).
OPTIONAL_RECORD_COLUMNS = ("trials", "replicate")
#: The row of Table 1, table1_pairs and the findings formed by the best individual of each of
#: a scenario's independent evolutions (``experiment --replicates``): the spread of the upper
#: bound. Not a method of results.csv: ``method_rows`` forms it from the evolve rows.
REPLICATE_BESTS = evolution_bests(by_role(UPPER_BOUND))
#: A path file: the scored window of one run (9 significant digits: sub-micrometre).
PATH_COLUMNS = ("iteration", "mc", "phi_mc", "x", "y", "yaw", "r", "r_cum") + tuple(
    f"sw{leg}" for leg in range(N_LEGS)
)
PATH_FORMAT = "%.9g"
#: What the figures read of a path file, a reference log and an evolution's individuals.
PATH_READ_COLUMNS = ("x", "y", "yaw") + tuple(f"sw{leg}" for leg in range(N_LEGS))
REFERENCE_COLUMNS = ("iteration", "phi_mc", "r", "r_cum")
INDIVIDUAL_COLUMNS = tuple(
    c
    for c in INDIVIDUAL_FILE_COLUMNS
    if c in ("generation", "r_gp", "elite", "failed") or c.startswith("phi")
)


def run_name(method: str, scenario: Scenario, run: int) -> str:
    """A run's file stem: 'adapt-leg0-run07'."""
    return f"{method}-{scenario.file_tag}-run{run:02d}"


def path_file(root: Path, name: str) -> Path:
    return Path(root) / "paths" / f"{name}.csv"


def record_file(root: Path, name: str) -> Path:
    return Path(root) / "runs" / f"{name}.json"


def evolution_dir(root: Path, scenario: Scenario, index: int = 0) -> Path:
    """An evolution's directory; a damage point's evolutions are numbered ('-evo00'), an
    amputation scenario's first is unnumbered ('leg0') and its replicates are not ('leg0-evo01')."""
    numbered = scenario.damage is not None or index > 0
    name = scenario.file_tag + (f"-evo{index:02d}" if numbered else "")
    return Path(root) / "evolve" / name


def reference_file(root: Path, gait: str) -> Path:
    return Path(root) / "reference" / f"{gait}.csv"


class NoData(LookupError):
    """A part of a study that is not there (a figure skips it with a notice)."""


# -- writing ---------------------------------------------------------------------------------
def write_path(root: Path, name: str, columns: Mapping[str, Iterable[float]]) -> Path:
    return logs.write_columns(
        path_file(root, name), {c: np.asarray(columns[c]) for c in PATH_COLUMNS}, fmt=PATH_FORMAT
    )


def as_stored(row: Mapping[str, Any]) -> dict[str, Any]:
    """A row exactly as its record stores it (NumPy scalars become JSON numbers), so that
    results.csv is the same whether a row was just run or read back by a resume."""
    return json.loads(logs.to_json(row))


def write_record(root: Path, name: str, record: Mapping[str, Any]) -> Path:
    return logs.write_json(record_file(root, name), record)


def _cell(v: Any) -> str:
    """Text as it is, missing values empty, floats exact."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


#: results.csv's column of a study whose evolutions searched on other settings than the
#: judge's (``--search-sim``): the evolution's rows' r_GP in the search; absent otherwise.
SEARCH_COLUMN = "search_r_gp"


def write_results(path: Path, rows: Iterable[Mapping[str, Any]]) -> Path:
    """results.csv from the runs' rows (``RESULT_COLUMNS`` order, then ``SEARCH_COLUMN``
    when a row has it)."""
    rows = list(rows)
    columns = RESULT_COLUMNS + ((SEARCH_COLUMN,) if any(SEARCH_COLUMN in r for r in rows) else ())
    with logs.atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell(row.get(c)) for c in columns])
    return path


# -- reading ---------------------------------------------------------------------------------
def read_record(path: Path) -> dict[str, Any]:
    """One run's record (``runs/*.json``), checked; damage raises one ValueError naming it."""
    data = logs.read_json(path, "study run record")
    ok = (
        isinstance(data, dict)
        and isinstance(data.get("seed"), int)
        and not isinstance(data.get("seed"), bool)
        and isinstance(data.get("identity"), dict)
        and isinstance(data.get("row"), dict)
        and isinstance(data.get("summary"), dict)
    )
    if not ok:
        raise ValueError(f"{path}: not a study run record (seed, identity, row or summary)")
    row = data["row"]
    for c in DAMAGE_COLUMNS:  # a record from before the severity study
        row.setdefault(c, "")
    missing = [c for c in RESULT_COLUMNS if c not in row and c not in OPTIONAL_RECORD_COLUMNS]
    if missing:
        raise ValueError(f"{path}: the record's row lacks {', '.join(missing)}")
    for c in OPTIONAL_RECORD_COLUMNS:
        row.setdefault(c, None)
    bad = [
        c
        for c in RESULT_COLUMNS
        if not (row[c] is None or isinstance(row[c], str | int | float))
        or (c in TEXT_COLUMNS and not isinstance(row[c], str))
    ]
    if bad:
        raise ValueError(f"{path}: the record's row holds bad values in {', '.join(bad)}")
    return data


@dataclass(frozen=True)
class Run:
    """One row of results.csv, numbers parsed; a missing value is nan."""

    method: str
    legs: tuple[int, ...]
    run: int
    seed: int
    r_gp: float
    status: str
    phases: np.ndarray  # (6,) aligned swing starts, nan for amputated legs
    swing: float
    amputation_phase: float
    adaptation_cycles: float
    settled: float
    cycles: float
    speed: float
    path: Path | None
    #: (5,) each reward term's contribution to r_GP (TERM_NAMES order); nan when not recorded
    terms: np.ndarray = field(default_factory=lambda: np.full(len(TERM_NAMES), np.nan))
    damage: str = ""  # a damage point's canonical spec; '' for an amputation scenario
    policy: str = ""  # keep or drop with a damage; ''
    #: trials spent on the damaged robot; nan when not recorded
    trials: float = math.nan
    #: evolve: the index of its independent evolution (0: the first, the thesis's; also 0 for
    #: every other method and for files written before the column existed)
    replicate: int = 0

    @property
    def ok(self) -> bool:
        """Scored: the run walked to the end and has an r_GP."""
        return self.status == "ok" and math.isfinite(self.r_gp)

    @property
    def scenario(self) -> Scenario:
        damage = Damage.parse([self.damage]) if self.damage else None
        return Scenario(self.legs, damage, self.policy)


def _number(text: str | None, where: str, column: str) -> float:
    if text is None:
        raise ValueError(f"{where}: the row has no value for column {column}")
    text = text.strip()
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{where}: column {column} holds {text!r}, not a number") from None


def _integer(text: str | None, where: str, column: str) -> int:
    v = _number(text, where, column)
    if not math.isfinite(v) or v != int(v):
        raise ValueError(f"{where}: column {column} holds {text!r}, not an integer")
    return int(v)


def _replicate(text: str | None, where: str) -> int:
    v = _number(text, where, "replicate")
    if math.isnan(v):
        return 0
    if v != int(v) or v < 0:
        raise ValueError(f"{where}: column replicate holds {text!r}, not a replicate index")
    return int(v)


def is_results_header(header: list[str]) -> bool:
    """Whether a CSV claims to be a results.csv (``read_results`` then checks the rest)."""
    return "method" in header and "r_gp" in header and "legs" in header


def read_results(path: Path) -> list[Run]:
    """results.csv, every row checked; paths are resolved against the file's directory."""
    path = Path(path)
    header = logs.read_header(path)
    missing = [c for c in RESULT_COLUMNS if c not in header and c not in OPTIONAL_COLUMNS]
    if missing:
        raise ValueError(f"{path}: not a study's results.csv (missing {', '.join(missing)})")
    has_terms = all(c in header for c in TERM_COLUMNS)
    has_damage = all(c in header for c in DAMAGE_COLUMNS)
    has_trials = "trials" in header
    has_replicate = "replicate" in header
    runs = []
    with logs.csv_rows(path) as reader:  # a binary or malformed file is one error naming it
        lines = list(reader)[1:]
    for line, cells in enumerate(lines, start=2):
        where = f"{path}, line {line}"
        if not cells:  # a blank line, as csv.DictReader skips it
            continue
        if len(cells) > len(header):
            raise ValueError(f"{where}: more values than columns")
        row = dict(zip(header, cells + [None] * (len(header) - len(cells)), strict=True))
        try:
            legs = Scenario.from_tag(row["legs"] or "").lost
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
        phases = np.array([_number(row[f"phi{i}"], where, f"phi{i}") for i in range(N_LEGS)])
        phases[list(legs)] = np.nan
        status = (row["status"] or "").strip()
        if not status:
            raise ValueError(f"{where}: empty status")
        method = (row["method"] or "").strip()
        if not method:
            raise ValueError(f"{where}: empty method")
        rel = (row["path"] or "").strip()
        damage, policy = ((row[c] or "").strip() if has_damage else "" for c in DAMAGE_COLUMNS)
        if damage:
            try:
                scenario = Scenario.damaged(Damage.parse([damage]), policy)
            except ValueError as e:
                raise ValueError(f"{where}: {e}") from None
            if scenario.lost != legs:
                raise ValueError(
                    f"{where}: damage {damage!r} with policy {policy!r} does not give legs "
                    f"{row['legs']!r}"
                )
        elif policy:
            raise ValueError(f"{where}: a policy ({policy!r}) without a damage")
        runs.append(
            Run(
                method=method,
                legs=legs,
                run=_integer(row["run"], where, "run"),
                seed=_integer(row["seed"], where, "seed"),
                r_gp=_number(row["r_gp"], where, "r_gp"),
                status=status,
                phases=phases,
                swing=_number(row["swing"], where, "swing"),
                amputation_phase=_number(row["amputation_phase"], where, "amputation_phase"),
                adaptation_cycles=_number(row["adaptation_cycles"], where, "adaptation_cycles"),
                settled=_number(row["settled"], where, "settled"),
                cycles=_number(row["cycles"], where, "cycles"),
                speed=_number(row["speed"], where, "speed"),
                path=(path.parent / rel) if rel else None,
                terms=np.array(
                    [_number(row[c], where, c) if has_terms else math.nan for c in TERM_COLUMNS]
                ),
                damage=damage,
                policy=policy,
                trials=_number(row["trials"], where, "trials") if has_trials else math.nan,
                replicate=_replicate(row["replicate"] if has_replicate else "", where),
            )
        )
    return runs


def read_trial_history(path: Path) -> np.ndarray:
    """An ite run's r_GP trial by trial (nan: a failed trial), from its record's summary; a
    hybrid run's (``HYBRID``) from trial 0, its rule gait observed at zero trials (nan when
    that entered as a trial) first."""
    summary = read_record(path)["summary"]
    history = summary.get("history")
    zero = [] if "rules" not in summary else [h["r_gp"] for h in summary.get("known", ())] or [None]
    ok = isinstance(history, list) and all(
        isinstance(h, dict)
        and (h.get("r_gp") is None or isinstance(h.get("r_gp"), int | float))
        and not isinstance(h.get("r_gp"), bool)
        for h in history
    )
    if not ok or not (history or zero):
        raise ValueError(f"{path}: an ite run record without its trials (summary.history)")
    values = zero + [h["r_gp"] for h in history]
    return np.array([math.nan if v is None else float(v) for v in values])


def _read_checked(path: Path, columns: tuple[str, ...], what: str) -> dict[str, np.ndarray]:
    cols = logs.read_columns(path)
    missing = [c for c in columns if c not in cols]
    if missing:
        raise ValueError(f"{path}: not {what} (missing columns {', '.join(missing)})")
    return cols


def method_order() -> tuple[str, ...]:
    """Table 1's order of rows: the methods by their registry ``rank``, each evolution's
    replicates' bests (``REPLICATE_BESTS``) right after it."""
    out: list[str] = []
    for name in table_order():
        out += [name, REPLICATE_BESTS] if METHODS[name].evolution else [name]
    return tuple(out)


def method_rows(runs: Iterable[Run], legs: tuple[int, ...]) -> dict[str, list[Run]]:
    """An amputation scenario's rows, each a list of runs: every method of results.csv (the
    evolution's: the ``top`` best of its first evolution, the thesis's row) and, when the
    scenario has two or more independent evolutions, ``REPLICATE_BESTS``: the best re-walked
    individual of each, in replicate order. In ``method_order()``, the others after, sorted."""
    mine = [r for r in runs if r.legs == legs and not r.damage]
    evolution = by_role(UPPER_BOUND)
    out: dict[str, list[Run]] = {}
    for r in mine:
        if r.replicate == 0:
            out.setdefault(r.method, []).append(r)
    bests: dict[int, Run] = {}
    for r in mine:
        if r.method == evolution and (r.replicate not in bests or r.run < bests[r.replicate].run):
            bests[r.replicate] = r
    if len(bests) >= 2:
        out[REPLICATE_BESTS] = [bests[k] for k in sorted(bests)]
    known = method_order()
    order = [m for m in known if m in out] + sorted(set(out) - set(known))
    return {m: out[m] for m in order}


@dataclass
class LoadedStudy:
    """A study directory, read and checked in full (``load_study``)."""

    root: Path
    runs: list[Run]
    paths: dict[Path, dict[str, np.ndarray]] = field(default_factory=dict)
    individuals: dict[tuple[int, ...], dict[str, np.ndarray]] = field(default_factory=dict)
    references: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    #: per method that adapts by trials (``MethodEntry.by_trials``) and scenario, each run's
    #: r_GP trial by trial (nan: a failed trial), in run order; a hybrid's from trial 0: the
    #: rule gait observed at zero trials (nan when it entered as the first trial), then its
    #: trials
    histories: dict[str, dict[tuple[int, ...], list[np.ndarray]]] = field(default_factory=dict)

    @property
    def trial_histories(self) -> dict[tuple[int, ...], list[np.ndarray]]:
        """``histories`` of the method that adapts by trials from a map (IT&E)."""
        return self.histories.get(by_role(BY_TRIALS), {})

    @property
    def hybrid_histories(self) -> dict[tuple[int, ...], list[np.ndarray]]:
        """``histories`` of the hybrid (rules + IT&E)."""
        return self.histories.get(by_role(HYBRID), {})

    def scenarios(self) -> list[tuple[int, ...]]:
        """Amputated-leg sets present, the thesis's first (``THESIS_SCENARIOS``), then the
        failure classes' (``FAILURE_CLASSES``), then the others (the severity study's damage
        points are not among them: ``damage_points``)."""
        present = {r.legs for r in self.runs if not r.damage} | set(self.individuals)
        named = (*THESIS_SCENARIOS, *FAILURE_CLASSES.values())
        first = [s for s in dict.fromkeys(named) if s in present]
        return first + sorted(present - set(first), key=lambda s: (len(s), s))

    def select(self, legs: tuple[int, ...], method: str, ok_only: bool = False) -> list[Run]:
        """An amputation scenario's row of ``method`` (no damage point's; ``method_rows``:
        the evolution's is its first evolution's, ``REPLICATE_BESTS`` its replicates' bests)."""
        rows = method_rows(self.runs, legs)
        return [r for r in rows.get(method, []) if r.ok or not ok_only]

    def rows(self, legs: tuple[int, ...]) -> dict[str, list[Run]]:
        """An amputation scenario's rows (``method_rows``): its methods and, with replicates,
        ``REPLICATE_BESTS``."""
        return method_rows(self.runs, legs)

    def damage_points(self) -> list[str]:
        """The severity study's damage specs, in the order of results.csv."""
        return list(dict.fromkeys(r.damage for r in self.runs if r.damage))

    def select_damage(
        self, damage: str, policy: str, method: str, ok_only: bool = False
    ) -> list[Run]:
        """A damage point's runs of ``method`` under ``policy``."""
        return [
            r
            for r in self.runs
            if r.damage == damage
            and r.policy == policy
            and r.method == method
            and (r.ok or not ok_only)
        ]

    def methods(
        self, legs: tuple[int, ...] | None = None, order: tuple[str, ...] | None = None
    ) -> list[str]:
        """Methods with at least one run (in ``order``, Table 1's by default, the others after
        them, sorted)."""
        order = method_order() if order is None else order
        present = {r.method for r in self.runs if legs is None or (r.legs == legs and not r.damage)}
        return [m for m in order if m in present] + sorted(present - set(order))

    def path_of(self, run: Run) -> dict[str, np.ndarray]:
        """The run's path file (the callers pick runs that have one)."""
        if run.path is None:
            raise NoData(f"run {run.method} {run.run} has no path file")
        return self.paths[run.path]


def load_study(path: Path) -> LoadedStudy:
    """Read a study (its results.csv, or the directory holding one) and every file it names.

    Everything is read up front, so a malformed file stops a reader before it writes
    anything. Absent optional parts (evolutions, reference logs) are simply not loaded.
    """
    path = Path(path)
    results = path / "results.csv" if path.is_dir() else path
    if path.is_dir() and not results.is_file():
        raise ValueError(f"{path}: no results.csv in this directory")
    runs = read_results(results)
    study = LoadedStudy(results.parent, runs)
    for run in runs:
        if run.path is not None and run.path not in study.paths:
            if not run.path.is_file():
                raise ValueError(
                    f"{results}: run {run.method} legs {run.scenario.tag} "
                    f"#{run.run} names {run.path}, which does not exist"
                )
            cols = _read_checked(run.path, PATH_READ_COLUMNS, "a study's path file")
            if len(cols["x"]) == 0:
                raise ValueError(f"{run.path}: the path file has no rows")
            study.paths[run.path] = cols
    for ind in sorted(study.root.glob("evolve/*/individuals.csv")):
        scenario = Scenario.from_file_tag(ind.parent.name)
        if scenario is not None and scenario.damage is None:
            study.individuals[scenario.lost] = _read_checked(
                ind, INDIVIDUAL_COLUMNS, "an evolution's individuals.csv"
            )
    for method in (name for name, e in METHODS.items() if e.by_trials):
        histories = study.histories.setdefault(method, {})
        of = sorted(
            (r for r in runs if r.method == method and not r.damage), key=lambda r: (r.legs, r.run)
        )
        for run in of:
            record = record_file(study.root, run_name(method, run.scenario, run.run))
            if record.is_file():  # a results.csv copied without its runs/ has no histories
                histories.setdefault(run.legs, []).append(read_trial_history(record))
    for gait in REFERENCE_GAITS:
        ref = reference_file(study.root, gait)
        if ref.is_file():
            cols = _read_checked(ref, REFERENCE_COLUMNS, "a run log")
            if np.isfinite(cols["r_cum"]).sum() < ITERATIONS_PER_MC:
                raise ValueError(f"{ref}: less than one MC of scored rewards (r_cum)")
            study.references[gait] = cols
    return study
