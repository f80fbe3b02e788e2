"""Two fidelities (docs/fidelity.md, "Search cheap, judge accurate"): a search's episodes on
``--search-sim``, every reported r_GP on ``--sim``, the judge."""

import hashlib
import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import needs_mujoco

from hexagait.cli import main
from hexagait.infra.parallel import make_executor
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.evolution.run import run_evolution
from hexagait.methods.scoring import score_rhythm
from hexagait.model.condition import Condition
from hexagait.model.rhythm import GaitRhythm
from hexagait.sim.config import (
    FAST_SEARCH,
    SEARCH_PRESETS,
    SimConfig,
    apply_search_options,
    search_options,
)
from hexagait.sim.episode import Setup, simulation

TINY = ["--leg", "0", "--generations", "2", "--population", "6", "--min-population", "3"]
TINY += ["--executor", "inline"]


def _digests(root):
    return {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != ".hexagait.lock"
    }


def test_fast_is_one_preset_of_named_settings_applied_over_the_judge():
    assert SEARCH_PRESETS["fast"] == FAST_SEARCH
    assert search_options(["fast", "physics_dt=0.0025"]) == (*FAST_SEARCH, "physics_dt=0.0025")
    judge = SimConfig(ground_friction=1.5)
    config, _ = apply_search_options(["fast"], judge, Setup().morphology)
    assert (config.engine, config.mujoco_integrator) == ("mujoco", "implicitfast")
    assert config.ground_friction == 1.5  # the judge's other settings are the search's too
    assert config.physics_dt == judge.physics_dt


def test_an_unknown_search_sim_name_is_the_sim_error_naming_the_flag_and_the_preset(tmp_path):
    runner = CliRunner()
    sim = runner.invoke(main, ["evolve", *TINY, "--sim", "nope=1", "--out", str(tmp_path / "a")])
    search = runner.invoke(
        main, ["evolve", *TINY, "--search-sim", "nope=1", "--out", str(tmp_path / "b")]
    )
    assert sim.exit_code == search.exit_code == 2
    (sim_line,) = sim.output.strip().splitlines()
    (search_line,) = search.output.strip().splitlines()
    assert sim_line.startswith("hexagait: error: --sim 'nope' is not a setting; valid names:")
    assert search_line == sim_line.replace("--sim", "--search-sim") + "; or a preset: fast"
    bare = runner.invoke(main, ["map", "--search-sim", "quick", "--out", str(tmp_path / "c")])
    assert bare.exit_code == 2
    assert bare.output.startswith("hexagait: error: --search-sim 'quick': expected NAME=VALUE")
    assert bare.output.strip().endswith("; or a preset: fast")
    for command in ("evolve", "map", "experiment"):
        assert "--search-sim" in runner.invoke(main, [command, "--help"]).output


def test_a_process_keeps_one_simulation_per_engine():
    pytest.importorskip("mujoco")
    bullet, mj = Setup(), Setup(sim=SimConfig(engine="mujoco"))
    a = simulation(bullet)
    b = simulation(mj)
    assert simulation(bullet) is a and simulation(mj) is b
    c = simulation(Setup(sim=SimConfig(engine="mujoco", mujoco_integrator="implicitfast")))
    assert c is not b and simulation(bullet) is a  # same engine, other settings: replaced


def test_without_search_sim_an_evolution_writes_todays_files(tmp_path):
    """--search-sim given as the judge's own settings is not "without": the files of a run
    without the flag carry no search entry at all."""
    runner = CliRunner()
    r = runner.invoke(main, ["evolve", *TINY, "--out", str(tmp_path / "a")])
    assert r.exit_code == 0, r.output
    ind = (tmp_path / "a" / "individuals.csv").read_text().splitlines()[0].split(",")
    assert "search_r_gp" not in ind and "r_gp" in ind
    side = json.loads((tmp_path / "a" / "evolve.json").read_text())
    assert "search_setup" not in side["config"]
    assert "search_r_gp" not in side["summary"]["best"]
    assert all("search_best" not in p for p in side["progress"])
    # and the library's default (search=None) is the same run, file for file
    with make_executor("inline") as ex:
        run_evolution(
            EvolutionConfig(generations=2, population=6, min_population=3),
            Condition.of((0,)),
            0,
            Setup(),
            tmp_path / "b",
            ex,
        )
    assert _digests(tmp_path / "a") == _digests(tmp_path / "b")


@needs_mujoco
def test_search_fast_reports_the_judges_rewalks_and_records_both_settings(tmp_path):
    out = tmp_path / "fast"
    r = CliRunner().invoke(
        main, ["evolve", *TINY, "--search-sim", "fast", "--json", "--out", str(out)]
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.output)
    side = json.loads((out / "evolve.json").read_text())
    assert side["config"]["setup"]["sim"]["engine"] == "pybullet"
    assert side["config"]["search_setup"]["sim"]["engine"] == "mujoco"
    assert side["config"]["search_setup"]["sim"]["mujoco_integrator"] == "implicitfast"
    assert {"pybullet_api", "mujoco"} <= set(side["environment"])
    top = data["top"]
    assert data["judge_evaluations"] == len(top) == data["evaluations"]  # fewer than 30 here
    judge = [t["r_gp"] for t in top if t["r_gp"] is not None]
    assert judge == sorted(judge, reverse=True)  # ranked by the judge
    assert data["best"] == {**top[0], "reward_terms": data["best"]["reward_terms"]}
    best = data["best"]
    assert best["search_r_gp"] is not None and best["search_r_gp"] != best["r_gp"]
    # the reported r_GP is the judge's: a separate PyBullet score of the same rhythm
    phases = tuple(0.0 if p is None else p for p in best["phases"])
    again = score_rhythm(GaitRhythm(phases, data["swing"]), Condition.of((0,)), setup=Setup())
    assert again.r_gp == best["r_gp"]
    # individuals.csv: the search's r_GP of every individual, the judge's of the re-walked
    cols = (out / "individuals.csv").read_text().splitlines()
    header = cols[0].split(",")
    assert header.index("search_r_gp") == header.index("r_gp") + 1
    rows = np.array([[float(v) for v in line.split(",")] for line in cols[1:]])
    judged = rows[~np.isnan(rows[:, header.index("r_gp")])]
    assert len(judged) == len(judge)
    assert sorted(judged[:, header.index("r_gp")].tolist()) == sorted(judge)
    assert all("search_best_so_far" in p for p in side["progress"][:-1])
    assert side["progress"][-1]["judged"] == len(top)


class _Stop(Exception):
    pass


@needs_mujoco
def test_a_search_stopped_before_its_judge_step_resumes_to_the_same_files(tmp_path):
    """The judge's re-walk is a step of its own, checkpointed as the generations are."""
    config = EvolutionConfig(generations=2, population=6, min_population=3)
    judge = Setup()
    search = Setup(sim=SimConfig(engine="mujoco", mujoco_integrator="implicitfast"))

    def stop_after_the_search(entry):
        if entry["generation"] == 2 and "judged" not in entry:
            raise _Stop

    with make_executor("inline") as ex:
        run_evolution(config, Condition.of((0,)), 0, judge, tmp_path / "a", ex, search=search)
        with pytest.raises(_Stop):
            run_evolution(
                config,
                Condition.of((0,)),
                0,
                judge,
                tmp_path / "b",
                ex,
                search=search,
                on_generation=stop_after_the_search,
            )
        cut = json.loads((tmp_path / "b" / "evolve.json").read_text())
        assert cut["summary"]["best"] is None and not cut["summary"]["finished"]
        assert all(t["r_gp"] is None for t in cut["summary"]["top"])
        run_evolution(
            config, Condition.of((0,)), 0, judge, tmp_path / "b", ex, search=search, resume=True
        )
    assert _digests(tmp_path / "a") == _digests(tmp_path / "b")


@needs_mujoco
def test_a_study_searched_fast_judges_its_evolution_on_the_judge(tmp_path):
    out = tmp_path / "study"
    args = ["experiment", "--legs", "0", "--runs", "1", "--methods", "adapt,evolve"]
    args += ["--generations", "1", "--population", "4", "--min-population", "2"]
    args += ["--executor", "inline", "--search-sim", "fast", "--out", str(out)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    import csv

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert list(rows[0])[-1] == "search_r_gp"
    evolve = [x for x in rows if x["method"] == "evolve"]
    adapt = [x for x in rows if x["method"] == "adapt"]
    assert evolve and all(x["search_r_gp"] for x in evolve)
    assert all(x["search_r_gp"] == "" for x in adapt)  # the online methods run on the judge
    side = json.loads((out / "evolve" / "leg0" / "evolve.json").read_text())
    assert [float(x["r_gp"]) for x in evolve] == [t["r_gp"] for t in side["summary"]["top"]]
    assert int(evolve[0]["trials"]) == 4 + len(evolve)  # the search's and the judge's walks
    manifest = json.loads((out / "experiment.json").read_text())
    assert manifest["search_setup"]["sim"]["engine"] == "mujoco"
    assert manifest["setup"]["sim"]["engine"] == "pybullet"


@needs_mujoco
def test_a_map_searched_fast_judges_its_best_elite(tmp_path):
    pytest.importorskip("ribs")
    out = tmp_path / "map"
    args = ["map", "--evaluations", "12", "--initial", "8", "--batch", "4", "--no-plot"]
    args += ["--executor", "inline", "--search-sim", "fast", "--json", "--out", str(out)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    summary = json.loads(r.output)
    best = summary["best"]
    assert best["r_gp"] is not None and best["search_r_gp"] != best["r_gp"]
    assert "search_mean_r_gp" in summary and "mean_r_gp" not in summary
    side = json.loads((out / "map.json").read_text())
    assert side["config"]["search_setup"]["sim"]["engine"] == "mujoco"
    assert all("search_best" in p for p in side["progress"])
    from hexagait.methods.ite.genome import score_gait
    from hexagait.methods.ite.map_file import read_map

    bmap = read_map(out)
    assert bmap.r_gp[bmap.best] == best["search_r_gp"]  # the map holds the search's r_GP
    assert score_gait(bmap.gaits[bmap.best], setup=Setup()).r_gp == pytest.approx(best["r_gp"])


@needs_mujoco
def test_the_damage_studys_evolutions_search_fast_and_are_judged(tmp_path):
    out = tmp_path / "damage"
    args = ["experiment", "--methods", "evolve", "--damage", "weak:4=0.5"]
    args += ["--damage-generations", "1", "--damage-population", "3"]
    args += ["--damage-min-population", "2", "--executor", "inline", "--search-sim", "fast"]
    r = CliRunner().invoke(main, [*args, "--out", str(out)])
    assert r.exit_code == 0, r.output
    import csv

    rows = list(csv.DictReader((out / "results.csv").open()))
    assert {x["policy"] for x in rows} == {"keep", "drop"}
    for policy in ("keep", "drop"):
        side = json.loads(
            (out / "evolve" / f"weak4=0.5-{policy}-evo00" / "evolve.json").read_text()
        )
        assert side["config"]["search_setup"]["sim"]["engine"] == "mujoco"
        assert side["config"]["damage"] == "weak:4=0.5"
        mine = [x for x in rows if x["policy"] == policy]
        assert [float(x["r_gp"]) for x in mine] == [t["r_gp"] for t in side["summary"]["top"]]
        assert [float(x["search_r_gp"]) for x in mine] == [
            t["search_r_gp"] for t in side["summary"]["top"]
        ]
