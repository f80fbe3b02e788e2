"""Two-leg damage (issue 22, item 3): Mailer et al. 2021's failure classes on this robot as
study scenarios, each walkable and run by every method."""

import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import run_tiny_study, tiny_study_config
from test_study_ite import write_tiny_map

from hexagait.cli import main
from hexagait.methods.ite.mboa import IteParams
from hexagait.model.legs import LEFT_CHAIN, RIGHT_CHAIN, reference_leg
from hexagait.model.rules import check_walkable, relations
from hexagait.model.scenario import FAILURE_CLASSES, Scenario
from hexagait.study import files, read_results

TWO_LEG = tuple(legs for legs in FAILURE_CLASSES.values() if len(legs) == 2)
#: Around the body: front-left, middle-left, hind-left, hind-right, middle-right, front-right.
RING = (0, 4, 2, 3, 5, 1)


def test_the_classes_are_mailers_one_leg_then_two_separated_by_two_one_none():
    assert FAILURE_CLASSES["S1"] == (0,)
    gaps = {}
    for name, legs in FAILURE_CLASSES.items():
        if len(legs) == 2:
            a, b = (RING.index(leg) for leg in legs)
            d = abs(a - b)
            gaps[name] = min(d, len(RING) - d) - 1  # legs between them, the short way
    assert gaps == {"S2": 2, "S3": 1, "S4": 0}


@pytest.mark.parametrize("legs", FAILURE_CLASSES.values())
def test_each_class_is_walkable_and_every_leg_left_keeps_its_relations(legs):
    assert check_walkable(legs) == legs
    rel = relations(legs)
    alive = [leg for leg in range(6) if leg not in legs]
    # the CCARs pair the legs left across the body, every one of them when they are even
    unpaired = [leg for leg in alive if rel.contralateral[leg] is None]
    assert len(unpaired) == len(alive) % 2
    for leg in set(alive) - set(unpaired):
        partner = rel.contralateral[leg]
        assert partner in alive and rel.contralateral[partner] == leg
        assert (leg in LEFT_CHAIN) != (partner in LEFT_CHAIN)
    # the consecutive chains skip the lost legs (CCAR 4): each side's legs, hind to front
    for chain in (LEFT_CHAIN, RIGHT_CHAIN):
        side = [leg for leg in chain if leg not in legs]
        assert [rel.consecutive[leg] for leg in side] == [*side[1:], None]
    # the one reference leg: hind-right, or hind-left when it is lost
    assert Scenario(legs).reference_leg == reference_leg(legs) == (2 if 3 in legs else 3)


def test_the_classes_are_named_and_spelled_through_scenario():
    assert Scenario.from_tag("S2") == Scenario.from_tag("s2") == Scenario.from_tag("0+3")
    assert Scenario((0, 5)).failure_class == "S3" and Scenario((4,)).failure_class == ""
    assert Scenario((0, 1)).file_tag == "leg0+1" and Scenario((0, 1)).tag == "0+1"
    from hexagait.cli.experiment import _scenarios

    assert _scenarios("S1,S2,S3,S4") == tuple(FAILURE_CLASSES.values())
    r = CliRunner().invoke(main, ["experiment", "--legs", "S5", "--runs", "1"])
    assert r.exit_code == 2 and "S5" in r.stderr


@pytest.fixture(scope="module")
def two_leg_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("two-leg")
    bmap = write_tiny_map(root / "map" / "map.csv")
    config = tiny_study_config(
        scenarios=TWO_LEG,
        methods=("adapt", "miguel", "evolve", "ite"),
        top=1,
        maps=(bmap,),
        ite=IteParams(max_trials=2),
    )
    run_tiny_study(config, root / "study")
    return root / "study"


def test_every_method_runs_on_every_two_leg_class(two_leg_study):
    rows = read_results(two_leg_study / "results.csv")
    got = {(r.method, r.legs) for r in rows}
    assert got == {(m, legs) for m in ("adapt", "miguel", "evolve", "ite") for legs in TWO_LEG}
    for r in rows:
        assert r.path.is_file()
        assert math.isfinite(r.r_gp)  # each walked without failing
        assert all(np.isnan(r.phases[leg]) for leg in r.legs)
        if r.method != "miguel":  # miguel's phases are the feet's, aligned too
            assert r.phases[reference_leg(r.legs)] == 0.0
        assert r.trials == 0 if r.method in ("adapt", "miguel") else r.trials >= 1
    study = files.load_study(two_leg_study)
    assert study.scenarios() == list(TWO_LEG)  # in the classes' order
    assert set(study.trial_histories) == set(TWO_LEG)


def test_table_1_and_the_trials_figure_show_the_classes(two_leg_study, tmp_path):
    from hexagait.figures.tables import write_table1
    from hexagait.figures.trials import fig_trials

    study = files.load_study(two_leg_study)
    write_table1(study, tmp_path)
    table = (tmp_path / "table1.md").read_text()
    at = [table.index(f"| {Scenario(legs).table_label} |") for legs in TWO_LEG]
    assert at == sorted(at)  # in the classes' order
    assert fig_trials(study, tmp_path).stat().st_size > 0
