import csv
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import STUDY_TABLES, run_tiny_study, study_figures, study_fixture, tiny_study_config

from hexagait.analysis.stats import statistics
from hexagait.cli import main
from hexagait.infra import logs
from hexagait.infra.parallel import make_executor
from hexagait.sim.episode import Setup
from hexagait.study import RESULT_COLUMNS, StudyConfig, read_results, run_seed, run_study

TINY = tiny_study_config()


def test_run_seeds_derive_from_the_root_and_differ_between_runs():
    a = run_seed(0, "adapt", (0,), 3)
    assert a == run_seed(0, "adapt", (0,), 3)
    others = {
        run_seed(0, "miguel", (0,), 3),
        run_seed(0, "adapt", (4,), 3),
        run_seed(0, "adapt", (0,), 4),
        run_seed(1, "adapt", (0,), 3),
    }
    assert a not in others and len(others) == 4


def test_statistics_are_table_1s():
    s = statistics([1.0, 2.0, 6.0, None])
    assert s == {
        "min": 1.0,
        "max": 6.0,
        "median": 2.0,
        "mean": 3.0,
        "std": pytest.approx(np.std([1, 2, 6])),
        "n": 3,
    }


def test_study_config_validation():
    with pytest.raises(ValueError, match="methods"):
        StudyConfig(methods=("adapt", "gallop"))
    with pytest.raises(ValueError):
        StudyConfig(scenarios=((0, 4),))  # one functional leg left on the left side


tiny_study = study_fixture("study", TINY)


def test_tiny_study_writes_the_contract(tiny_study):
    out, data = tiny_study
    rows = read_results(out / "results.csv")
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == RESULT_COLUMNS
    assert [r.method for r in rows] == ["adapt", "miguel", "evolve", "evolve", "evolve"]
    for r in rows:
        assert r.legs == (4,) and np.isnan(r.phases[4]) and r.phases[3] == pytest.approx(0.0)
        assert r.path is not None
        path = logs.read_columns(r.path)
        assert len(path["x"]) == 5 * 222  # the scored window
        assert np.isclose(path["r_cum"][-1], np.sum(path["r"]), rtol=1e-6)
    adapt = rows[0]
    assert math.isfinite(adapt.amputation_phase) and adapt.settled in (0.0, 1.0)
    assert rows[2].r_gp >= rows[3].r_gp >= rows[4].r_gp  # evolution's best first
    for gait in ("tripod", "ripple", "wave"):
        assert "r_cum" in logs.read_columns(out / "reference" / f"{gait}.csv")
    assert (out / "evolve" / "leg4" / "individuals.csv").is_file()
    manifest = json.loads((out / "experiment.json").read_text())
    assert manifest["config"]["runs"] == 1 and "setup" in manifest
    assert data["summary"]["4"]["evolve"]["n"] == 3


def test_resume_keeps_finished_runs_and_gives_the_same_results(tiny_study, tmp_path):
    out, _ = tiny_study
    before = (out / "results.csv").read_bytes()
    calls = []
    run_tiny_study(TINY, out, resume=True, progress=lambda *p: calls.append(p))
    assert (out / "results.csv").read_bytes() == before
    assert calls[0] == ("runs", 5, 5)  # everything was already done
    with pytest.raises(ValueError, match="pass `resume`"), make_executor("inline") as ex:
        run_study(TINY, Setup(), out, ex)


def test_results_do_not_depend_on_the_number_of_workers(tiny_study, tmp_path):
    out, _ = tiny_study
    with make_executor("local", workers=2) as ex:
        run_study(TINY, Setup(), tmp_path / "two", ex)
    a = (out / "results.csv").read_text()
    assert (tmp_path / "two" / "results.csv").read_text() == a


@pytest.mark.parametrize(
    "args,needle",
    [
        (("--legs", "0,x"), "not a leg"),
        (("--legs", "0+4"), "left side"),
        (("--methods", "adapt,walk"), "methods"),
        (("--runs", "0"), "runs"),
    ],
)
def test_experiment_cli_refuses_bad_input(args, needle, tmp_path):
    r = CliRunner().invoke(main, ["experiment", *args, "--out", str(tmp_path)])
    assert r.exit_code == 2 and needle in r.stderr and r.stdout == ""


def test_a_tiny_study_plots_straight_from_its_directory(tiny_study, tmp_path):
    from hexagait.figures import plot_study

    out, _ = tiny_study
    notices: list[str] = []
    written = plot_study(out, tmp_path / "figures", "png", notice=notices.append)
    figures = study_figures(4)
    tables = list(STUDY_TABLES)
    assert notices == []
    assert sorted(p.name for p in written) == sorted(tables + [f"{f}.png" for f in figures])
    for f in figures:
        assert (tmp_path / "figures" / f"{f}.png").read_bytes().startswith(b"\x89PNG")
    # Table 1's numbers are analysis.stats.statistics of the scored runs of results.csv
    runs = read_results(out / "results.csv")
    rows = list(csv.DictReader(open(tmp_path / "figures" / "table1.csv", newline="")))
    assert [(r["legs"], r["method"]) for r in rows] == [
        ("4", "miguel"),
        ("4", "adapt"),
        ("4", "evolve"),
    ]
    for row in rows:
        mine = [r for r in runs if r.method == row["method"]]
        st = statistics(r.r_gp for r in mine if r.ok)
        assert int(row["n"]) == st["n"] and int(row["failed"]) == len(mine) - st["n"]
        for column, key in (("min", "min"), ("median", "median"), ("std_ddof0", "std")):
            assert row[column] == ("" if st[key] is None else repr(st[key]))
    assert "| 4 (" not in (tmp_path / "figures" / "table1.md").read_text()  # labels, not tags
    # every pair of rows, its columns owned by figures.tables
    from hexagait.figures.tables import PAIR_COLUMNS

    pairs = list(csv.DictReader(open(tmp_path / "figures" / "table1_pairs.csv", newline="")))
    assert tuple(pairs[0]) == PAIR_COLUMNS
    assert [(p["x"], p["y"]) for p in pairs] == [
        ("adapt", "miguel"),
        ("evolve", "miguel"),
        ("evolve", "adapt"),
    ]
    assert all(p["verdict"] in ("holds", "reversed", "not settled") for p in pairs)
    # the median's interval brackets the median; a re-plot writes the same tables
    for row in rows:
        assert float(row["median_low"]) <= float(row["median"]) <= float(row["median_high"])
    again = plot_study(out, tmp_path / "again", "png", notice=notices.append)
    for p in again:
        if p.suffix in (".md", ".csv"):
            assert p.read_bytes() == (tmp_path / "figures" / p.name).read_bytes()


def test_replicates_add_evolutions_and_rerun_nothing_else(tiny_study, tmp_path):
    import dataclasses
    import shutil

    from hexagait.study.files import REPLICATE_BESTS, load_study

    out, _ = tiny_study
    grown = tmp_path / "grown"
    shutil.copytree(out, grown)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    config = dataclasses.replace(TINY, replicates=3)
    notes: list[str] = []
    with make_executor("inline") as ex:
        data = run_study(config, Setup(), grown, ex, resume=True, note=notes.append)
    assert notes == []  # a real resume is silent; what it did is in the summary
    assert data["work"] == {
        "runs_kept": 5,
        "runs_to_run": 0,
        "evolutions": 3,
        "evolutions_started": 2,
    }
    # every file of the first study is kept byte for byte (results.csv and the manifest grow)
    for rel, content in before.items():
        if rel.name not in ("results.csv", "experiment.json", ".hexagait.lock"):
            assert (grown / rel).read_bytes() == content, rel
    assert sorted(p.name for p in (grown / "evolve").iterdir()) == [
        "leg4",
        "leg4-evo01",
        "leg4-evo02",
    ]
    runs = read_results(grown / "results.csv")
    evolve = [r for r in runs if r.method == "evolve"]
    assert [(r.replicate, r.run) for r in evolve] == [
        (e, e * 3 + k) for e in range(3) for k in range(3)
    ]
    assert len({r.seed for r in evolve}) == 3  # distinct seeds, replicate 0's as before
    assert {r.seed for r in evolve if r.replicate == 0} == {run_seed(0, "evolve", (4,), 0)}
    # the old rows are unchanged
    old = (out / "results.csv").read_text().splitlines()
    assert set(old) <= set((grown / "results.csv").read_text().splitlines())
    study = load_study(grown)
    assert [r.run for r in study.select((4,), "evolve")] == [0, 1, 2]  # the thesis's row
    bests = study.select((4,), REPLICATE_BESTS)
    assert [(r.replicate, r.run) for r in bests] == [(0, 0), (1, 3), (2, 6)]
    assert data["summary"]["4"][REPLICATE_BESTS]["n"] == 3
    assert data["summary"]["4"]["evolve"]["n"] == 3
    # and a re-run of the grown study changes nothing
    results = (grown / "results.csv").read_bytes()
    with make_executor("inline") as ex:
        run_study(config, Setup(), grown, ex, resume=True)
    assert (grown / "results.csv").read_bytes() == results


def test_results_written_before_the_replicate_column_still_load(tiny_study, tmp_path):
    out, _ = tiny_study
    lines = (out / "results.csv").read_text().splitlines()
    old = tmp_path / "results.csv"
    old.write_text("\n".join(line.rsplit(",", 1)[0] for line in lines) + "\n")
    assert [r.replicate for r in read_results(old)] == [0] * 5


def test_the_thesis_scenarios_are_the_study_default_and_its_table_order():
    from hexagait.model.scenario import THESIS_SCENARIOS
    from hexagait.study import StudyConfig

    assert THESIS_SCENARIOS == ((0,), (4,), (2,))  # thesis 5.5: FL, ML, HL
    assert StudyConfig().scenarios == THESIS_SCENARIOS
