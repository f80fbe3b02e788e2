"""The one registry of methods (hexagait.study.methods): every entry holds to the contract, and
a method added through the registry alone is in the study's tasks, Table 1 and a figure."""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import pytest
from conftest import run_tiny_study, tiny_study_config

import hexagait
from hexagait.model.damage import POLICIES
from hexagait.model.limp import RULE_POLICIES
from hexagait.study import files
from hexagait.study.config import policies, run_seed, seed_method
from hexagait.study.methods import (
    GAITS,
    METHODS,
    ROLES,
    TRIALS,
    MethodEntry,
    MethodResult,
    by_role,
    drawn_in,
    entry,
)
from hexagait.study.runner import StudyRun

COLOUR = re.compile(r"^#[0-9a-f]{6}$")


@pytest.mark.parametrize("name", list(METHODS))
def test_every_entry_holds_its_facts_and_a_runner(name):
    e = METHODS[name]
    assert e.name == name and e.label and COLOUR.match(e.colour)
    runner = e.load()
    assert list(inspect.signature(runner).parameters) == ["setup", "params", "task"]
    assert inspect.signature(runner).return_annotation in (MethodResult, "MethodResult")
    assert set(e.policies) <= set(RULE_POLICIES) and set(POLICIES) <= set(e.policies)
    assert e.stream in METHODS and METHODS[e.stream].seed_stream == ""
    assert not (e.online and e.evolution)  # an evolution's trials are its evaluations


def test_labels_colours_and_ranks_are_distinct():
    for fact in ("label", "colour", "rank"):
        values = [getattr(e, fact) for e in METHODS.values()]
        assert len(set(values)) == len(values), fact


def test_the_seeds_and_policies_are_the_registry_order_and_facts():
    """The registry's order is the seed order (append, never insert): the thesis's seeds."""
    assert list(METHODS)[:3] == ["adapt", "miguel", "evolve"]
    assert seed_method("ite+rules") == "adapt" and policies("adapt") == RULE_POLICIES
    assert run_seed(0, "ite+rules", (4,), 2) != run_seed(0, "ite", (4,), 2)
    with pytest.raises(ValueError, match="unknown method 'x'; known: adapt, miguel"):
        entry("x")


def test_every_role_is_played_by_one_method_and_a_hybrid_combines_registered_ones():
    for role in ROLES:
        assert [e.role for e in METHODS.values()].count(role) == 1, role
        assert METHODS[by_role(role)].role == role
    with pytest.raises(ValueError, match="no method plays the role 'x'; roles: rules"):
        by_role("x")
    with pytest.raises(ValueError, match="role: must be one of rules"):
        MethodEntry("y", "y", "#000000", online=True, runner=_toy, rank=9, role="x")
    for e in METHODS.values():
        assert set(e.combines) <= set(METHODS) - {e.name}
        if e.combines:  # a hybrid spends trials and is compared with each part at a budget
            assert e.by_trials


def test_a_figure_family_draws_the_registry_methods_in_their_places():
    """The places of a family are distinct, so its order is the registry's, not dict order."""
    families = {f for e in METHODS.values() for f in e.figures}
    for family in families:
        places = [e.figures[family] for e in METHODS.values() if family in e.figures]
        assert len(set(places)) == len(places), family
        drawn = drawn_in(family)
        assert [METHODS[m].figures[family] for m in drawn] == sorted(places)
    # the thesis's captions: the gait diagrams' rows are proposed, Miguel, evolution
    assert drawn_in(GAITS) == tuple(by_role(r) for r in ("rules", "competitor", "upper bound"))


def test_no_module_outside_the_registry_defines_which_methods_are_online():
    """One owner: no other module lists the online methods."""
    root = Path(hexagait.__file__).parent
    for path in root.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    if isinstance(target, ast.Name):
                        assert target.id != "ONLINE_METHODS", path


def _toy(setup, params, task) -> MethodResult:
    """A method that does not adapt: the tripod on the told legs."""
    from hexagait.methods.scoring import score_rhythm
    from hexagait.model.rhythm import TRIPOD

    result = score_rhythm(TRIPOD, task.condition, setup=setup)
    amp = task.scenario.damage_vector
    phases = [None if amp[i] else TRIPOD.phases[i] for i in range(len(amp))]
    return MethodResult(result, {"phases": phases, "swing": TRIPOD.swing, "cycles": 5, "trials": 0})


def test_a_method_added_through_the_registry_alone_is_in_the_tasks_table_and_figures(
    monkeypatch, tmp_path
):
    from hexagait.figures import rewards, tables
    from hexagait.figures.common import method_colour, method_label

    toy = MethodEntry(
        "toy", "toy tripod", "#123456", online=True, runner=_toy, rank=9, figures={GAITS: 3}
    )
    monkeypatch.setitem(METHODS, "toy", toy)
    config = tiny_study_config(methods=("adapt", "toy"), runs=2)
    kinds = [t.kind for t in StudyRun(config, None, tmp_path / "tasks").tasks()]
    assert kinds.count("toy") == 2 and kinds.count("adapt") == 2

    out = tmp_path / "study"
    run_tiny_study(config, out)
    study = files.load_study(out)
    assert [r.method for r in study.runs].count("toy") == 2
    assert study.methods((4,)) == ["adapt", "toy"]  # Table 1's order: the toy's rank last

    tables.write_table1(study, tmp_path / "fig")
    table = (tmp_path / "fig" / "table1.md").read_text()
    assert "| toy tripod |" in table

    assert method_label("toy") == "toy tripod" and method_colour("toy") == "#123456"
    fig = rewards.histograms_figure(study)
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    texts = [t.get_text() for legend in legends for t in legend.get_texts()]
    assert "toy tripod" in texts
    assert drawn_in(GAITS)[-1] == "toy" and "toy" not in drawn_in(TRIALS)


def test_a_method_told_nothing_is_registered_on_its_told_methods_seeds():
    """``untold`` names the method that is this one told nothing (``benchmark --detect`` runs
    it in this one's row): registered, of the same kind and seed stream, told nothing itself."""
    for e in METHODS.values():
        if not e.untold:
            continue
        u = METHODS[e.untold]
        assert u.stream == e.stream and u.online == e.online and u.needs_map == e.needs_map
        assert u.untold == "" and u.name != e.name
    assert METHODS["adapt"].untold == "adapt-detect"
    assert METHODS["ite+rules"].untold == "hybrid-detect"
