"""IT&E as the study's fourth method (issue 14): rows with trials, identity, resume."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import run_tiny_study, tiny_study_config

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.infra.parallel import make_executor
from hexagait.methods.ite.map_file import MAP_COLUMNS
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.rhythm import REFERENCE_GAITS
from hexagait.sim.episode import Setup
from hexagait.study import StudyConfig, files, load_study, read_record, read_results, run_study

# Three elites: the reference gaits with made-up descriptors and intact r_GP (the trials walk
# them on the damaged robot for real). phi3 is 0 in each, as in a map of the rhythm genome.
_DUTY = ((0.5,) * 6, (0.75,) * 6, (1.0, 0.75, 0.75, 1.0, 0.75, 0.75))


def write_tiny_map(path):
    cols: dict[str, list[float]] = {c: [] for c in MAP_COLUMNS}
    for k, (gait, duty) in enumerate(zip(REFERENCE_GAITS.values(), _DUTY, strict=True)):
        shift = gait.phases[3]
        phases = [(p - shift) % (2 * math.pi) for p in gait.phases]
        cols["cell"].append(k)
        for i in range(6):
            cols[f"phi{i}"].append(phases[i])
            cols[f"stride{i}"].append(1.0)
            cols[f"lift{i}"].append(1.0)
            cols[f"duty{i}"].append(duty[i])
        cols["swing"].append(gait.swing)
        cols["r_gp"].append(2400.0 - 300.0 * k)
        cols["speed"].append(0.15 - 0.03 * k)
    path.parent.mkdir(parents=True, exist_ok=True)
    logs.write_columns(path, {c: np.array(v, dtype=float) for c, v in cols.items()})
    return path


def tiny(map_path, methods=("adapt", "miguel", "evolve", "ite")):
    return tiny_study_config(
        runs=2,
        methods=methods,
        top=2,
        maps=() if map_path is None else (map_path,),
        ite=IteParams(max_trials=2),
    )


@pytest.fixture(scope="module")
def ite_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("ite-study")
    bmap = write_tiny_map(root / "map" / "map.csv")
    data = run_tiny_study(tiny(bmap), root / "study")
    return root, bmap, data


def test_a_study_with_ite_gives_rows_with_trials_for_every_method(ite_study):
    root, _, data = ite_study
    out = root / "study"
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[-2:] == ["trials", "replicate"]
    rows = read_results(out / "results.csv")
    # one map: IT&E's runs on it are one result, so the study makes one (``varies_by``)
    assert [r.method for r in rows] == ["adapt"] * 2 + ["miguel"] * 2 + ["evolve"] * 2 + ["ite"]
    evaluations = json.loads((out / "experiment.json").read_text())["evolutions"]["4"]
    for r in rows:
        expected = {"adapt": 0, "miguel": 0, "evolve": evaluations["evaluations"]}
        if r.method == "ite":
            assert 1 <= r.trials <= 2
        else:
            assert r.trials == expected[r.method]
    for r in (r for r in rows if r.method == "ite"):
        record = read_record(files.record_file(out, f"ite-leg4-run{r.run:02d}"))
        s = record["summary"]
        assert s["trials"] == r.trials == len(s["history"])
        assert r.r_gp == s["r_gp"] == max(h["r_gp"] for h in s["history"] if h["r_gp"])
        assert np.isnan(r.phases[4]) and r.phases[3] == 0.0 and r.path.is_file()
        assert len(logs.read_columns(r.path)["x"]) == 5 * 222
        assert "map" in record["identity"] and "adapt" not in record["identity"]
    study = load_study(out)
    assert [len(h) for h in study.trial_histories[(4,)]] == [
        r.trials for r in rows if r.method == "ite"
    ]
    assert data["summary"]["4"]["ite"]["trials"] >= 1


def test_ite_is_deterministic_across_executors_and_workers(ite_study, tmp_path):
    root, bmap, _ = ite_study
    config = tiny(bmap, ("adapt", "ite"))
    with make_executor("local", workers=2) as ex:
        run_study(config, Setup(), tmp_path / "two", ex)
    ref = {r.run: r for r in read_results(root / "study" / "results.csv") if r.method == "ite"}
    got = [r for r in read_results(tmp_path / "two" / "results.csv") if r.method == "ite"]
    assert len(got) == 1  # one map: one result
    for r in got:
        assert (r.seed, r.r_gp, r.trials) == (ref[r.run].seed, ref[r.run].r_gp, ref[r.run].trials)
    name = "paths/ite-leg4-run00.csv"
    assert (tmp_path / "two" / name).read_bytes() == (root / "study" / name).read_bytes()


def test_adding_ite_keeps_the_other_runs_and_a_new_map_is_refused(ite_study, tmp_path):
    root, bmap, _ = ite_study
    out = tmp_path / "study"
    with make_executor("inline") as ex:
        run_study(tiny(None, ("adapt", "miguel")), Setup(), out, ex)
    before = {p.name: p.read_bytes() for p in (out / "runs").glob("*.json")}
    done = []
    run_tiny_study(
        tiny(bmap, ("adapt", "miguel", "ite")), out, resume=True, progress=lambda *p: done.append(p)
    )
    assert done[0] == ("runs", 3 + 4, 3 + 5)  # the reference gaits and adapt, miguel kept; one ite
    for name, data in before.items():
        assert (out / "runs" / name).read_bytes() == data
    other = write_tiny_map(tmp_path / "other" / "map.csv")
    other.write_text(other.read_text().replace("2400", "2500"))
    with pytest.raises(ValueError, match="map"), make_executor("inline") as ex:
        run_study(tiny(other, ("adapt", "ite")), Setup(), out, ex, resume=True)
    with make_executor("inline") as ex:  # without ite, its runs need no map
        run_study(tiny(None, ("adapt",)), Setup(), out, ex, resume=True)


def test_ite_without_a_map_is_one_line_naming_map(tmp_path):
    with pytest.raises(ValueError, match="`map`"):
        StudyConfig(methods=("adapt", "ite"))
    r = CliRunner().invoke(main, ["experiment", "--methods", "ite", "--out", str(tmp_path)])
    assert r.exit_code == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "--map" in r.stderr
    missing = tmp_path / "nothing.csv"
    r = CliRunner().invoke(
        main, ["experiment", "--map", str(missing), "--out", str(tmp_path / "s")]
    )
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "nothing.csv" in r.stderr


def test_an_old_record_without_trials_loads_and_resumes(ite_study, tmp_path):
    out = tmp_path / "study"
    config = replace(tiny(None, ("adapt", "evolve")), runs=1)
    with make_executor("inline") as ex:
        run_study(config, Setup(), out, ex)
    for path in (out / "runs").glob("*.json"):  # as written before the column existed
        record = json.loads(path.read_text())
        del record["row"]["trials"]
        path.write_text(json.dumps(record))
        assert read_record(path)["row"]["trials"] is None
    lines = (out / "results.csv").read_text().splitlines()
    assert lines[0].endswith(",trials,replicate")
    (out / "results.csv").write_text("".join(ln.rsplit(",", 2)[0] + "\n" for ln in lines))
    old = read_results(out / "results.csv")
    assert len(old) == 3 and all(math.isnan(r.trials) for r in old)
    done = []
    with make_executor("inline") as ex:
        run_study(
            config,
            Setup(),
            out,
            ex,
            resume=True,
            progress=lambda phase, d, total: done.append((phase, d, total)),
        )
    assert done[0] == ("runs", 4, 4)
    rows = read_results(out / "results.csv")
    evaluations = json.loads((out / "experiment.json").read_text())["evolutions"]["4"]
    assert [r.trials for r in rows] == [0] + [evaluations["evaluations"]] * 2


def test_the_trials_figure_draws_all_four_methods(ite_study, tmp_path):
    from matplotlib.figure import Figure

    from hexagait.analysis.trials import best_so_far, trial_curves
    from hexagait.figures.trials import draw_trials, fig_trials

    assert np.array_equal(
        best_so_far(np.array([np.nan, 2.0, 1.0, 3.0])), [np.nan, 2.0, 2.0, 3.0], equal_nan=True
    )
    x, curves = trial_curves([np.array([1.0, 3.0]), np.array([2.0])])
    assert list(x) == [1, 2] and curves.tolist() == [[1.0, 3.0], [2.0, 2.0]]
    root, _, _ = ite_study
    study = load_study(root / "study")
    ax = Figure().subplots()
    draw_trials(ax, study, (4,))
    labels = " ".join(t.get_text() for t in ax.get_legend().get_texts())
    for name in ("Miguel", "proposed", "evolution", "IT&E"):
        assert name in labels
    assert fig_trials(study, tmp_path).is_file()


def test_several_maps_spread_the_runs_and_a_resume_keeps_each_runs_map(ite_study, tmp_path):
    """With R maps, ite run r adapts from map r mod R: its record names the map and its
    identity holds that map's digest, so a resume with the maps in another order is refused
    (naming map) and one with the same maps keeps every run."""
    root, bmap, _ = ite_study
    other = write_tiny_map(tmp_path / "other" / "map.csv")
    other.write_text(other.read_text().replace("2400", "1000"))  # another prior, another GP
    third = write_tiny_map(tmp_path / "third" / "map.csv")
    third.write_text(third.read_text().replace("2400", "1700"))
    config = replace(tiny(bmap, ("ite",)), runs=3, maps=(bmap, other, third))
    out = tmp_path / "two-maps"
    with make_executor("inline") as ex:
        run_study(config, Setup(), out, ex)
    records = [read_record(files.record_file(out, f"ite-leg4-run{r:02d}")) for r in range(3)]
    assert [rec["summary"]["map_index"] for rec in records] == [0, 1, 2]
    assert len({json.dumps(rec["identity"], sort_keys=True) for rec in records}) == 3
    one = {r.run: r for r in read_results(root / "study" / "results.csv") if r.method == "ite"}
    rows = {r.run: r for r in read_results(out / "results.csv")}
    assert rows[0].r_gp == one[0].r_gp  # run 0 is on the first map in both studies
    manifest = json.loads((out / "experiment.json").read_text())
    assert [m["path"] for m in manifest["map"]] == [str(bmap), str(other), str(third)]
    assert manifest["config"]["map"] == [str(bmap), str(other), str(third)]
    done = []
    with make_executor("inline") as ex:
        run_study(config, Setup(), out, ex, resume=True, progress=lambda *a: done.append(a))
    assert done[0] == ("runs", 3 + 3, 3 + 3)
    swapped = replace(config, maps=(other, bmap, third))
    with pytest.raises(ValueError, match="map"), make_executor("inline") as ex:
        run_study(swapped, Setup(), out, ex, resume=True)
    missing = tmp_path / "missing.csv"  # --map is repeatable: the second one is read too
    r = CliRunner().invoke(
        main,
        ["experiment", "--map", str(bmap), "--map", str(missing), "--out", str(tmp_path / "s")],
    )
    assert r.exit_code == 2 and "missing.csv" in r.stderr


def test_ite_report_judges_the_rows_against_the_evolutions_median(ite_study, tmp_path):
    from hexagait.study.ite_report import gap_tests, ite_cells, target, trials_to

    assert trials_to(np.array([np.nan, 1.0, 3.0, 2.0]), 2.5) == 3.0
    assert trials_to(np.array([1.0]), 2.0) == math.inf
    assert target((0,)) == (0.9, 5) and target((0, 3)) == (0.8, 15)
    root, _, _ = ite_study
    study = load_study(root / "study")
    (cell,) = ite_cells(study)
    evolve = [r.r_gp for r in study.select((4,), "evolve", ok_only=True)]
    ite = [r for r in study.select((4,), "ite")]
    assert cell.legs == (4,) and cell.runs == 1 == len(ite) and cell.maps == 1
    assert cell.evolution_median == float(np.median(evolve))
    assert cell.r_gp.point == float(np.median([r.r_gp for r in ite if r.ok]))
    needed = [trials_to(h, 0.9 * cell.evolution_median) for h in study.trial_histories[(4,)]]
    assert cell.trials_to_target == float(np.median(needed))
    assert cell.reached == sum(math.isfinite(n) for n in needed)
    assert cell.posterior_shift.point >= 0
    assert cell.per_map == (cell.r_gp.point,)  # one map: its runs' median
    (same,) = gap_tests(study, study)  # a study against itself: A12 one half
    assert same.r_gp.a12.point == 0.5
    out = tmp_path / "ite.md"
    r = CliRunner().invoke(
        main, ["ite-report", str(root / "study"), "--gap", str(root / "study"), "--out", str(out)]
    )
    assert r.exit_code == 0, r.stderr
    text = out.read_text()
    assert "IT&E / evolution" in text and "A12" in text and text == r.stdout
    r = CliRunner().invoke(main, ["ite-report", str(root / "study"), "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["study"][0]["legs"] == [4]


def test_no_two_runs_that_enter_a_statistic_are_one_result_by_construction(ite_study, tmp_path):
    """Every statistic counts independent results: a method whose runs differ only by their
    map (``varies_by`` 'map': M-BOA on one map is deterministic) gets one run per map, at most
    ``--runs``; the same map given twice is refused; and the fact itself holds: two seeds on
    one map give the same adaptation."""
    from hexagait.methods.ite.map_file import read_map
    from hexagait.methods.ite.mboa_run import run_ite
    from hexagait.model.condition import Condition
    from hexagait.study.methods import METHODS
    from hexagait.study.runner import StudyRun
    from hexagait.study.tasks import map_index

    root, bmap, _ = ite_study
    other = write_tiny_map(tmp_path / "other" / "map.csv")
    other.write_text(other.read_text().replace("2400", "1000"))
    config = replace(tiny(bmap, ("ite", "ite+rules")), runs=5, maps=(bmap, other))
    tasks = StudyRun(config, Setup(), tmp_path / "s").tasks()
    for name, e in METHODS.items():
        runs = [t for t in tasks if t.method == name]
        if e.varies_by == "map":
            keys = [(t.legs, t.damage, t.policy, map_index(t.run, 2)) for t in runs]
            assert len(keys) == len(set(keys)) == 2  # one per map and scenario
        else:
            assert len({(t.legs, t.damage, t.policy, t.seed) for t in runs}) == len(runs)
    same = replace(config, maps=(bmap, tmp_path / "copy.csv"))
    (tmp_path / "copy.csv").write_bytes(bmap.read_bytes())
    with pytest.raises(ValueError, match="same map"):
        _ = StudyRun(same, Setup(), tmp_path / "t").map_digests
    params = IteParams(max_trials=2)
    a, _ = run_ite(read_map(bmap), Condition.of((4,)), 0, Setup(), params)
    b, _ = run_ite(read_map(bmap), Condition.of((4,)), 1, Setup(), params)
    assert a["r_gp"] == b["r_gp"] and a["trials"] == b["trials"]
