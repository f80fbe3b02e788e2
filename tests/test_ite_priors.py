"""Priors that know damage: maps built on a damaged robot (``map --leg/--damage``) and IT&E
over a set of them (``ite --priors``, ``methods.ite.priors``)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from test_study_ite import write_tiny_map

pytest.importorskip("ribs")
pytest.importorskip("sklearn")

from hexagait.cli import main  # noqa: E402
from hexagait.cli.base import run_dir  # noqa: E402
from hexagait.infra import logs  # noqa: E402
from hexagait.methods.ite.genome import score_gaits  # noqa: E402
from hexagait.methods.ite.map_file import read_map  # noqa: E402
from hexagait.methods.ite.mboa import IteParams  # noqa: E402
from hexagait.methods.ite.mboa_run import Outcome, run_ite  # noqa: E402
from hexagait.methods.ite.priors import (  # noqa: E402
    Prior,
    log_likelihood,
    prior_of,
    read_priors,
    run_priors,
)
from hexagait.model.condition import NO_DAMAGE, Condition  # noqa: E402

TINY_MAP = ["--evaluations", "8", "--initial", "8", "--batch", "8", "--executor", "inline"]


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


# -- maps on a damaged robot -----------------------------------------------------------------
@pytest.fixture(scope="module")
def damaged_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("damaged") / "leg2"
    r = cli("map", "--leg", "2", *TINY_MAP, "--no-plot", "--out", out, "--json")
    assert r.exit_code == 0, r.stderr
    return out, json.loads(r.stdout)


def test_a_damaged_map_records_its_damage_and_its_episodes_walk_the_damaged_robot(damaged_map):
    out, summary = damaged_map
    side = json.loads((out / "map.json").read_text())
    damage = {"spec": "lost:2", "policy": "keep", "lost": [2]}
    assert side["config"]["damage"] == damage and summary["damage"] == damage
    bmap = read_map(out)
    best = bmap.gaits[bmap.best]
    lost, intact = (score_gaits([best], c)[0].r_gp for c in (Condition.of((2,)), NO_DAMAGE))
    assert lost == pytest.approx(bmap.r_gp[bmap.best], abs=1e-9)
    assert intact != pytest.approx(lost)  # the map is not the intact robot's
    assert prior_of("leg2", bmap).matches(Condition.of((2,)))
    assert not prior_of("leg2", bmap).matches(Condition.of((3,)))


def test_the_damage_is_in_the_resume_identity(damaged_map, tmp_path):
    out, _ = damaged_map
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    r = CliRunner().invoke(
        main, ["map", "--leg", "3", *TINY_MAP, "--no-plot", "--out", str(copy), "--resume"]
    )
    assert r.exit_code == 2 and "damage" in r.stderr
    r = CliRunner().invoke(main, ["map", *TINY_MAP, "--no-plot", "--out", str(copy), "--resume"])
    assert r.exit_code == 2 and "damage" in r.stderr


def test_a_damaged_map_s_default_directory_is_run_dir_s():
    assert run_dir("map", Condition.of((0, 1)), 3, "-rhythm") == Path(
        "runs/map/leg0+1-rhythm-seed3"
    )


# -- prior selection -------------------------------------------------------------------------
def _shifted_map(path: Path, shift: float, factor: float) -> Path:
    """The tiny synthetic map with its duty factors moved by ``shift`` and its r_GP scaled."""
    write_tiny_map(path / MAP)
    cols = logs.read_columns(path / MAP)
    for k in range(6):
        cols[f"duty{k}"] = np.clip(cols[f"duty{k}"] + shift, 0.0, 1.0)
    cols["r_gp"] = cols["r_gp"] * factor
    logs.write_columns(path / MAP, cols)
    return path


MAP = "map.csv"


def test_a_set_of_one_map_is_ite_over_that_map_trial_for_trial(tmp_path):
    path = write_tiny_map(tmp_path / "set" / "only" / MAP)
    bmap = read_map(path)
    condition = Condition.of((2,))
    rows = [900.0, -50.0, 1500.0, 200.0, 10.0]
    outcomes = {j: Outcome(rows[j % len(rows)], 0.01 * j) for j in range(len(bmap))}
    params = IteParams(max_trials=4, stop_fraction=2.0)
    want = run_ite(bmap, condition, 1, params=params, evaluate=lambda j: outcomes[j])
    priors = read_priors(tmp_path / "set")
    got = run_priors(priors, condition, 1, params=params, evaluate=lambda k, j: outcomes[j])
    assert got == want


def test_the_cli_with_one_prior_writes_ite_s_trials_csv_byte_for_byte(tmp_path):
    """One map in the set: trials.csv is ite --map's, byte for byte (simulated: 2 trials)."""
    write_tiny_map(tmp_path / "set" / "only" / MAP)
    common = ["--leg", "2", "--max-trials", "2", "--seed", "1"]
    r = cli("ite", *common, "--map", tmp_path / "set" / "only", "--out", tmp_path / "one")
    assert r.exit_code == 0, r.stderr
    r = cli("ite", *common, "--priors", tmp_path / "set", "--out", tmp_path / "set-out")
    assert r.exit_code == 0, r.stderr
    a, b = ((tmp_path / d / "trials.csv").read_bytes() for d in ("one", "set-out"))
    assert a == b
    r = CliRunner().invoke(main, ["ite", *common])
    assert r.exit_code == 2 and "--priors" in r.stderr
    r = CliRunner().invoke(main, ["ite", *common, "--map", str(tmp_path / "one"), "--untold"])
    assert r.exit_code == 2 and "--untold needs --priors" in r.stderr


def _two_priors(tmp_path: Path) -> tuple[Prior, Prior]:
    """Two synthetic maps of different damages whose priors differ strongly: 'a' (lost:2)
    predicts the tiny map's ranking, 'b' (lost:3) its reverse, at other behaviours."""
    a = read_map(_shifted_map(tmp_path / "a", 0.0, 1.0))
    b = read_map(_shifted_map(tmp_path / "b", 0.05, 1.0))
    b = type(b)(b.cell, b.genome, b.gaits, b.duty, b.r_gp[::-1].copy(), b.speed, b.config)
    return Prior("a", a, "lost:2"), Prior("b", b, "lost:3")


def _truth(prior: Prior):
    """A fake damaged robot on which prior ``prior``'s map is exact: walking an elite of any
    map gives the performance ``prior`` predicts at that elite's behaviour."""
    m = prior.bmap

    def value(duty) -> float:
        return float(m.r_gp[int(np.argmin(((m.duty - duty) ** 2).sum(1)))])

    return value


@pytest.mark.parametrize("truth", [0, 1], ids=["a-true", "b-true"])
@pytest.mark.parametrize("told", [True, False], ids=["told-other", "untold"])
def test_prior_selection_picks_the_map_of_the_damage_it_holds(tmp_path, truth, told):
    """Trials on a robot whose truth is one prior's map end in that prior, whichever starts:
    told the other damage (a wrong start) or told nothing."""
    priors = _two_priors(tmp_path)
    value = _truth(priors[truth])

    def evaluate(k: int, j: int) -> Outcome:
        return Outcome(value(priors[k].bmap.duty[j]), 0.1)

    wrong = Condition.of((3,)) if truth == 0 else Condition.of((2,))
    params = IteParams(max_trials=5, stop_fraction=2.0)  # no early stop: five trials
    summary, history = run_priors(priors, wrong, 0, params=params, evaluate=evaluate, told=told)
    assert summary["final_prior"] == priors[truth].name
    assert [h["prior_map"] for h in history][-1] == truth
    assert "no intact map" in summary["intact_reference"]
    ll = summary["log_likelihood"]
    assert ll[truth] > ll[1 - truth]
    if told:  # the told damage's map starts, the likelihood moves away from it
        assert summary["start_prior"] == priors[1 - truth].name
        assert history[0]["prior_map"] == 1 - truth
        # one trial off the truth suffices: the second walks the true map's best elite
        assert history[1]["prior_map"] == truth
        assert history[1]["r_gp"] == priors[truth].bmap.r_gp.max()


def test_the_told_damage_s_map_starts(tmp_path):
    priors = _two_priors(tmp_path)
    for k, legs in enumerate(((2,), (3,))):
        summary, history = run_priors(
            priors,
            Condition.of(legs),
            params=IteParams(max_trials=1),
            evaluate=lambda q, j: Outcome(1000.0),
        )
        assert summary["start_prior"] == priors[k].name and history[0]["prior_map"] == k


def test_log_likelihood_is_the_gaussian_density_of_the_residuals(tmp_path):
    """One observation: log N(y - m | 0, variance + noise)."""
    from hexagait.methods.ite.mboa import initial_state, tell

    params = IteParams()
    state = initial_state(np.array([[0.5] * 6, [0.6] * 6]), np.array([1.0, 0.5]), params)
    state, _ = tell(state, 0, 0.8)
    s2 = params.variance + params.noise
    want = -0.5 * (0.8 - 1.0) ** 2 / s2 - 0.5 * np.log(2 * np.pi * s2)
    assert log_likelihood(state) == pytest.approx(want)


# -- the prior set --------------------------------------------------------------------------
def test_the_prior_classes_are_each_leg_s2_to_s4_and_mirrors_and_make_priors_builds_them():
    from hexagait.methods.ite.priors import prior_classes
    from hexagait.model.legs import MIRROR
    from hexagait.model.scenario import FAILURE_CLASSES

    classes = prior_classes()
    assert len(set(classes)) == len(classes)
    for legs in FAILURE_CLASSES.values():
        assert tuple(sorted(legs)) in classes
        assert tuple(sorted(MIRROR[leg] for leg in legs)) in classes
    assert all((leg,) in classes for leg in range(6))
    makefile = (Path(__file__).parents[1] / "Makefile").read_text()
    line = next(x for x in makefile.splitlines() if x.startswith("PRIOR_CLASSES"))
    assert line.split(":=")[1].split() == ["+".join(map(str, c)) for c in classes]


def test_the_manifest_lists_each_map_s_damage_episodes_elites_and_qd_score(damaged_map, tmp_path):
    out, summary = damaged_map
    shutil.copytree(out, tmp_path / "set" / "leg2")
    r = cli("priors-manifest", tmp_path / "set")
    assert r.exit_code == 0, r.stderr
    rows = (tmp_path / "set" / "manifest.csv").read_text().splitlines()
    assert rows[0] == "map,damage,lost,episodes,elites,qd_score,best_r_gp"
    name, damage, lost, episodes, elites, qd, best = rows[1].split(",")
    assert (name, damage, lost) == ("leg2", "lost:2", "2")
    assert int(episodes) == summary["evaluations"] and int(elites) == summary["elites"]
    assert float(qd) == summary["qd_score"] and float(best) == summary["best"]["r_gp"]
    assert [p.name for p in read_priors(tmp_path / "set")] == ["leg2"]  # the manifest is no map


def test_ite_priors_with_two_maps_writes_which_prior_each_trial_came_from(tmp_path):
    """Simulated: one trial on leg 2 over two synthetic maps, the told one (lost:2) first."""
    for name, spec in (("a", "lost:2"), ("b", "lost:3")):
        _shifted_map(tmp_path / "set" / name, 0.05 if name == "b" else 0.0, 1.0)
        side = {"config": {"map": {"genome": "rhythm"}, "damage": {"spec": spec}}}
        logs.write_json(tmp_path / "set" / name / "map.json", side)
    out = tmp_path / "out"
    r = cli("ite", "--leg", "2", "--priors", tmp_path / "set", "--max-trials", "1", "--out", out)
    assert r.exit_code == 0, r.stderr
    cols = logs.read_columns(out / "trials.csv")
    assert list(cols["prior_map"]) == [0.0]
    summary = json.loads((out / "ite.json").read_text())["summary"]
    assert summary["priors"] == ["a", "b"] and summary["start_prior"] == "a"
