"""The severity study (``experiment --damage``): its tasks, its columns, old records, the CLI."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import only_runner, patch_runners, run_tiny_study, study_fixture, tiny_study_config

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.methods.adapt import AdaptParams
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.miguel import MiguelParams
from hexagait.model.damage import Damage
from hexagait.model.rhythm import REFERENCE_GAITS
from hexagait.model.scenario import Scenario
from hexagait.sim.episode import Setup
from hexagait.study import (
    RESULT_COLUMNS,
    StudyConfig,
    StudyRun,
    files,
    read_results,
    run_seed,
)
from hexagait.study.tasks import Task, run_task

TINY_EVOLUTION = EvolutionConfig(generations=1, population=3, min_population=2)
TINY = tiny_study_config(
    evolution=TINY_EVOLUTION,
    top=2,
    damage=("weak:4=1.0,0.5",),
    damage_runs=1,
    damage_evolution=TINY_EVOLUTION,
)
PARAMS = {"adapt": AdaptParams(max_cycles=9), "miguel_cycles": 5, "miguel": MiguelParams()}
#: Columns naming the damage point (and its files): the rest of an identity row is intact's.
NAMING = ("damage", "policy", "path")


def test_a_ladder_expands_into_every_point_method_and_policy(tmp_path):
    config = StudyConfig(
        scenarios=(),
        methods=("adapt", "miguel"),
        damage=("weak:4=1.0,0.5", "locked:2.cf=0.3"),
        damage_runs=2,
    )
    got = [t for t in StudyRun(config, Setup(), tmp_path).tasks() if t.kind != "reference"]
    expected = [
        (point, policy, method, run)
        for point in ("weak:4=1", "weak:4=0.5", "locked:2.cf=0.3")
        for policy in ("keep", "drop", "limp")
        for method in ("adapt", "miguel")
        for run in range(2)
        if policy != "limp" or method == "adapt"  # limp is the rule method's alone
    ]
    assert [(t.damage.spec, t.policy, t.kind, t.run) for t in got] == expected
    by = {(t.damage.spec, t.policy, t.kind, t.run): t for t in got}
    assert by["weak:4=0.5", "drop", "adapt", 1].name == "adapt-weak4=0.5-drop-run01"
    assert by["weak:4=0.5", "drop", "adapt", 0].scenario.lost == (4,)  # dropped: told lost
    assert by["weak:4=0.5", "keep", "adapt", 0].scenario.lost == ()
    assert by["weak:4=1", "drop", "adapt", 0].scenario.lost == ()  # identity: nothing to drop
    # paired seeds: every point of a ladder and both policies share them; sites differ
    for method in ("adapt", "miguel"):
        for run in range(2):
            seeds = {
                by[p, pol, method, run].seed
                for p in ("weak:4=1", "weak:4=0.5")
                for pol in ("keep", "drop", "limp")
                if pol != "limp" or method == "adapt"
            }
            assert len(seeds) == 1
            assert by["locked:2.cf=0.3", "keep", method, run].seed not in seeds
    # the thesis's seeds are unchanged by the new streams
    assert run_seed(0, "adapt", (0,), 0) == 1246905493
    assert run_seed(0, "miguel", (4,), 1) == 4061161924
    assert run_seed(0, "evolve", (2,), 0) == 94197245


def test_damage_points_are_named_through_scenario():
    from hexagait.model.damage import Damage

    s = Scenario.damaged(Damage.parse(["locked:2.cf=-0.3"]), "drop")
    assert s.file_tag == "locked2.cf=-0.3-drop" and ":" not in s.file_tag
    assert Scenario.from_file_tag(s.file_tag) == s
    assert Scenario.from_file_tag("leg0") == Scenario((0,))


def _row(task: Task) -> dict:
    return dict(run_task(Setup(), PARAMS, task).row or {})


def _unnamed(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in NAMING}


def test_identity_damage_with_keep_is_the_intact_run_byte_for_byte():
    seed = 12345
    # the competitor and an evolved rhythm: the identity point equals the intact robot
    for kind, extra in (("miguel", {}), ("rescore", {})):
        if kind == "rescore":
            tripod = REFERENCE_GAITS["tripod"]
            extra = {"phases": tuple(tripod.phases), "swing": tripod.swing}
        intact = _row(Task(kind, (), 0, seed, **extra))
        for spec in ("weak:4=1", "short:0=1"):
            damage = Damage.parse([spec])
            same = _row(Task(kind, (), 0, seed, damage=damage, policy="keep", **extra))
            assert _unnamed(same) == _unnamed(intact)
            cells = [files._cell(same[c]) for c in RESULT_COLUMNS if c not in NAMING]
            assert cells == [files._cell(intact[c]) for c in RESULT_COLUMNS if c not in NAMING]
            assert same["damage"] == spec and same["policy"] == "keep"
    # the rule method needs something to be told: at an identity point it walks on, told of
    # nothing, whatever the kind, and dropping an intact leg is keeping it
    rows = [
        _row(Task("adapt", (), 0, seed, damage=Damage.parse([spec]), policy=policy))
        for spec in ("weak:4=1", "short:0=1")
        for policy in ("keep", "drop")
    ]
    assert all(_unnamed(r) == _unnamed(rows[0]) for r in rows[1:])


tiny_damage_study = study_fixture("damage-study", TINY)


def test_results_csv_has_the_damage_columns(tiny_damage_study):
    out, data = tiny_damage_study
    header = logs.read_header(out / "results.csv")
    assert tuple(header) == RESULT_COLUMNS
    assert header[-4:] == ["damage", "policy", "trials", "replicate"]
    runs = read_results(out / "results.csv")
    thesis = [r for r in runs if not r.damage]
    assert [r.method for r in thesis] == ["adapt", "miguel", "evolve", "evolve"]
    assert all(r.policy == "" and r.legs == (4,) for r in thesis)
    damaged = [(r.method, r.damage, r.policy) for r in runs if r.damage]
    assert damaged == [
        (m, point, policy)
        for point in ("weak:4=1", "weak:4=0.5")
        for m, n in (("adapt", 1), ("miguel", 1), ("evolve", 2))
        for policy in ("keep", "drop", "limp")
        for _ in range(n)
        if policy != "limp" or m == "adapt"
    ]
    study = files.load_study(out)
    assert study.scenarios() == [(4,)] and study.damage_points() == ["weak:4=1", "weak:4=0.5"]
    drop = study.select_damage("weak:4=0.5", "drop", "adapt")
    assert len(drop) == 1 and drop[0].legs == (4,) and drop[0].scenario.policy == "drop"
    assert (out / "evolve" / "weak4=0.5-drop-evo00" / "individuals.csv").is_file()
    assert "weak:4=0.5 drop" in data["summary"]
    assert list(data["summary"]["weak:4=0.5 limp"]) == ["adapt"]  # the rule method's alone


def test_old_records_without_the_columns_load_and_resume_runs_nothing(
    tiny_damage_study, tmp_path, monkeypatch
):
    src, _ = tiny_damage_study
    out = tmp_path / "old"
    config = StudyConfig(
        scenarios=TINY.scenarios,
        runs=1,
        adapt=TINY.adapt,
        miguel_cycles=5,
        evolution=TINY_EVOLUTION,
        top=2,
    )
    import shutil

    shutil.copytree(src, out)
    for path in (out / "runs").glob("*.json"):  # as written before the damage columns
        record = json.loads(path.read_text())
        if record["row"]["damage"]:
            path.unlink()
            continue
        for c in ("damage", "policy"):
            del record["row"][c]
        path.write_text(json.dumps(record))
    shutil.rmtree(out / "evolve")
    shutil.copytree(src / "evolve" / "leg4", out / "evolve" / "leg4")
    record = files.read_record(next((out / "runs").glob("adapt-*.json")))
    assert record["row"]["damage"] == "" and record["row"]["policy"] == ""
    before = _thesis_lines(src)  # the records keep their trials

    def no_run(*args):
        raise AssertionError("resume ran a finished run again")

    patch_runners(monkeypatch, lambda e: no_run)
    run_tiny_study(config, out, resume=True)
    assert (out / "results.csv").read_text().splitlines()[1:] == before
    # an old results.csv without the two columns reads as the thesis's rows
    old = tmp_path / "old-results.csv"
    header = ",".join(RESULT_COLUMNS[:-4])  # before the damage columns, trials and replicate
    old.write_text("\n".join([header, *_old_results(src)]) + "\n")
    runs = read_results(old)
    assert len(runs) == 4 and all(r.damage == "" and r.policy == "" for r in runs)


def _thesis_lines(study) -> list[str]:
    """The thesis rows of a study's results.csv (empty damage and policy cells)."""
    lines = (study / "results.csv").read_text().splitlines()[1:]
    return [line for line in lines if line.rsplit(",", 4)[1:3] == ["", ""]]


def _old_results(study) -> list[str]:
    """The thesis rows of a study's results.csv without the damage cells, the trials and the
    replicate."""
    return [line.rsplit(",", 4)[0] for line in _thesis_lines(study)]


@pytest.mark.parametrize(
    "spec,needle",
    [("weak:4=2,0.5", "outside (0, 1]"), ("bent:4=0.5", "unknown kind"), ("weak:9=1,0.5", "leg")],
)
def test_experiment_refuses_a_bad_damage_in_one_line(spec, needle, tmp_path):
    r = CliRunner().invoke(main, ["experiment", "--damage", spec, "--out", str(tmp_path)])
    assert r.exit_code == 2 and needle in r.stderr and r.stdout == ""
    assert r.stderr.count("\n") == 1 and not any(tmp_path.iterdir())


def test_plot_draws_each_ladder_and_table_1_gains_a_damage_column(tiny_damage_study, tmp_path):
    from hexagait.figures import plot_study

    out, _ = tiny_damage_study
    written = {p.name for p in plot_study(out, tmp_path, "png", notice=None)}
    assert {"damage_weak4.png", "damage.md", "table1.md", "table1.csv"} <= written
    table = (tmp_path / "table1.csv").read_text().splitlines()
    assert table[0].startswith("legs,damage,policy,method,")
    assert any(line.startswith("4,weak:4=0.5,drop,adapt,") for line in table)
    assert any(line.startswith("4,,,adapt,") for line in table)  # the thesis's rows
    md = (tmp_path / "damage.md").read_text()
    assert "## weak:4" in md and "Where drop overtakes keep" in md
    assert "Where limp beats both keep and drop" in md and "| r_GP limp |" in md


def test_table_1_of_a_study_without_damage_keeps_its_columns(tmp_path):
    from hexagait.figures.tables import TABLE_COLUMNS, write_table1
    from hexagait.study.files import LoadedStudy, Run

    runs = [
        Run("adapt", (4,), 0, 1, 1.0, "ok", np.zeros(6), 2.0, 0, 0, 1, 5, 0.1, None),
    ]
    write_table1(LoadedStudy(tmp_path, runs), tmp_path)
    assert (tmp_path / "table1.csv").read_text().splitlines()[0] == ",".join(TABLE_COLUMNS)
    assert "| damage |" not in (tmp_path / "table1.md").read_text()  # no damage column


def test_adding_limp_to_a_study_runs_only_limp_on_the_same_seeds(
    tiny_damage_study, tmp_path, monkeypatch
):
    """A severity study written before limp existed (its adapt records: keep and drop)
    resumes with limp added: keep and drop are not run again, limp runs on their seeds."""
    import shutil

    src, _ = tiny_damage_study
    out = tmp_path / "before-limp"
    shutil.copytree(src, out)
    for path in (out / "runs").glob("*-limp-*.json"):
        path.unlink()
    kept = {p.name: p.read_bytes() for p in (out / "runs").glob("*.json")}

    def limp_only(task):
        assert task.policy == "limp", f"resume ran {task.name} again"

    ran = only_runner(monkeypatch, "adapt", limp_only)
    run_tiny_study(TINY, out, resume=True)
    assert sorted(t.damage.spec for t in ran) == ["weak:4=0.5", "weak:4=1"]
    assert {p.name: p.read_bytes() for p in (out / "runs").glob("*.json") if p.name in kept} == kept
    study = files.load_study(out)
    for spec in ("weak:4=1", "weak:4=0.5"):
        (limp,) = study.select_damage(spec, "limp", "adapt")
        (keep,) = study.select_damage(spec, "keep", "adapt")
        assert limp.seed == keep.seed  # paired: the policy is not in the seed
    assert (out / "results.csv").read_text() == (src / "results.csv").read_text()
