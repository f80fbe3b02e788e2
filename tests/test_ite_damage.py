"""IT&E under every damage (issue 22, item 4): ``ite --damage/--policy`` and IT&E's rows in
the severity study (keep and drop), added to a finished one by resume alone."""

import json
import shutil

import pytest
from click.testing import CliRunner
from conftest import only_runner, run_tiny_study
from test_damage_study import TINY
from test_study_ite import write_tiny_map

from hexagait.cli import main
from hexagait.methods.ite.genome import score_gait
from hexagait.methods.ite.map_file import read_map
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.condition import Condition
from hexagait.model.damage import KINDS, Damage
from hexagait.sim.episode import Setup
from hexagait.study import StudyRun, files, read_results

#: One spec of every kind, and the legs each policy walks without.
SPECS = {
    "lost": ("lost:4", (4,), (4,)),
    "weak": ("weak:4=0.3", (), (4,)),
    "slow": ("slow:0=0.5", (), (0,)),
    "locked": ("locked:2.cf=0.3", (), (2,)),
    "free": ("free:4.cf", (), (4,)),
    "short": ("short:0=0.5", (), (0,)),
}


@pytest.fixture(scope="module")
def tiny_map(tmp_path_factory):
    return write_tiny_map(tmp_path_factory.mktemp("map") / "map.csv")


def test_every_kind_is_covered():
    assert set(SPECS) == set(KINDS)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("policy", ("keep", "drop"))
def test_ite_takes_every_damage_under_both_policies(kind, policy, tiny_map, tmp_path):
    spec, keep_lost, drop_lost = SPECS[kind]
    out = tmp_path / "ite"
    args = ["ite", "--damage", spec, "--policy", policy, "--map", str(tiny_map)]
    r = CliRunner().invoke(main, [*args, "--max-trials", "1", "--out", str(out), "--json"])
    assert r.exit_code == 0, r.stderr
    s = json.loads(r.stdout)
    lost = keep_lost if policy == "keep" else drop_lost
    assert s["amputated"] == list(lost)
    if kind == "lost":  # a damage that only loses a leg is that amputation
        assert "damage" not in s and "policy" not in s
    else:
        assert s["damage"] == spec and s["policy"] == policy
    # the trial is the elite walked on the damaged robot, the policy's legs lifted
    (trial,) = s["history_r_gp"]
    j = s["best"]["map_row"] if s["best"] else 0
    condition = Condition(Damage.parse([spec]), policy)
    assert score_gait(read_map(tiny_map).gaits[j], condition, Setup()).r_gp == trial
    saved = json.loads((out / "ite.json").read_text())["config"]
    assert kind == "lost" or (saved["damage"] == spec and saved["policy"] == policy)


def test_ite_damage_changes_the_trial_and_the_default_out_names_the_point(
    tiny_map, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    args = ["ite", "--map", str(tiny_map), "--max-trials", "1", "--json"]
    weak = json.loads(CliRunner().invoke(main, [*args, "--damage", "weak:4=0.2"]).stdout)
    intact = json.loads(CliRunner().invoke(main, [*args, "--damage", "weak:4=1"]).stdout)
    assert weak["out"].endswith("weak4=0.2-keep-seed0")
    assert weak["r_gp"] != intact["r_gp"]
    r = CliRunner().invoke(main, ["ite", "--map", str(tiny_map), "--damage", "weak:4=2"])
    assert r.exit_code == 2 and "--damage" in r.stderr and "fraction" in r.stderr


def _with_ite(map_path):
    from dataclasses import replace

    return replace(
        TINY, methods=(*TINY.methods, "ite"), maps=(map_path,), ite=IteParams(max_trials=2)
    )


def test_the_severity_study_runs_ite_under_keep_and_drop_on_paired_seeds(tiny_map, tmp_path):
    got = [
        t
        for t in StudyRun(_with_ite(tiny_map), Setup(), tmp_path).tasks()
        if t.kind == "ite" and t.damage
    ]
    assert [(t.damage.spec, t.policy, t.run) for t in got] == [
        (point, policy, 0) for point in ("weak:4=1", "weak:4=0.5") for policy in ("keep", "drop")
    ]
    assert len({t.seed for t in got}) == 1  # the site's stream: every point and policy
    assert next(
        t for t in got if t.damage.spec == "weak:4=0.5" and t.policy == "drop"
    ).scenario.lost == (4,)


def test_adding_ite_to_a_finished_severity_study_runs_only_ite(tiny_map, tmp_path, monkeypatch):
    src = tmp_path / "without-ite"
    run_tiny_study(TINY, src)
    out = tmp_path / "with-ite"
    shutil.copytree(src, out)
    kept = {p.name: p.read_bytes() for p in (out / "runs").glob("*.json")}
    ran = only_runner(monkeypatch, "ite")
    run_tiny_study(_with_ite(tiny_map), out, resume=True)
    # the amputation scenario's ite run and one per damage point and policy
    assert sorted((t.damage.spec if t.damage else "", t.policy) for t in ran) == sorted(
        [("", "")] + [(p, q) for p in ("weak:4=1", "weak:4=0.5") for q in ("keep", "drop")]
    )
    assert {p.name: p.read_bytes() for p in (out / "runs").glob("*.json") if p.name in kept} == kept
    rows = read_results(out / "results.csv")
    ite_rows = [r for r in rows if r.method == "ite" and r.damage]
    assert {(r.damage, r.policy) for r in ite_rows} == {
        (p, q) for p in ("weak:4=1", "weak:4=0.5") for q in ("keep", "drop")
    }
    assert all(1 <= r.trials <= 2 for r in ite_rows)  # its trials column
    others = [
        line
        for line in (out / "results.csv").read_text().splitlines()
        if not line.startswith("ite,")
    ]
    before = (src / "results.csv").read_text().splitlines()
    assert others == before  # every other row as it was
    # at the identity point, drop has nothing to give up: the same run as keep
    study = files.load_study(out)
    (keep,) = study.select_damage("weak:4=1", "keep", "ite")
    (drop,) = study.select_damage("weak:4=1", "drop", "ite")
    assert keep.r_gp == drop.r_gp and keep.trials == drop.trials
    # its rows in the severity study's tables, with the trials
    from hexagait.figures.damage import write_damage_table
    from hexagait.figures.tables import write_table1

    md = write_damage_table(study, tmp_path).read_text()
    (weak,) = study.select_damage("weak:4=0.5", "keep", "ite")
    (dropped,) = study.select_damage("weak:4=0.5", "drop", "ite")
    line = next(x for x in md.splitlines() if x.startswith("| weak:4=0.5 | IT&E |"))
    assert line.endswith(f"| {weak.trials:.0f} / {dropped.trials:.0f} |")
    write_table1(study, tmp_path)
    table = (tmp_path / "table1.csv").read_text().splitlines()
    assert any(x.startswith("4,weak:4=0.5,drop,ite,") for x in table)
