"""Faults: nothing left behind (workers die with their parent), nothing lost (signals, damaged
files, a lost Dask worker), nothing run twice by accident (the --out lock, explicit --resume).

The runs are tiny; the subprocess tests drive the installed ``hexagait`` command as a user
would, and find the workers through /proc (Linux only)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import (
    HEXAGAIT,
    alive_pid,
    children_of,
    end_command,
    linux_only,
    run_tiny_study,
    start_command,
    tiny_study_config,
    wait_for,
    workers_of,
)

from hexagait.cli import main
from hexagait.infra import logs
from hexagait.infra.lock import LOCK_NAME, LockedError, OutputLock
from hexagait.infra.parallel import make_executor
from hexagait.methods.adapt import AdaptParams
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.model.condition import Condition
from hexagait.sim.episode import Setup
from hexagait.study import StudyConfig, run_study

EVOLVE = ["evolve", "--leg", "0", "--population", "6", "--min-population", "4"]
STUDY = ["experiment", "--runs", "1", "--generations", "2", "--population", "6"]
STUDY += ["--min-population", "4", "--methods", "adapt,evolve", "--legs", "0"]


# -- helpers -------------------------------------------------------------------------------
def _generation(out: Path) -> int:
    try:
        return json.loads((out / "checkpoint.json").read_text())["state"]["generation"]
    except (OSError, ValueError, KeyError):
        return -1


def _evolve_files(out: Path) -> dict[str, bytes]:
    return {
        n: (out / n).read_bytes() for n in ("individuals.csv", "evolve.json", "checkpoint.json")
    }


def _one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


def cli(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def study_reference(tmp_path_factory) -> bytes:
    """results.csv of the tiny study, uninterrupted."""
    out = tmp_path_factory.mktemp("study-ref")
    r = subprocess.run([HEXAGAIT, *STUDY, "--workers", "2", "--out", str(out)], capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    return (out / "results.csv").read_bytes()


# -- 1. workers die with their parent --------------------------------------------------------
@linux_only
@pytest.mark.parametrize(
    "args",
    [EVOLVE + ["--generations", "30"], STUDY[:2] + ["3"] + STUDY[3:]],
    ids=["evolve", "experiment"],
)
def test_kill_9_of_the_parent_takes_its_workers_along(args, tmp_path):
    proc = start_command([*args, "--workers", "2", "--out", str(tmp_path / "out")])
    try:
        assert wait_for(lambda: len(workers_of(proc.pid)) == 2, 180, proc), proc.stderr.read()
        everyone = children_of(proc.pid)  # the workers and multiprocessing's resource tracker
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert wait_for(lambda: not any(alive_pid(w) for w in everyone), 10)
    finally:
        end_command(proc)


def test_a_pool_left_by_an_exception_kills_its_busy_workers():
    pool = make_executor("local", 2)
    futures = [pool.submit(time.sleep, 60) for _ in range(2)]
    assert wait_for(lambda: len(pool.worker_pids()) == 2, 30)
    pids = pool.worker_pids()
    t0 = time.monotonic()
    with pytest.raises(ArithmeticError), pool:
        raise ArithmeticError("the parent fails")
    assert time.monotonic() - t0 < 10, "waited for the 60 s tasks"
    assert wait_for(lambda: not any(alive_pid(p) for p in pids), 10), pids
    # the pool's manager thread fails the running futures once it sees the workers gone
    assert wait_for(lambda: all(f.done() for f in futures), 10)


# -- 2. one run per --out --------------------------------------------------------------------
def test_the_lock_names_its_holder_and_a_killed_holder_releases_it(tmp_path):
    with OutputLock(tmp_path):
        assert (tmp_path / LOCK_NAME).read_text().strip() == str(os.getpid())
        with pytest.raises(LockedError, match=f"process {os.getpid()}"):
            OutputLock(tmp_path).acquire()
        config = EvolutionConfig(generations=1, population=2, min_population=2)
        with pytest.raises(LockedError), make_executor("inline") as ex:  # the library too
            from hexagait.methods.evolution.run import run_evolution

            run_evolution(config, Condition.of((0,)), 0, Setup(), tmp_path, ex)
    OutputLock(tmp_path).acquire().release()  # released on exit
    code = "import sys, time; from hexagait.infra.lock import OutputLock; "
    code += "OutputLock(sys.argv[1]).acquire(); print('held', flush=True); time.sleep(60)"
    holder = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockedError, match=f"process {holder.pid}"):
            OutputLock(tmp_path).acquire()
        holder.kill()
        holder.wait()
        OutputLock(tmp_path).acquire().release()  # the kernel released it: no manual step
    finally:
        holder.kill()
        holder.wait()


@linux_only
def test_a_second_run_into_a_live_runs_out_is_refused_and_the_first_finishes(
    study_reference, tmp_path
):
    out = tmp_path / "live"
    seconds = [
        [*STUDY, "--resume", "--out", str(out)],
        [*EVOLVE, "--generations", "2", "--out", str(out)],
    ]
    _refused_while_live([*STUDY, "--workers", "2", "--out", str(out)], out, seconds, 120)
    assert (out / "results.csv").read_bytes() == study_reference


def _refused_while_live(first_args, out, seconds, timeout: float) -> None:
    """Start ``first_args`` into ``out``; once it holds the lock, each of ``seconds`` must be
    refused at once in one line naming its PID; then the first must finish."""
    first = start_command(first_args)
    try:
        lock = out / LOCK_NAME
        held = wait_for(lambda: lock.is_file() and lock.read_text().strip() == str(first.pid), 30)
        assert held, first.stderr.read()
        for second in seconds:
            t0 = time.monotonic()
            r = subprocess.run([HEXAGAIT, *second], capture_output=True, text=True, timeout=30)
            assert time.monotonic() - t0 < 5
            assert r.returncode == 2
            line = _one_line(r.stderr)
            assert line.startswith("hexagait: error: ") and f"process {first.pid}" in line
        assert first.wait(timeout=timeout) == 0, first.stderr.read()
    finally:
        end_command(first)


@linux_only
def test_a_second_map_into_a_live_maps_out_is_refused_naming_the_holder(tmp_path):
    pytest.importorskip("ribs")
    out = tmp_path / "live-map"
    budget = ["--evaluations", "40", "--batch", "4", "--initial", "4", "--no-plot"]
    seconds = [["map", *budget, *extra, "--out", str(out)] for extra in ([], ["--resume"])]
    _refused_while_live(["map", *budget, "--workers", "1", "--out", str(out)], out, seconds, 300)
    assert json.loads((out / "map.json").read_text())["summary"]["evaluations"] == 40


# -- 3. explicit --resume --------------------------------------------------------------------
def test_resume_with_nothing_to_resume_says_it_starts_fresh(tmp_path):
    tiny = ["--population", "2", "--min-population", "2", "--generations", "1"]
    r = cli("evolve", "--leg", "0", *tiny, "--workers", "1", "--resume", "--out", str(tmp_path))
    assert r.exit_code == 0, r.stderr
    assert "no checkpoint in" in _one_line(r.stderr) and "starting a new" in r.stderr
    assert _generation(tmp_path) == 1
    r = cli("evolve", "--leg", "0", *tiny, "--workers", "1", "--resume", "--out", str(tmp_path))
    assert r.exit_code == 0 and r.stderr == ""  # a real resume is silent


def _tiny_study(**kw) -> StudyConfig:
    return tiny_study_config(**{"methods": ("adapt",), "top": 1, **kw})


@pytest.fixture
def tiny_study(tmp_path) -> Path:
    out = tmp_path / "study"
    notes: list[str] = []
    run_tiny_study(_tiny_study(), out, resume=True, note=notes.append)
    assert len(notes) == 1 and "no study in" in notes[0]
    return out


def test_a_study_resumed_with_other_settings_refuses_naming_them(tiny_study):
    out = tiny_study
    before = (out / "results.csv").read_bytes()
    with make_executor("inline") as ex:
        with pytest.raises(ValueError, match=r"differing: seed\)"):
            run_study(_tiny_study(seed=1), Setup(), out, ex, resume=True)
        with pytest.raises(ValueError, match=r"differing: adapt\.max_cycles\)"):
            run_study(_tiny_study(adapt=AdaptParams(max_cycles=10)), Setup(), out, ex, resume=True)
        with pytest.raises(ValueError, match="`resume`"):  # a killed study is no fresh start
            (out / "experiment.json").unlink()
            run_study(_tiny_study(), Setup(), out, ex)
        assert (out / "results.csv").read_bytes() == before
        # more runs with the same identity continue: run 0 is kept, run 1 is added
        record = (out / "runs" / "adapt-leg4-run00.json").read_bytes()
        run_study(_tiny_study(runs=2), Setup(), out, ex, resume=True)
    assert (out / "runs" / "adapt-leg4-run00.json").read_bytes() == record
    assert (out / "runs" / "adapt-leg4-run01.json").is_file()


# -- 6. damaged files --------------------------------------------------------------------------
def test_a_damaged_run_record_is_run_again_with_a_note(tiny_study):
    out = tiny_study
    before = (out / "results.csv").read_bytes()
    record = out / "runs" / "adapt-leg4-run00.json"
    record.write_bytes(record.read_bytes()[:40])  # truncated
    notes: list[str] = []
    with make_executor("inline") as ex:
        run_study(_tiny_study(), Setup(), out, ex, resume=True, note=notes.append)
    assert len(notes) == 1 and str(record) in notes[0] and "again" in notes[0]
    assert (out / "results.csv").read_bytes() == before


def test_a_damaged_record_through_the_cli_is_one_note_line(tmp_path):
    args = ["experiment", "--legs", "4", "--runs", "1", "--methods", "evolve"]
    args += ["--generations", "1", "--population", "2", "--min-population", "2"]
    args += ["--executor", "inline", "--out", str(tmp_path)]
    r = cli(*args, "--json")
    assert r.exit_code == 0, r.stderr
    before = (tmp_path / "results.csv").read_bytes()
    (tmp_path / "runs" / "evolve-leg4-run00.json").write_text("{")
    r = cli(*args, "--resume", "--json")
    assert r.exit_code == 0, r.stderr
    line = _one_line(r.stderr)
    assert line.startswith("hexagait: ") and "evolve-leg4-run00.json" in line
    assert (tmp_path / "results.csv").read_bytes() == before


@pytest.mark.parametrize("damage", [b"", b'{"format": "hexagait-evolve/1"', b"[1, 2]"])
def test_a_damaged_checkpoint_is_one_error_line_naming_it(damage, tmp_path):
    tiny = ["--population", "2", "--min-population", "2", "--generations", "1"]
    args = ["evolve", "--leg", "0", *tiny, "--workers", "1", "--out", str(tmp_path)]
    assert cli(*args).exit_code == 0
    (tmp_path / "checkpoint.json").write_bytes(damage)
    r = cli(*args, "--resume")
    assert r.exit_code == 2 and r.stdout == ""
    line = _one_line(r.stderr)
    assert line.startswith("hexagait: error: ") and str(tmp_path / "checkpoint.json") in line


@pytest.mark.parametrize(
    "damage", [b"method,legs,run\n0,\xff\xfe", b"\x00\x00", b"method,legs,run,r_gp\nadapt,0,1,x"]
)
def test_a_damaged_results_csv_is_one_error_line_naming_it(damage, tmp_path):
    (tmp_path / "results.csv").write_bytes(damage)
    r = cli("plot", str(tmp_path), "--out", str(tmp_path / "fig"))
    assert r.exit_code == 2
    assert str(tmp_path / "results.csv") in _one_line(r.stderr)


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "checkpoint.json"
    target.write_text("old")

    def refuse(*args):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(logs.OutputError, match="checkpoint.json: Read-only"):
        logs.write_json(target, {"new": 1})
    assert target.read_text() == "old" and sorted(tmp_path.iterdir()) == [target]


def _read_only(cmd: list[str], directory: Path) -> subprocess.CompletedProcess:
    """Run ``cmd`` with ``directory`` read-only in a way root respects too: a read-only bind
    mount in a private mount namespace (root), or the permission bits (anyone else)."""
    if os.geteuid() != 0:
        directory.chmod(0o555)
        try:
            return subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        finally:
            directory.chmod(0o755)
    if shutil.which("unshare") is None:
        pytest.skip("root without unshare(1): no way to make a directory read-only for root")
    d = str(directory)
    script = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" "$0" && exec "$@"'
    probe = subprocess.run(["unshare", "-m", "sh", "-c", script, d, "true"], capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot make a read-only bind mount here: {probe.stderr.decode().strip()}")
    return subprocess.run(
        ["unshare", "-m", "sh", "-c", script, d, *cmd], capture_output=True, text=True, timeout=60
    )


@linux_only
def test_a_read_only_output_directory_fails_cleanly(tmp_path):
    args = ["evolve", "--leg", "0", "--population", "2", "--min-population", "2"]
    args += ["--generations", "1", "--workers", "1", "--out", str(tmp_path)]
    assert cli(*args).exit_code == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    r = _read_only([HEXAGAIT, *args, "--resume"], tmp_path)  # resuming rewrites every file
    assert r.returncode == 2, r.stderr
    line = _one_line(r.stderr)
    assert line.startswith("hexagait: error: ") and str(tmp_path) in line
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before  # nothing half-written
    # an --out below a file cannot even be created
    r = cli(*args[:-1], str(tmp_path / "checkpoint.json" / "sub"))
    assert r.exit_code == 2 and "cannot create output directory" in _one_line(r.stderr)


# -- 4. signals --------------------------------------------------------------------------------
@linux_only
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_experiment_then_resume_is_byte_identical(sig, study_reference, tmp_path):
    out = tmp_path / "study"
    proc = start_command([*STUDY, "--workers", "2", "--out", str(out)])
    try:
        assert wait_for(lambda: any((out / "runs").glob("*.json")), 180, proc)
        workers = workers_of(proc.pid)
        os.kill(proc.pid, sig)
        assert proc.wait(timeout=30) == 128 + sig
        line = _one_line(proc.stderr.read().decode())
        assert line == (
            f"hexagait: interrupted by {sig.name}; continue with the same options and --resume"
        )
        assert not any(alive_pid(w) for w in workers)
    finally:
        end_command(proc)
    assert not (out / "results.csv").exists()  # interrupted before the end
    r = subprocess.run([HEXAGAIT, *STUDY, "--workers", "2", "--resume", "--out", str(out)])
    assert r.returncode == 0
    assert (out / "results.csv").read_bytes() == study_reference


@pytest.fixture(scope="module")
def evolve_reference(tmp_path_factory) -> dict[str, bytes]:
    out = tmp_path_factory.mktemp("evolve-ref")
    r = cli(*EVOLVE, "--generations", "6", "--workers", "1", "--out", str(out))
    assert r.exit_code == 0, r.stderr
    return _evolve_files(out)


@linux_only
@pytest.mark.parametrize(
    "sig, where",
    [
        (signal.SIGTERM, ["--workers", "2"]),
        (signal.SIGINT, ["--workers", "2"]),
        (signal.SIGINT, ["--executor", "inline"]),  # no worker: the one process hears it
    ],
    ids=["SIGTERM", "SIGINT", "SIGINT-inline"],
)
def test_a_signal_during_evolve_then_resume_is_byte_identical(
    sig, where, evolve_reference, tmp_path
):
    args = [*EVOLVE, "--generations", "6", *where, "--out", str(tmp_path)]
    proc = start_command(args)
    try:
        assert wait_for(lambda: _generation(tmp_path) >= 1, 180, proc)
        workers = workers_of(proc.pid)
        os.kill(proc.pid, sig)
        assert proc.wait(timeout=30) == 128 + sig
        line = _one_line(proc.stderr.read().decode())
        assert line.startswith(f"hexagait: interrupted by {sig.name}; ")
        assert not any(alive_pid(w) for w in workers)
    finally:
        end_command(proc)
    stopped_at = _generation(tmp_path)
    assert 1 <= stopped_at < 6  # the checkpoint is intact and the run was not finished
    r = cli(*args, "--resume")
    assert r.exit_code == 0, r.stderr
    assert f"resumed from  generation {stopped_at}" in r.stdout
    assert _evolve_files(tmp_path) == evolve_reference


# -- 5. a lost Dask worker -----------------------------------------------------------------
def test_a_dask_worker_killed_mid_evolution_changes_nothing(dask_cluster, tmp_path):
    from hexagait.methods.evolution.run import run_evolution

    config = EvolutionConfig(population=6, min_population=4, generations=3)
    with make_executor("inline") as ex:
        run_evolution(config, Condition.of((0,)), 0, Setup(), tmp_path / "ref", ex)
    executor = make_executor("dask", scheduler=dask_cluster.scheduler_address)
    client = executor.client
    killed: list[int] = []

    def kill_a_busy_worker(generation: dict) -> None:
        if generation["generation"] != 1 or killed:
            return

        def kill() -> None:  # once generation 2's tasks are running on the workers
            pids = client.run(os.getpid)
            busy = wait_for(lambda: any(client.processing().values()), 10)
            addr = next(a for a, tasks in client.processing().items() if tasks or not busy)
            killed.append(pids[addr])
            os.kill(pids[addr], signal.SIGKILL)

        threading.Thread(target=kill, daemon=True).start()

    try:
        run_evolution(
            config,
            Condition.of((0,)),
            0,
            Setup(),
            tmp_path / "dask",
            executor,
            on_generation=kill_a_busy_worker,
        )
    finally:
        executor.shutdown()
    assert killed
    assert _evolve_files(tmp_path / "dask") == _evolve_files(tmp_path / "ref")
