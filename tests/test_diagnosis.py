"""The damage diagnoser (hexagait.methods.diagnosis), ``hexagait diagnose`` and
``hexagait adapt --detect``: no alarm on intact walking, the lost leg named, online = offline,
one-line errors for files that are not diagnosable logs."""

from __future__ import annotations

import json
import os
import signal
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import end_command, linux_only, start_command, wait_for

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.adapt_detect import _pass, run_detect
from hexagait.methods.diagnosis import diagnoser as dg
from hexagait.methods.diagnosis.episodes import play_untold, untold_walk
from hexagait.methods.diagnosis.observation import (
    REQUIRED_COLUMNS,
    Observation,
    PhaseState,
    observations,
    step_phase,
)
from hexagait.methods.diagnosis.offline import Diagnoser, diagnose, diagnose_log
from hexagait.model.condition import DIAGNOSED, Condition
from hexagait.model.damage import Damage
from hexagait.model.rhythm import DT, ITERATIONS_PER_MC, RIPPLE, TRIPOD, P
from hexagait.sim.episode import Setup, log_columns, write_run

SETUP = Setup()


def run_cli(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def diagnoser() -> Diagnoser:
    return Diagnoser.shipped()


def columns_of(result) -> dict[str, np.ndarray]:
    return log_columns(result, SETUP.sim.control_dt)


def first_alarm(timeline: list[dg.Diagnosis]) -> dg.Diagnosis | None:
    return next((d for d in timeline if d.alarm), None)


def test_step_phase_runs_through_swing_then_stance_and_on_when_a_leg_is_held_up():
    swing = P / 2
    state = PhaseState.start()
    parts, us = [], []
    sw = [True] * 111 + [False] * 111 + [True] * 400  # a swing, a stance, then held up
    for on in sw:
        obs = Observation(np.full(6, on), swing, np.zeros(6, bool), np.zeros(6), None, 0.0, 0.0)
        state, part, u = step_phase(state, obs)
        parts.append(int(part[0]))
        us.append(float(u[0]))
    assert parts[:111] == [0] * 111 and parts[111:222] == [1] * 111
    assert np.all(np.diff(us[:111]) > 0) and us[110] < 1.0
    # held up for longer than an MC: the step phase runs on as if the rhythm went on
    held = parts[222 + ITERATIONS_PER_MC :]
    assert 0 in held and 1 in held
    assert abs(swing / DT - 111) < 1


def test_intact_walks_raise_no_alarm(diagnoser):
    for rhythm in (TRIPOD, RIPPLE):
        result = untold_walk(rhythm, None, 0, 6, SETUP)
        timeline = diagnose(observations(columns_of(result)), diagnoser)
        assert first_alarm(timeline) is None, rhythm.name


def test_a_pit_like_transient_raises_no_alarm(diagnoser):
    """A foot that loses its contact and load for a tenth of an MC (a pit) is not damage."""
    cols = dict(columns_of(untold_walk(TRIPOD, None, 0, 5, SETUP)))
    k = slice(3 * ITERATIONS_PER_MC, 3 * ITERATIONS_PER_MC + 22)
    for name in ("contact3", "tau_cf3"):
        cols[name] = cols[name].copy()
        cols[name][k] = 0.0
    assert first_alarm(diagnose(observations(cols), diagnoser)) is None


def test_an_untold_lost_leg_is_named_within_one_mc(diagnoser):
    at = 2 * ITERATIONS_PER_MC + 60
    result = untold_walk(TRIPOD, Damage.parse(["lost:3"]), at, 5, SETUP)
    alarm = first_alarm(diagnose(observations(columns_of(result)), diagnoser))
    assert alarm is not None and alarm.legs == (3,) and alarm.kind == "lost"
    assert at <= alarm.iteration < at + ITERATIONS_PER_MC
    assert 0 < alarm.confidence <= 1


def test_a_told_adapt_log_with_leg_3_lost_names_leg_3(tmp_path, diagnoser):
    result, data = run_adapt(Condition.of([3]), 1, SETUP)
    paths = write_run(tmp_path, "log", result, data, {}, SETUP)
    verdict = diagnose_log(paths["csv"], diagnoser)
    assert verdict["legs"] == [3] and verdict["kind"] == "lost"
    assert verdict["alarm_iteration"] >= data["amputation_iteration"]
    out = run_cli("diagnose", str(paths["csv"]), "--json")
    assert out.exit_code == 0
    assert json.loads(out.output)["diagnosis"] == "lost:3"


def test_detect_online_and_offline_agree_and_the_rules_are_told_the_lost_leg(tmp_path):
    result, data = run_detect(Damage.parse(["lost:3"]), 2, SETUP)
    det = data["detect"]
    assert det["diagnosed"] == "lost:3" and data["amputated"] == [3]
    assert det["alarm_iteration"] >= det["strike_iteration"]
    assert det["latency_iterations"] == det["alarm_iteration"] - det["strike_iteration"] + 1
    assert det["latency_s"] == pytest.approx(det["latency_iterations"] * SETUP.sim.control_dt)
    # the told rules take over only after the alarm
    cols = columns_of(result)
    assert not cols["amp3"][: det["alarm_iteration"] + 1].any()
    assert cols["amp3"][det["told_iteration"]]
    paths = write_run(tmp_path, "log", result, data, {}, SETUP)
    offline = diagnose_log(paths["csv"])
    assert offline["alarm_iteration"] == det["alarm_iteration"]
    assert offline["diagnosis"] == det["diagnosed"]
    logged = logs.read_columns(paths["csv"])
    assert logged["diag_alarm"][det["alarm_iteration"]] == 1
    assert logged["diag_alarm"][det["alarm_iteration"] - 1] == 0


def test_detect_without_damage_walks_the_intact_robot_and_raises_no_alarm():
    result, data = run_detect(None, 0, SETUP)
    assert data["detect"]["alarm_iteration"] is None and data["detect"]["diagnosed"] == "intact"
    assert data["amputated"] == [] and result.r_gp is not None


def test_detect_cli_records_the_diagnosis_in_json_and_sidecar(tmp_path):
    out = run_cli(
        "adapt",
        "--detect",
        "--leg",
        "5",
        "--seed",
        "3",
        "--out",
        str(tmp_path),
        "--json",
        "--no-plot",
    )
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert data["detect"]["diagnosed"] == "lost:5"
    sidecar = json.loads((tmp_path / "log.json").read_text())
    assert sidecar["summary"]["detect"]["alarm_iteration"] == data["detect"]["alarm_iteration"]
    bad = run_cli("adapt", "--detect", "--leg", "5", "--policy", "drop", "--out", str(tmp_path))
    assert bad.exit_code == 2 and "--detect" in bad.output


def test_bad_files_get_one_line_errors(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("this is not a log\n")
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    cols = columns_of(untold_walk(TRIPOD, None, 0, 5, SETUP))
    lean = tmp_path / "lean.csv"
    logs.write_columns(lean, {k: v for k, v in cols.items() if k != "tau_cf3"})
    for path, says in [
        (tmp_path / "missing.csv", "no such file"),
        (text, "not a hexagait run log"),
        (other, "not a hexagait run log"),
        (lean, "missing columns tau_cf3"),
    ]:
        out = run_cli("diagnose", str(path))
        assert out.exit_code == 2
        lines = out.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hexagait: error:") and says in lines[0]


def test_the_diagnoser_reads_no_damage_vector(diagnoser):
    """The amp columns (the oracle) are not among what the diagnoser reads, and a log's
    diagnosis does not change when they are wiped."""
    assert not any(c.startswith("amp") for c in REQUIRED_COLUMNS)
    result, _ = run_adapt(Condition.of([0]), 4, SETUP)
    cols = columns_of(result)
    wiped = {k: (np.zeros_like(v) if k.startswith("amp") else v) for k, v in cols.items()}
    a = first_alarm(diagnose(observations(cols), diagnoser))
    b = first_alarm(diagnose(observations(wiped), diagnoser))
    assert a is not None and b is not None
    assert (a.iteration, a.spec) == (b.iteration, b.spec)


def test_params_are_checked():
    with pytest.raises(ValueError, match="threshold"):
        dg.DiagnoserParams(threshold=0)
    assert replace(dg.DiagnoserParams(), drift=0.0).drift == 0.0


def test_detect_graded_damage_goes_to_limp_and_the_told_walk_repeats_the_untold_one():
    """A weakened leg diagnosed late (after an MC boundary): the rules told at d + 1 walk the
    first pass's commands up to d, so the diagnosis of the told walk is the same (run_detect
    checks it), and limp gets the diagnosed damage."""
    result, data = run_detect(Damage.parse(["weak:5=0.5"]), 0, SETUP)
    det = data["detect"]
    told = Damage.parse([det["diagnosed"]])
    assert told.damaged_legs == (5,) and not told.lost  # leg 5, a damage short of a loss
    d, at = det["alarm_iteration"], det["strike_iteration"]
    assert d // ITERATIONS_PER_MC > at // ITERATIONS_PER_MC  # the alarm comes MCs later
    # limp decides which leg the diagnosed damage gives up
    assert data["amputated"] == list(Condition(told, "limp", DIAGNOSED).told())
    _, trajectory = _pass(None, None, SETUP, AdaptParams())
    untold = play_untold(trajectory, SETUP, Damage.parse(["weak:5=0.5"]), at)
    assert np.array_equal(untold.recording.cf_torque[: d + 1], result.recording.cf_torque[: d + 1])
    assert not np.array_equal(untold.recording.cf_torque, result.recording.cf_torque[: untold.n])


def test_the_grounds_noise_floor_discounts_one_legs_excess_where_every_leg_strays():
    """The same excess of one leg over the others counts for less on a ground where every
    leg's anomaly is raised (its median), and not at all without a gain."""
    quiet = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    noisy = quiet + 2.0
    for gain in (0.0, 1.0, 2.0):
        a, b = dg.contrast(quiet, gain), dg.contrast(noisy, gain)
        assert a[0] == pytest.approx(3.0)
        assert b[0] == pytest.approx(3.0 / (1.0 + 2.0 * gain))
        assert np.all(a[1:] <= 0) and np.all(b[1:] <= 0)


def test_a_lag_is_negative_and_a_sag_positive(diagnoser):
    """The lag features: a joint behind its intact motion reads negative whichever way it
    moves; the sag: a CF joint pushed against the intact torque reads positive."""
    z = np.zeros((6, 7))
    mean = np.zeros((6, 7))
    mean[:, 1] = np.where(np.arange(6) % 2 == 0, 0.5, -0.5)  # intact CF torque, both signs
    slope = np.zeros((6, 7))
    slope[:, 2:5] = np.where(np.arange(6) % 2 == 0, 1.0, -1.0)[:, None]  # moving up / down
    fine = np.zeros((6, 7))
    fine[:, 2:5] = -0.1 * slope[:, 2:5]  # behind the motion
    fine[:, 3] = -0.1 * np.sign(mean[:, 1])  # against the torque
    f = dg.features(z, fine, mean, np.sign(slope))
    lag = f[:, [dg.FEATURES.index(n) for n in ("lag_bc", "lag_ft")]]
    assert np.all(lag < 0)
    assert np.all(f[:, dg.FEATURES.index("sag_cf")] > 0)


@pytest.mark.parametrize(
    ("spec", "at"), [("short:0=0.5", 0), ("weak:4=0.5", 500), ("slow:2=0.5", 500)]
)
def test_graded_damage_of_half_severity_is_named_on_its_leg(diagnoser, spec, at):
    """The fine detector sees a weak or slow servo at half strength, the contact detector a
    leg shortened to half, on the leg it strikes and within two MCs; the kind is named."""
    damage = Damage.parse([spec])
    injury = damage.injuries[0]
    result = untold_walk(TRIPOD, damage, at, 5, SETUP)
    alarm = first_alarm(diagnose(observations(columns_of(result)), diagnoser))
    assert alarm is not None
    assert alarm.legs == (injury.leg,) and alarm.kind == injury.kind
    start = max(at, int(diagnoser.params.startup * ITERATIONS_PER_MC))
    assert alarm.iteration - start <= 2 * ITERATIONS_PER_MC


# -- the study: interrupted, then run again -----------------------------------------------------
#: The smallest study whose tables are all defined: one seed of each lost leg and graded
#: damage (the held-out legs 1, 5, 3), 5-MC intact walks on every ground, no adapt walk.
TINY_STUDY = ["diagnosis-study", "--lost-seeds", "1", "--graded-seeds", "1"]
TINY_STUDY += ["--intact-cycles", "5", "--no-adapt-walk"]


def _study_files(out: Path) -> dict[str, bytes]:
    files = (p for p in sorted(out.rglob("*")) if p.is_file() and not p.name.startswith("."))
    return {str(p.relative_to(out)): p.read_bytes() for p in files}  # not the lock: its PID


@linux_only
def test_sigterm_during_the_diagnosis_study_then_again_is_byte_identical(tmp_path):
    """diagnosis-study keeps its finished cases: SIGTERM ends it with 143 and the line that
    says to run it again; a second study into the live directory is refused naming the
    holder; run again, it writes the uninterrupted study's files, byte for byte."""
    ref = tmp_path / "ref"
    r = run_cli(*TINY_STUDY, "--out", str(ref))
    assert r.exit_code == 0, r.stderr
    out = tmp_path / "study"
    proc = start_command([*TINY_STUDY, "--out", str(out)])
    try:
        assert wait_for(lambda: len(list((out / "cases").glob("*.json"))) >= 3, 180, proc)
        second = run_cli(*TINY_STUDY, "--out", str(out))
        assert second.exit_code == 2 and f"process {proc.pid}" in second.stderr
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=60) == 143
        stderr = proc.stderr.read().decode()  # type: ignore[union-attr]
        assert stderr.strip().splitlines() == [
            "hexagait: interrupted by SIGTERM; run it again with the same options to continue"
        ], stderr
    finally:
        end_command(proc)
    kept = len(list((out / "cases").glob("*.json")))
    total = len(list((ref / "cases").glob("*.json")))
    assert 3 <= kept < total and not (out / "tables.json").exists()
    again = run_cli(*TINY_STUDY, "--out", str(out))
    assert again.exit_code == 0, again.stderr
    assert again.stdout == r.stdout
    assert _study_files(out) == _study_files(ref)


def test_a_study_without_graded_damage_has_no_interval_for_it_and_its_tables_are_json():
    """A study of lost legs alone (``--graded-seeds 0``): the graded-damage accuracy is
    absent (None), not NaN, which JSON cannot hold."""
    import json

    from hexagait.study.diagnosis import markdown, tables

    lost = [
        {
            "type": "damage",
            "kind": "lost",
            "leg": leg,
            "diagnosed_leg": leg,
            "diagnosed_kind": "lost",
            "diagnosed": f"lost:{leg}",
            "latency_s": 0.3,
        }
        for leg in (1, 5, 3)
    ]
    intact = [{"type": "intact", "ground": "flat", "alarm_iteration": None, "watched_s": 60.0}]
    t = tables(lost + intact)
    assert t["balanced_accuracy_leg_graded"] is None
    assert t["lost"]["identified"]["point"] == 1.0
    json.dumps(t, allow_nan=False)
    assert "n/a (no case)" in markdown(t)
