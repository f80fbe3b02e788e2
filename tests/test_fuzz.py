"""Every parser of user input under property-based fuzzing: whatever the input, it either
parses or raises the project's one-line user error (a ValueError whose message is one line;
for a file, naming it). Nothing else may escape: no TypeError, KeyError, csv.Error,
OverflowError, RecursionError, hang or traceback."""

from __future__ import annotations

import json
import string
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hexagait.cli.experiment import _scenarios
from hexagait.infra import logs
from hexagait.infra.parallel import make_executor
from hexagait.methods.adapt import AdaptParams
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.evolution.run import identity, read_checkpoint
from hexagait.methods.scoring import parse_phases
from hexagait.model.condition import Condition
from hexagait.model.legs import parse_legs
from hexagait.sim.config import apply_sim_options
from hexagait.sim.episode import Setup
from hexagait.sim.reward import load_weights
from hexagait.sim.terrain import parse_terrain
from hexagait.study import StudyConfig, read_record, read_results, run_study

FAST = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FILES = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

EVOLUTION = EvolutionConfig(generations=1, population=2, min_population=2)


def _user_error_or_ok(fn, *args, names: Path | None = None):
    """Call ``fn``; it may return or raise a one-line ValueError (naming ``names``)."""
    try:
        return fn(*args)
    except ValueError as e:
        message = str(e)
        assert message and "\n" not in message and "\r" not in message, repr(message)
        if names is not None:
            assert str(names) in message, message
        return None


# -- text options -------------------------------------------------------------------------
texty = st.text(alphabet=st.characters(codec="utf-8"), max_size=40)
numbery = st.lists(
    st.one_of(
        st.sampled_from(["-", "", " ", "nan", "inf", "-inf", "1e400", "0x1", "1_0", "٣"]),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(10**30), 10**30).map(str),
        texty,
    ),
    max_size=8,
).map(",".join)


@FAST
@given(text=st.one_of(texty, numbery), amputated=st.sets(st.integers(0, 5), max_size=2))
def test_parse_phases(text, amputated):
    out = _user_error_or_ok(parse_phases, text, amputated)
    if out is not None:
        assert len(out) == 6 and all(0 <= p < 6.283185307179587 for p in out)


leg_values = st.lists(
    st.one_of(st.integers(-(10**20), 10**20), st.text(string.digits + " +-_x", max_size=6), texty),
    max_size=6,
)


@FAST
@given(values=leg_values)
def test_parse_legs(values):
    out = _user_error_or_ok(parse_legs, values)
    if out is not None:
        assert set(out) <= set(range(6)) and list(out) == sorted(set(out))


@FAST
@given(text=st.one_of(texty, st.text(string.digits + ",+ ", max_size=20)))
def test_experiment_legs_option(text):
    out = _user_error_or_ok(_scenarios, text)
    if out is not None:
        assert out and all(set(s) <= set(range(6)) for s in out)


terrain_texts = st.one_of(
    texty,
    st.builds(
        lambda kind, a, sep, b: f"{kind}{a}{sep}{b}",
        st.sampled_from(["flat", "rough", "slope", "steps", "ROUGH", "", "x"]),
        st.sampled_from([":", "", "::", ": "]),
        st.one_of(numbery, st.floats(allow_nan=True).map(repr)),
        st.sampled_from(["", "@", "@@", "@-"]),
    ).flatmap(lambda head: st.tuples(st.just(head), numbery).map("".join)),
)


@FAST
@given(text=terrain_texts, seed=st.integers(-(10**20), 10**20))
def test_terrain_option(text, seed):
    """``--sim terrain=TEXT --sim terrain_seed=N``: a config, or the one-line error."""
    out = _user_error_or_ok(apply_sim_options, [f"terrain={text}", f"terrain_seed={seed}"])
    if out is not None:
        assert parse_terrain(out[0].terrain).kind in ("flat", "rough", "slope", "steps")


# -- files ------------------------------------------------------------------------------------
json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**400), 10**400)
    | st.floats(allow_nan=False)
    | st.text(max_size=10),
    lambda children: (
        st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5)
    ),
    max_leaves=20,
)


def _replace_leaf(doc, path: list, value):
    """``doc`` with the value at ``path`` (keys and indices) replaced."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(doc, dict):
        return {**doc, head: _replace_leaf(doc[head], rest, value)}
    copy = list(doc)
    copy[head] = _replace_leaf(doc[head], rest, value)
    return copy


def _paths(doc, prefix=()):
    yield list(prefix)
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:3]):
            yield from _paths(v, (*prefix, i))


def _mutations(valid: bytes):
    """Damage as it happens: a truncation, a replaced byte range, arbitrary bytes."""
    n = len(valid)
    return st.one_of(
        st.integers(0, n).map(lambda k: valid[:k]),
        st.tuples(st.integers(0, n), st.integers(0, 8), st.binary(max_size=8)).map(
            lambda t: valid[: t[0]] + t[2] + valid[t[0] + t[1] :]
        ),
        st.binary(max_size=200),
        json_values.map(lambda v: json.dumps(v).encode()),
    )


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A tiny real study: a results.csv, run records and an evolution checkpoint to damage."""
    out = tmp_path_factory.mktemp("fuzz-study")
    config = StudyConfig(
        scenarios=((4,),),
        runs=1,
        methods=("adapt", "evolve"),
        adapt=AdaptParams(max_cycles=9),
        evolution=EVOLUTION,
        top=1,
    )
    with make_executor("inline") as ex:
        run_study(config, Setup(), out, ex)
    return out


def _csv_cell_damage(valid: bytes):
    """One cell of a valid CSV replaced by any text (commas and quotes included)."""
    rows = [line.split(",") for line in valid.decode().splitlines()]

    def damage(t: tuple[int, int, str]) -> bytes:
        r, c, text = t
        copy = [list(row) for row in rows]
        copy[r % len(copy)][c % len(copy[r % len(copy)])] = text
        return ("\n".join(",".join(row) for row in copy) + "\n").encode()

    return st.tuples(st.integers(0, 10**6), st.integers(0, 10**6), texty).map(damage)


def _json_leaf_damage(valid: bytes):
    """One part of a valid JSON document replaced by any JSON value."""
    doc = json.loads(valid)
    where = st.sampled_from(list(_paths(doc)))
    return st.tuples(where, json_values).map(
        lambda t: json.dumps(_replace_leaf(doc, t[0], t[1])).encode()
    )


def _fuzz_file(tmp_path: Path, name: str, content: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(content)
    return path


VALID_WEIGHTS = b'{"alpha": [1, 1, 1, 1, 1], "beta": [1.0, 2.0, 3.0, 4.0, 5.0]}'
weights_file = st.one_of(
    _mutations(VALID_WEIGHTS),
    _json_leaf_damage(VALID_WEIGHTS),
    st.fixed_dictionaries(
        {}, optional={"alpha": json_values, "beta": json_values, "name": json_values}
    ).map(lambda d: json.dumps(d).encode()),
)


@FILES
@given(content=weights_file)
def test_load_weights(content, tmp_path):
    path = _fuzz_file(tmp_path, "weights.json", content)
    w = _user_error_or_ok(load_weights, str(path), names=path)
    if w is not None:
        assert len(w.alpha) == len(w.beta) == 5


@pytest.mark.parametrize("reader", [logs.read_columns, logs.read_header])
@FILES
@given(data=st.data())
def test_csv_columns(reader, data, study, tmp_path):
    valid = b"\n".join(
        (study / "evolve" / "leg4" / "individuals.csv").read_bytes().split(b"\n")[:4]
    )
    damaged = st.one_of(_mutations(valid), _csv_cell_damage(valid))
    path = _fuzz_file(tmp_path, "columns.csv", data.draw(damaged))
    _user_error_or_ok(reader, path, names=path)


#: A study file, how to damage it, and its reader (with the arguments after the path).
STUDY_FILES = {
    "results.csv": ("results.csv", "csv", lambda path: read_results(path)),
    "record": ("runs/adapt-leg4-run00.json", "json", lambda path: read_record(path)),
    "checkpoint": (
        "evolve/leg4/checkpoint.json",
        "json",
        lambda path: read_checkpoint(path, expected_identity()),
    ),
}


@pytest.mark.parametrize("kind", list(STUDY_FILES))
@FILES
@given(data=st.data())
def test_study_file(kind, data, study, tmp_path):
    name, form, reader = STUDY_FILES[kind]
    valid = (study / name).read_bytes()
    leaf = _csv_cell_damage(valid) if form == "csv" else _json_leaf_damage(valid)
    path = _fuzz_file(tmp_path, Path(name).name, data.draw(st.one_of(_mutations(valid), leaf)))
    out = _user_error_or_ok(reader, path, names=path)
    if kind == "checkpoint" and out is not None:
        assert out["state"].generation <= EVOLUTION.generations


def expected_identity() -> dict:
    """The identity the study's leg-4 evolution resumes with."""
    from hexagait.study import run_seed

    return identity(EVOLUTION, Condition.of((4,)), run_seed(0, "evolve", (4,), 0), Setup())
