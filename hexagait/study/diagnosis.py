"""The diagnosis study (``hexagait diagnosis-study``, docs/diagnosis.md): the diagnoser on
damages struck at random instants and on intact walking, one JSON record per case.

**Cases.** Each damage (``DamageCase``: a kind on a leg, the strike at a seeded instant of
MC 3 of a tripod walk, a shortened leg from the start) is walked untold for ``cycles`` MCs
and diagnosed online; each intact walk (``IntactCase``: a reference gait on a ground, or the
rule method told nothing, ``adapt_detect.run_detect``, without a damage) is walked for its
MCs and its alarms counted. **Resume.** A case whose record exists with this diagnoser's
identity (its settings and the SHA-256 of its templates and signatures) is kept; others run.
The tables (``tables``) are computed from the records alone.
"""

from __future__ import annotations

import hashlib
import zlib
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.analysis import Interval, balanced_accuracy_ci, confusion, rate_ci, seeded
from hexagait.infra import logs
from hexagait.methods import run_detect
from hexagait.methods.diagnosis import Diagnoser, diagnose, observations, untold_walk
from hexagait.methods.diagnosis import signatures as sigs
from hexagait.methods.diagnosis import templates as tpl
from hexagait.model import ITERATIONS_PER_MC, REFERENCE_GAITS, TRIPOD, Damage
from hexagait.sim import Setup, apply_sim_options, log_columns

#: The format of the study's sidecar, ``study.json`` (its configuration and identity).
FORMAT = "hexagait-diagnosis-study/1"
#: The format of ``tables.json`` (``tables``).
TABLES_FORMAT = "hexagait-diagnosis-tables/1"
#: The legs the study reports on (the mirror legs of the tuning legs 0, 4, 2).
REPORT_LEGS = (1, 5, 3)
#: Graded damages at severity 0.5 (a locked CF joint at 0.5 rad), ``{J}`` the leg, and at
#: severities the signatures were not learned on (``signatures.TRAINING``: weak and slow
#: 0.3/0.5/0.7, short 0.4/0.6/0.8, CF locked at 0.0 and 0.6).
GRADED = (
    "weak:{J}=0.5",
    "short:{J}=0.5",
    "locked:{J}.cf=0.5",
    "slow:{J}=0.5",
    "free:{J}.cf",
    "weak:{J}=0.35",
    "slow:{J}=0.45",
    "short:{J}=0.3",
    "locked:{J}.cf=-0.3",
)
#: The grounds of intact walking: name -> ``--sim`` settings.
GROUNDS = {
    "flat": (),
    "friction 0.6": ("ground_friction=0.6",),
    "friction 1.5": ("ground_friction=1.5",),
    "heavy legs": ("model.femur_mass=0.12", "model.tibia_mass=0.06"),
    "rough 1 cm": ("terrain=rough:0.01",),
}


@dataclass(frozen=True)
class DamageCase:
    spec: str  # one injury
    seed: int
    cycles: int = 5

    @property
    def name(self) -> str:
        return f"damage-{Damage.parse([self.spec]).file_tag}-seed{self.seed}"


@dataclass(frozen=True)
class IntactCase:
    walk: str  # a reference gait, or "adapt" (run_detect without a damage)
    ground: str
    seed: int = 0
    cycles: int = 20

    @property
    def name(self) -> str:
        return f"intact-{self.walk}-{self.ground.replace(' ', '')}-seed{self.seed}"


@dataclass(frozen=True)
class DiagnosisStudyConfig:
    legs: tuple[int, ...] = REPORT_LEGS
    lost_seeds: int = 5
    graded_seeds: int = 2
    graded: tuple[str, ...] = GRADED
    intact_cycles: int = 20
    adapt_seeds: int = 3

    def cases(self) -> list[DamageCase | IntactCase]:
        out: list[DamageCase | IntactCase] = []
        for leg in self.legs:
            out += [DamageCase(f"lost:{leg}", s) for s in range(self.lost_seeds)]
            for form in self.graded:
                spec = form.replace("{J}", str(leg))
                # a shortened leg is there from the start: one walk, whatever the seed
                seeds = 1 if Damage.parse([spec]).changes_geometry else self.graded_seeds
                out += [DamageCase(spec, s) for s in range(min(seeds, self.graded_seeds))]
        for ground in GROUNDS:
            for gait in REFERENCE_GAITS:
                out.append(IntactCase(gait, ground, 0, self.intact_cycles))
        for ground in ("flat", "friction 0.6", "friction 1.5"):
            out += [IntactCase("adapt", ground, s, 0) for s in range(self.adapt_seeds)]
        return out


def identity(diagnoser: Diagnoser) -> dict[str, Any]:
    """What a record must share with this run to be kept."""

    def digest(path: Path) -> str:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()

    return {
        "params": diagnoser.params.as_dict(),
        "templates": digest(tpl.PATH),
        "signatures": digest(sigs.PATH),
    }


def ground_setup(ground: str) -> Setup:
    config, morphology = apply_sim_options(GROUNDS[ground])
    return Setup(sim=config, morphology=morphology)


def strike_at(case: DamageCase) -> int:
    """The seeded instant in MC 3 (0 for a shortened leg: another robot from the start)."""
    damage = Damage.parse([case.spec])
    if damage.changes_geometry:
        return 0
    rng = np.random.default_rng([zlib.crc32(case.spec.encode()), case.seed])
    return 2 * ITERATIONS_PER_MC + int(rng.integers(ITERATIONS_PER_MC))


def run_case(case: DamageCase | IntactCase, diagnoser: Diagnoser) -> dict[str, Any]:
    """One case's record (without the identity)."""
    if isinstance(case, DamageCase):
        damage = Damage.parse([case.spec])
        injury = damage.injuries[0]
        at = strike_at(case)
        setup = Setup()
        result = untold_walk(TRIPOD, damage, at, case.cycles, setup)
        timeline = diagnose(observations(log_columns(result, setup.sim.control_dt)), diagnoser)
        alarm = next((d for d in timeline if d.alarm), None)
        start = max(at, int(diagnoser.params.startup * ITERATIONS_PER_MC))
        latency = None if alarm is None else alarm.iteration - start + 1
        return {
            "case": asdict(case),
            "type": "damage",
            "truth": case.spec,
            "leg": injury.leg,
            "kind": injury.kind,
            "strike_iteration": at,
            "status": result.status,
            "alarm_iteration": None if alarm is None else alarm.iteration,
            "diagnosed": alarm.spec if alarm else "intact",
            "diagnosed_leg": alarm.legs[0] if alarm and alarm.legs else None,
            "diagnosed_kind": alarm.kind if alarm else None,
            "severity": alarm.severity if alarm else None,
            "confidence": alarm.confidence if alarm else None,
            "latency_iterations": latency,
            "latency_s": None if latency is None else latency * setup.sim.control_dt,
        }
    setup = ground_setup(case.ground)
    if case.walk not in REFERENCE_GAITS:  # the rule method (run_detect)
        result, data = run_detect(None, case.seed, setup, diagnoser=diagnoser)
        alarm_at = data["detect"]["alarm_iteration"]
        diagnosed = data["detect"]["diagnosed"]
        n = result.n
    else:
        result = untold_walk(REFERENCE_GAITS[case.walk], None, 0, case.cycles, setup)
        timeline = diagnose(observations(log_columns(result, setup.sim.control_dt)), diagnoser)
        alarm = next((d for d in timeline if d.alarm), None)
        alarm_at = None if alarm is None else alarm.iteration
        diagnosed = alarm.spec if alarm else "intact"
        n = result.n
    watched = max(0, n - int(diagnoser.params.startup * ITERATIONS_PER_MC))
    return {
        "case": asdict(case),
        "type": "intact",
        "walk": case.walk,
        "ground": case.ground,
        "status": result.status,
        "alarm_iteration": alarm_at,
        "diagnosed": diagnosed,
        "watched_s": watched * setup.sim.control_dt,
    }


def run_diagnosis_study(
    out: Path,
    config: DiagnosisStudyConfig | None = None,
    diagnoser: Diagnoser | None = None,
    progress: Any = None,
) -> list[dict[str, Any]]:
    """Run (or resume) every case into ``out/cases/``; returns all records."""
    config = config or DiagnosisStudyConfig()
    diagnoser = diagnoser or Diagnoser.shipped()
    ident = identity(diagnoser)
    cases_dir = logs.ensure_dir(Path(out) / "cases")
    records = []
    for case in config.cases():
        path = cases_dir / f"{case.name}.json"
        record = None
        if path.is_file():
            try:
                old = logs.read_json(path, "case record")
            except ValueError:
                old = None
            # kept only if made by this diagnoser for this very case (its cycles too)
            if isinstance(old, dict) and (old.get("identity"), old.get("case")) == (
                ident,
                asdict(case),
            ):
                record = old
        if record is None:
            record = {**run_case(case, diagnoser), "identity": ident}
            logs.write_json(path, record)
        if progress is not None:
            progress(case.name, record)
        records.append(record)
    logs.write_sidecar(Path(out) / "study.json", FORMAT, config=asdict(config), identity=ident)
    return records


def _label(leg: int | None, kind: str | None) -> str:
    return "none" if kind is None else f"{kind}"


def _interval(interval: Interval) -> dict[str, float] | None:
    """An interval as plain data, None where there was no case to measure (a study without
    graded damage, say): JSON has no NaN."""
    return None if np.isnan(interval.point) else dict(interval.__dict__)


def tables(records: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The study's numbers: lost-leg identification and latency, the leg x kind confusion,
    balanced accuracies with 95 % intervals, false alarms per ground."""
    records = list(records)
    damage = [r for r in records if r["type"] == "damage"]
    intact = [r for r in records if r["type"] == "intact"]
    lost = [r for r in damage if r["kind"] == "lost"]
    lost_hit = [r["diagnosed_leg"] == r["leg"] and r["diagnosed_kind"] == "lost" for r in lost]
    lat = np.array([r["latency_s"] for r in lost if r["latency_s"] is not None], dtype=float)
    one_mc = ITERATIONS_PER_MC * Setup().sim.control_dt
    lost_in_time = [
        h and r["latency_s"] is not None and r["latency_s"] <= one_mc
        for h, r in zip(lost_hit, lost, strict=True)
    ]
    truth_kind = [r["kind"] for r in damage]
    pred_kind = [
        (r["diagnosed_kind"] if r["diagnosed_leg"] == r["leg"] else "wrong leg")
        if r["diagnosed_kind"]
        else "no alarm"
        for r in damage
    ]
    kinds_rows, kinds_cols, kind_matrix = confusion(truth_kind, pred_kind)
    leg_truth = [str(r["leg"]) for r in damage]
    leg_pred = [
        str(r["diagnosed_leg"]) if r["diagnosed_leg"] is not None else "none" for r in damage
    ]
    graded = [r for r in damage if r["kind"] != "lost"]
    rows = sorted({(r["leg"], r["kind"]) for r in damage})
    leg_kind = []
    for leg, kind in rows:
        cell = [r for r in damage if r["leg"] == leg and r["kind"] == kind]
        preds = [p for r, p in zip(damage, pred_kind, strict=True) if r in cell]
        leg_kind.append(
            {
                "leg": leg,
                "kind": kind,
                "n": len(cell),
                "predicted": {p: preds.count(p) for p in sorted(set(preds))},
                "diagnosed": [r["diagnosed"] for r in cell],
            }
        )
    grounds: dict[str, dict[str, Any]] = {}
    for r in intact:
        g = grounds.setdefault(r["ground"], {"walks": 0, "alarms": 0, "watched_s": 0.0})
        g["walks"] += 1
        g["alarms"] += int(r["alarm_iteration"] is not None)
        g["watched_s"] += r["watched_s"]
    for g in grounds.values():
        g["alarms_per_10min"] = g["alarms"] / max(g["watched_s"], 1e-9) * 600
    return {
        "lost": {
            "n": len(lost),
            "identified": _interval(rate_ci(lost_hit, seeded("diagnosis|lost"))),
            "within_1mc": _interval(rate_ci(lost_in_time, seeded("diagnosis|lost-1mc"))),
            "latency_s": {
                "median": float(np.median(lat)) if len(lat) else None,
                "max": float(lat.max()) if len(lat) else None,
            },
        },
        "kind_confusion": {
            "rows": kinds_rows,
            "cols": kinds_cols,
            "counts": kind_matrix.tolist(),
        },
        "leg_kind": leg_kind,
        "balanced_accuracy_kind": _interval(
            balanced_accuracy_ci(truth_kind, pred_kind, seeded("diagnosis|kind"))
        ),
        "balanced_accuracy_leg_graded": _interval(
            balanced_accuracy_ci(
                [str(r["leg"]) for r in graded],
                [
                    str(r["diagnosed_leg"]) if r["diagnosed_leg"] is not None else "none"
                    for r in graded
                ],
                seeded("diagnosis|leg-graded"),
            )
        ),
        "balanced_accuracy_leg": _interval(
            balanced_accuracy_ci(leg_truth, leg_pred, seeded("diagnosis|leg"))
        ),
        "false_alarms": grounds,
    }


def markdown(t: dict[str, Any]) -> str:
    """The tables of docs/diagnosis.md."""

    def ci(d: dict[str, float] | None) -> str:
        return (
            "n/a (no case)" if d is None else f"{d['point']:.2f} [{d['low']:.2f}, {d['high']:.2f}]"
        )

    lines = [
        f"Lost leg: identified {ci(t['lost']['identified'])} of {t['lost']['n']} walks, "
        f"within 1 MC {ci(t['lost']['within_1mc'])}; latency median "
        f"{t['lost']['latency_s']['median']:.3f} s, max {t['lost']['latency_s']['max']:.3f} s.",
        "",
        f"Balanced accuracy of the kind (wrong leg and no alarm count as wrong): "
        f"{ci(t['balanced_accuracy_kind'])}; of the leg, graded damage only: "
        f"{ci(t['balanced_accuracy_leg_graded'])}; of the leg, all: "
        f"{ci(t['balanced_accuracy_leg'])} (95 % bootstrap intervals).",
        "",
    ]
    conf = t["kind_confusion"]
    lines.append("| true kind \\ diagnosed | " + " | ".join(conf["cols"]) + " |")
    lines.append("|---" * (len(conf["cols"]) + 1) + "|")
    for name, row in zip(conf["rows"], conf["counts"], strict=True):
        lines.append(f"| {name} | " + " | ".join(str(c) for c in row) + " |")
    lines += ["", "| leg | kind | n | diagnosed |", "|---|---|---|---|"]
    for cell in t["leg_kind"]:
        lines.append(
            f"| {cell['leg']} | {cell['kind']} | {cell['n']} | "
            + ", ".join(cell["diagnosed"])
            + " |"
        )
    lines += ["", "| ground | walks | watched (s) | alarms | per 10 min |", "|---|---|---|---|---|"]
    for ground, g in t["false_alarms"].items():
        lines.append(
            f"| {ground} | {g['walks']} | {g['watched_s']:.0f} | {g['alarms']} | "
            f"{g['alarms_per_10min']:.2f} |"
        )
    return "\n".join(lines) + "\n"
