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

import concurrent.futures as cf
import functools
import hashlib
import zlib
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.analysis import (
    Interval,
    balanced_accuracy_ci,
    compare,
    confusion,
    holm,
    median_ci,
    rate_ci,
    seeded,
)
from hexagait.infra import logs, run_each
from hexagait.methods import run_adapt, run_detect, run_told_late
from hexagait.methods.diagnosis import Diagnoser, diagnose, observations, untold_walk
from hexagait.methods.diagnosis import signatures as sigs
from hexagait.methods.diagnosis import templates as tpl
from hexagait.model import ITERATIONS_PER_MC, LIMP, REFERENCE_GAITS, TRIPOD, Condition, Damage
from hexagait.sim import RunResult, Setup, apply_sim_options, log_columns

#: The format of the study's sidecar, ``study.json`` (its configuration and identity).
FORMAT = "hexagait-diagnosis-study/1"
#: The format of ``tables.json`` (``tables``).
TABLES_FORMAT = "hexagait-diagnosis-tables/1"
#: The legs the study reports on (the mirror legs of the tuning legs 0, 4, 2).
REPORT_LEGS = (1, 5, 3)
#: Graded damages at severity 0.5 (a locked CF joint at 0.5 rad), ``{J}`` the leg, at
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
    # a third severity of each kind (learned ones), and the free BC and FT joints
    "weak:{J}=0.3",
    "slow:{J}=0.3",
    "short:{J}=0.4",
    "locked:{J}.cf=0.0",
    "free:{J}.bc",
    "free:{J}.ft",
)
#: The grounds of intact walking: name -> ``--sim`` settings.
GROUNDS = {
    "flat": (),
    "friction 0.6": ("ground_friction=0.6",),
    "friction 1.5": ("ground_friction=1.5",),
    "heavy legs": ("model.femur_mass=0.12", "model.tibia_mass=0.06"),
    "rough 1 cm": ("terrain=rough:0.01",),
    "uphill 5°": ("terrain=slope:5",),
    "downhill 5°": ("terrain=slope:-5",),
    "uphill 10°": ("terrain=slope:10",),
    "downhill 10°": ("terrain=slope:-10",),
    "steps 1.5 cm": ("terrain=steps:0.015@0.2",),
    # the reference gaits tip over on the staircase after some 10 steps: other spacings of
    # the same riser add distinct walks on steps
    "steps 1.5 cm @ 0.15 m": ("terrain=steps:0.015@0.15",),
    "steps 1.5 cm @ 0.3 m": ("terrain=steps:0.015@0.3",),
    "steps 1.5 cm @ 0.4 m": ("terrain=steps:0.015@0.4",),
}
#: End to end on graded damage: the rule method told (limp) against told nothing, one damage
#: of each kind at severity <= 0.5 on the held-out legs (weak at 0.35: a severity the
#: signatures were not learned on).
END_TO_END = (
    "weak:1=0.5",
    "slow:5=0.5",
    "short:3=0.5",
    "locked:1.cf=0.5",
    "free:5.cf",
    "weak:3=0.35",
)
#: The delay sweep: the told method told this many MCs after the strike.
DELAYS_MC = (0.0, 0.5, 1.0, 2.0, 5.0)
#: The delay sweep's scenarios: the thesis's three (legs 0, 4, 2 lost).
DELAY_LEGS = (0, 4, 2)
#: The delay sweep's transient: forward distance over this many MCs from the strike (it
#: spans the longest delay and a settling MC).
TRANSIENT_MCS = 6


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
class DelayCase:
    leg: int  # the lost leg
    delay_mc: float  # the told method told this many MCs after the strike
    seed: int  # the protocol's seed (the strike's instant)

    @property
    def name(self) -> str:
        return f"delay-leg{self.leg}-{self.delay_mc:g}mc-seed{self.seed}"

    @property
    def delay(self) -> int:
        """The delay in control iterations."""
        return round(self.delay_mc * ITERATIONS_PER_MC)


@dataclass(frozen=True)
class EndToEndCase:
    spec: str  # one injury, struck at the protocol's instant
    seed: int  # the protocol's seed: the told and untold runs share it
    told: bool  # told (adapt, limp) or told nothing (adapt --detect)

    @property
    def name(self) -> str:
        tag = Damage.parse([self.spec]).file_tag
        return f"e2e-{tag}-{'told' if self.told else 'detect'}-seed{self.seed}"


Case = DamageCase | IntactCase | DelayCase | EndToEndCase


@dataclass(frozen=True)
class DiagnosisStudyConfig:
    legs: tuple[int, ...] = REPORT_LEGS
    lost_seeds: int = 5
    graded_seeds: int = 2
    graded: tuple[str, ...] = GRADED
    intact_cycles: int = 20
    adapt_walk: bool = True  # adapt --detect without a damage: one walk (seeds walk the same)
    damage_cycles: int = 8  # MCs of a damage walk: the strike in MC 3, then 5 MCs to name it
    delay_seeds: int = 0
    delays_mc: tuple[float, ...] = DELAYS_MC
    e2e_seeds: int = 0
    e2e: tuple[str, ...] = END_TO_END
    grounds: tuple[str, ...] = tuple(GROUNDS)  # the intact walks' grounds (GROUNDS' names)

    def __post_init__(self) -> None:
        unknown = [g for g in self.grounds if g not in GROUNDS]
        if unknown:
            raise ValueError(f"grounds: unknown {unknown}; valid: {', '.join(GROUNDS)}")

    def cases(self) -> list[Case]:
        out: list[Case] = []
        for leg in self.legs:
            n = self.damage_cycles
            out += [DamageCase(f"lost:{leg}", s, n) for s in range(self.lost_seeds)]
            for form in self.graded:
                spec = form.replace("{J}", str(leg))
                # a shortened leg is there from the start: one walk, whatever the seed
                seeds = 1 if Damage.parse([spec]).changes_geometry else self.graded_seeds
                out += [DamageCase(spec, s, n) for s in range(min(seeds, self.graded_seeds))]
        for ground in self.grounds:
            for gait in REFERENCE_GAITS:
                out.append(IntactCase(gait, ground, 0, self.intact_cycles))
        for ground in ("flat", "friction 0.6", "friction 1.5"):
            if ground in self.grounds and self.adapt_walk:
                out.append(IntactCase("adapt", ground, 0, 0))
        for leg in DELAY_LEGS:
            for delay in self.delays_mc:
                out += [DelayCase(leg, delay, s) for s in range(self.delay_seeds)]
        for spec in self.e2e:
            for told in (True, False):
                out += [EndToEndCase(spec, s, told) for s in range(self.e2e_seeds)]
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


def _forward(result: RunResult, start: int, mcs: int) -> float:
    """Forward distance (m, along x) from iteration ``start`` over ``mcs`` MCs."""
    pos = result.recording.position
    stop = min(start + mcs * ITERATIONS_PER_MC, len(pos) - 1)
    return float(pos[stop, 0] - pos[start, 0])


def _run_record(result: RunResult, data: dict[str, Any]) -> dict[str, Any]:
    """What a rule-method run's record keeps of its summary."""
    return {
        "r_gp": data["r_gp"],
        "status": data["status"],
        "cycles": data["cycles"],
        "strike_iteration": data["amputation_iteration"],
        "transient_distance_m": _forward(result, data["amputation_iteration"], TRANSIENT_MCS),
    }


def run_case(case: Case, diagnoser: Diagnoser) -> dict[str, Any]:
    """One case's record (without the identity)."""
    if isinstance(case, DelayCase):
        condition = Condition(Damage.parse([f"lost:{case.leg}"]))
        result, data = run_told_late(condition, case.seed, case.delay)
        return {
            "case": asdict(case),
            "type": "delay",
            "leg": case.leg,
            "delay_mc": case.delay_mc,
            "told_iteration": data["told_iteration"],
            **_run_record(result, data),
        }
    if isinstance(case, EndToEndCase):
        damage = Damage.parse([case.spec])
        if case.told:
            result, data = run_adapt(Condition(damage, LIMP), case.seed)
            diagnosed = None
        else:
            result, data = run_detect(damage, case.seed, diagnoser=diagnoser)
            diagnosed = data["detect"]["diagnosed"]
        return {
            "case": asdict(case),
            "type": "end_to_end",
            "truth": case.spec,
            "told": case.told,
            "diagnosed": diagnosed,
            **_run_record(result, data),
        }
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


def _kept(path: Path, case: Case, ident: dict[str, Any]) -> dict[str, Any] | None:
    """The record at ``path`` if this diagnoser made it for this very case (its cycles too)."""
    if not path.is_file():
        return None
    try:
        old = logs.read_json(path, "case record")
    except ValueError:
        return None
    if isinstance(old, dict) and (old.get("identity"), old.get("case")) == (ident, asdict(case)):
        return old
    return None


def case_record(case: Case, diagnoser: Diagnoser, ident: dict[str, Any]) -> dict[str, Any]:
    """One case run, its record with the diagnoser's identity (an executor's task)."""
    return {**run_case(case, diagnoser), "identity": ident}


def run_diagnosis_study(
    out: Path,
    config: DiagnosisStudyConfig | None = None,
    diagnoser: Diagnoser | None = None,
    progress: Any = None,
    executor: cf.Executor | None = None,
) -> list[dict[str, Any]]:
    """Run (or resume) every case into ``out/cases/``; returns all records in the cases'
    order. The cases not kept run on ``executor`` (None: in this process), each record
    written as it arrives: an interrupted study keeps every finished case, and a case's
    record is the same on any executor and any number of workers."""
    config = config or DiagnosisStudyConfig()
    diagnoser = diagnoser or Diagnoser.shipped()
    ident = identity(diagnoser)
    cases_dir = logs.ensure_dir(Path(out) / "cases")
    cases = config.cases()
    done: dict[str, dict[str, Any]] = {}
    pending = []
    for case in cases:
        record = _kept(cases_dir / f"{case.name}.json", case, ident)
        if record is None:
            pending.append(case)
            continue
        done[case.name] = record
        if progress is not None:
            progress(case.name, record)

    def finished(case: Case, record: dict[str, Any]) -> None:
        logs.write_json(cases_dir / f"{case.name}.json", record)
        done[case.name] = record
        if progress is not None:
            progress(case.name, record)

    task = functools.partial(case_record, diagnoser=diagnoser, ident=ident)
    if executor is None:
        for case in pending:
            finished(case, task(case))
    else:
        run_each(executor, task, pending, finished)
    logs.write_sidecar(Path(out) / "study.json", FORMAT, config=asdict(config), identity=ident)
    return [done[case.name] for case in cases]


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
        "delay": delay_table([r for r in records if r["type"] == "delay"]),
        "end_to_end": end_to_end_table([r for r in records if r["type"] == "end_to_end"]),
    }


def _effect(comparison: Any, p_adjusted: float) -> dict[str, Any]:
    """A comparison as plain data with its Holm-adjusted p and the verdict on 'x above y':
    'above', 'below' or 'not settled' (p >= 0.05 after Holm, or nothing tested)."""
    a = comparison.a12
    settled = bool(np.isfinite(p_adjusted) and p_adjusted < 0.05 and a.point != 0.5)
    return {
        "a12": _interval(a),
        "p": None if np.isnan(comparison.p) else float(comparison.p),
        "p_holm": None if np.isnan(p_adjusted) else float(p_adjusted),
        "verdict": ("above" if a.point > 0.5 else "below") if settled else "not settled",
    }


def delay_table(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The delay sweep: per lost leg and delay, r_GP (the final five MCs) and the transient's
    forward distance, their medians with 95 % intervals, tip-overs, and each delay against
    telling at once (A12 of late over at once, Mann-Whitney U, Holm over the sweep's
    comparisons of each measure)."""
    cells = sorted({(r["leg"], r["delay_mc"]) for r in records})
    rows: list[dict[str, Any]] = []
    tests: dict[str, list[tuple[dict[str, Any], Any]]] = {"r_gp": [], "transient_distance_m": []}
    for leg, delay in cells:
        runs = [r for r in records if (r["leg"], r["delay_mc"]) == (leg, delay)]
        at_once = [r for r in records if (r["leg"], r["delay_mc"]) == (leg, 0.0)]
        row: dict[str, Any] = {"leg": leg, "delay_mc": delay, "n": len(runs)}
        row["tipped"] = sum(r["status"] != "ok" for r in runs)
        for key in tests:
            label = f"diagnosis|delay|{key}|{leg}|{delay:g}"
            values = [r[key] for r in runs]
            row[key] = _interval(median_ci(values, seeded(label)))
            if delay != 0.0 and at_once:
                base = [r[key] for r in at_once]
                tests[key].append((row, compare(values, base, seeded(label + "|vs0"))))
        rows.append(row)
    for key, made in tests.items():
        adjusted = holm([c.p for _, c in made])
        for (row, comparison), p_adj in zip(made, adjusted, strict=True):
            row[f"{key}_vs_at_once"] = _effect(comparison, float(p_adj))
    return rows


def _named(truth: str, diagnosed: str | None) -> bool:
    """The diagnosis names the true injury's leg and kind."""
    if diagnosed is None or diagnosed == "intact":
        return False
    a, b = Damage.parse([truth]).injuries[0], Damage.parse([diagnosed]).injuries[0]
    return (a.leg, a.kind) == (b.leg, b.kind)


def end_to_end_table(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rule method told (limp) against told nothing on each graded damage: medians of
    r_GP with 95 % intervals, A12 of untold over told, Mann-Whitney U, Holm over the
    damages; how often the diagnosis named the injury's leg and kind."""
    rows, made = [], []
    for spec in sorted({r["truth"] for r in records}):
        told = [r for r in records if r["truth"] == spec and r["told"]]
        untold = [r for r in records if r["truth"] == spec and not r["told"]]
        label = f"diagnosis|e2e|{spec}"
        row: dict[str, Any] = {
            "damage": spec,
            "n_told": len(told),
            "n_untold": len(untold),
            "told": _interval(median_ci([r["r_gp"] for r in told], seeded(label + "|told"))),
            "untold": _interval(median_ci([r["r_gp"] for r in untold], seeded(label + "|untold"))),
            "tipped_told": sum(r["status"] != "ok" for r in told),
            "tipped_untold": sum(r["status"] != "ok" for r in untold),
            "named": sum(_named(spec, r["diagnosed"]) for r in untold),
        }
        if told and untold:
            made.append(
                (
                    row,
                    compare([r["r_gp"] for r in untold], [r["r_gp"] for r in told], seeded(label)),
                )
            )
        rows.append(row)
    adjusted = holm([c.p for _, c in made])
    for (row, comparison), p_adj in zip(made, adjusted, strict=True):
        row["untold_vs_told"] = _effect(comparison, float(p_adj))
    return rows


def markdown(t: dict[str, Any]) -> str:
    """The tables of docs/diagnosis.md."""

    def ci(d: dict[str, float] | None) -> str:
        return (
            "n/a (no case)" if d is None else f"{d['point']:.2f} [{d['low']:.2f}, {d['high']:.2f}]"
        )

    lines = [
        f"Lost leg: identified {ci(t['lost']['identified'])} of {t['lost']['n']} walks, "
        f"within 1 MC {ci(t['lost']['within_1mc'])}; latency median "
        f"{_s(t['lost']['latency_s']['median'])}, max {_s(t['lost']['latency_s']['max'])}.",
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
    if t.get("delay"):
        lines += [
            "",
            "| leg lost | told late (MC) | n | r_GP median [95 % CI] | A12 (late > at once) "
            "[95 % CI] | Holm p | verdict | transient (m) | A12 | Holm p | verdict | tipped |",
            "|---" * 13 + "|",
        ]
        for row in t["delay"]:
            cells = [str(row["leg"]), f"{row['delay_mc']:g}", str(row["n"])]
            for key in ("r_gp", "transient_distance_m"):
                fmt = ".0f" if key == "r_gp" else ".3f"
                d = row[key]
                cells.append(
                    "n/a"
                    if d is None
                    else f"{d['point']:{fmt}} [{d['low']:{fmt}}, {d['high']:{fmt}}]"
                )
                e = row.get(f"{key}_vs_at_once")
                cells += (
                    ["—", "—", "—"] if e is None else [ci(e["a12"]), _p(e["p_holm"]), e["verdict"]]
                )
            cells.append(str(row["tipped"]))
            lines.append("| " + " | ".join(cells) + " |")
    if t.get("end_to_end"):
        lines += [
            "",
            "| damage | n | told: r_GP median [95 % CI] | told nothing | A12 (untold > told) "
            "[95 % CI] | Holm p | verdict | named | tipped told / untold |",
            "|---" * 9 + "|",
        ]
        for row in t["end_to_end"]:
            e = row.get("untold_vs_told")
            lines.append(
                f"| {row['damage']} | {row['n_told']} | {_r(row['told'])} | {_r(row['untold'])} | "
                + (
                    " | ".join(["—"] * 3)
                    if e is None
                    else f"{ci(e['a12'])} | {_p(e['p_holm'])} | {e['verdict']}"
                )
                + f" | {row['named']}/{row['n_untold']} | "
                + f"{row['tipped_told']} / {row['tipped_untold']} |"
            )
    return "\n".join(lines) + "\n"


def _s(seconds: float | None) -> str:
    return "n/a" if seconds is None else f"{seconds:.3f} s"


def _p(p: float | None) -> str:
    return "—" if p is None else f"{p:.2g}"


def _r(d: dict[str, float] | None) -> str:
    return "n/a" if d is None else f"{d['point']:.0f} [{d['low']:.0f}, {d['high']:.0f}]"
