"""Every batch command on a Dask cluster writes the files it writes in this process.

Each test runs a tiny budget of one command inline and on a local cluster of two worker
processes (``shared_dask_cluster``) and compares every output file byte for byte
(docs/scale.md)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import run_tiny_study, tiny_study_config

from hexagait.cli import main
from hexagait.infra.parallel import make_executor
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.sim.episode import Setup

pytest.importorskip("distributed")


#: Wall times a file records (differ between any two runs): left out of the comparison.
WALL_TIMES = {"experiment.json": "timings_s"}


def _digest(path: Path) -> str:
    data = path.read_bytes()
    if path.name in WALL_TIMES:
        record = json.loads(data)
        del record[WALL_TIMES[path.name]]
        data = json.dumps(record, sort_keys=True).encode()
    return hashlib.sha256(data).hexdigest()


def _tree(out: Path) -> dict[str, str]:
    """SHA-256 of every file under ``out`` but the lock, by relative path."""
    return {
        str(p.relative_to(out)): _digest(p)
        for p in sorted(out.rglob("*"))
        if p.is_file() and p.name != ".hexagait.lock"
    }


def _cli(*args: str) -> None:
    r = CliRunner().invoke(main, list(args), catch_exceptions=False)
    assert r.exit_code == 0, r.stderr


def _dask(cluster) -> list[str]:
    return ["--executor", "dask", "--scheduler", cluster.scheduler_address]


def test_a_study_with_a_severity_ladder_on_dask_is_the_inline_study(shared_dask_cluster, tmp_path):
    """``experiment``: the thesis's study and the severity study in one."""
    tiny = EvolutionConfig(generations=1, population=3, min_population=2)
    config = tiny_study_config(
        methods=("adapt", "evolve"),
        damage=("weak:4=0.5",),
        damage_runs=1,
        damage_adapt_runs=1,
        damage_evolution=tiny,
    )
    run_tiny_study(config, tmp_path / "inline")
    with make_executor("dask", scheduler=shared_dask_cluster.scheduler_address) as ex:
        from hexagait.study import run_study

        run_study(config, Setup(), tmp_path / "dask", ex)
    ref = _tree(tmp_path / "inline")
    assert any(name.startswith("runs/") for name in ref) and "results.csv" in ref
    assert _tree(tmp_path / "dask") == ref


MAP = ["--evaluations", "12", "--batch", "6", "--initial", "6", "--no-plot"]


def test_a_map_and_its_rewalk_on_dask_are_the_inline_ones(shared_dask_cluster, tmp_path):
    """``map`` and ``rewalk`` (both in the same directory, which rewalk.json records)."""
    out = tmp_path / "run"
    inline = ["--executor", "inline"]
    for where, flags in (("inline", inline), ("dask", _dask(shared_dask_cluster))):
        _cli("map", *MAP, *flags, "--out", str(out / "map"))
        args = ["rewalk", "--map", str(out / "map"), "--legs", "4,0+3", "--sample", "3"]
        _cli(*args, *flags, "--out", str(out / "rewalk"))
        out.rename(tmp_path / where)
    ref = _tree(tmp_path / "inline")
    assert {"map/map.csv", "map/checkpoint.json", "rewalk/rewalk.json"} <= set(ref)
    assert _tree(tmp_path / "dask") == ref


def test_the_benchmark_on_dask_is_the_inline_benchmark(shared_dask_cluster, tmp_path):
    """``benchmark``: agents and a reference row, one task per run."""
    pytest.importorskip("gymnasium")
    args = ["benchmark", "--reference", "tripod,random", "--damage", "lost:1", "--runs", "2"]
    args += ["--budget", "2"]
    _cli(*args, "--executor", "inline", "--out", str(tmp_path / "inline"))
    _cli(*args, *_dask(shared_dask_cluster), "--out", str(tmp_path / "dask"))
    ref = _tree(tmp_path / "inline")
    assert set(ref) == {"scores.csv", "table.md", "benchmark.json"}
    assert _tree(tmp_path / "dask") == ref
    rows = (tmp_path / "dask" / "scores.csv").read_text().splitlines()[1:]
    assert [r.split(",")[:3] for r in rows] == [
        [m, "lost:1", str(run)] for m in ("tripod", "random") for run in (0, 1)
    ]


def test_the_fidelity_ladder_on_dask_is_the_inline_one(shared_dask_cluster):
    """``fidelity``'s study (``run_fidelity``) on a few walks."""
    from hexagait.checks.fidelity import Walk, run_fidelity
    from hexagait.model.rhythm import TRIPOD, WAVE

    walks = (Walk("tripod-intact", TRIPOD, ()), Walk("wave-leg4", WAVE, (4,)))
    ladder = [(0.005, 5), (0.0025, 5)]
    ref = run_fidelity(Setup(), make_executor("inline"), ladder, walks)
    with make_executor("dask", scheduler=shared_dask_cluster.scheduler_address) as ex:
        got = run_fidelity(Setup(), ex, ladder, walks)
    assert json.dumps(got, sort_keys=True) == json.dumps(ref, sort_keys=True)
