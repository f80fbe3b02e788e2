"""Shared fixtures. Simulations are cached per test session: one PyBullet client per process."""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexagait.methods.scoring import score_rhythm
from hexagait.model.condition import Condition
from hexagait.model.rhythm import REFERENCE_GAITS
from hexagait.sim.episode import Setup


@pytest.fixture(scope="session")
def setup() -> Setup:
    return Setup()


@functools.cache
def _scored(gait: str, amputated: tuple[int, ...] = ()):
    return score_rhythm(REFERENCE_GAITS[gait], Condition.of(amputated), 5, Setup())


@pytest.fixture(scope="session")
def scored():
    """scored(gait, amputated=()) -> RunResult, computed once per session."""
    return _scored


#: A test that needs the mujoco extra.
needs_mujoco = pytest.mark.skipif(
    __import__("importlib").util.find_spec("mujoco") is None, reason="hexagait[mujoco] missing"
)


# -- the tiny study --------------------------------------------------------------------------
def tiny_study_config(**overrides):
    """The smallest study worth running: leg 4 lost, one run of each online method, a
    one-generation evolution of three; ``overrides`` are StudyConfig fields."""
    from hexagait.methods.adapt import AdaptParams
    from hexagait.methods.evolution.optimiser import EvolutionConfig
    from hexagait.study import StudyConfig

    base = dict(
        scenarios=((4,),),
        runs=1,
        adapt=AdaptParams(max_cycles=9),
        miguel_cycles=5,
        evolution=EvolutionConfig(generations=1, population=3, min_population=2),
        top=3,
    )
    return StudyConfig(**{**base, **overrides})


def run_tiny_study(config, out, **kwargs):
    """``run_study`` of ``config`` into ``out`` inline, with the default Setup."""
    from hexagait.infra.parallel import make_executor
    from hexagait.study import run_study

    with make_executor("inline") as ex:
        return run_study(config, Setup(), out, ex, **kwargs)


def study_fixture(name: str, config):
    """A module-scoped fixture: ``config``'s study run once into a fresh directory ``name``,
    as ``(directory, run_study's summary)``."""

    @pytest.fixture(scope="module")
    def fixture(tmp_path_factory):
        out = tmp_path_factory.mktemp(name)
        return out, run_tiny_study(config, out)

    return fixture


#: The figures ``hexagait plot`` draws of a study of the thesis's three scenarios with every
#: method; a scenario's figures end in ``_leg<J>``.
STUDY_FIGURES = (
    "fig02_reference_gaits",
    "fig06_reference_reward",
    "fig07_rewards",
    "fig08_histograms",
    "fig_improvement",
    "fig09_paths",
    "fig10_adaptation",
    "fig11_measured_leg0",
    "fig12_expected_leg0",
    "fig13_measured_leg4",
    "fig14_expected_leg4",
    "fig15_measured_leg2",
    "fig16_expected_leg2",
    "fig17_gaits_leg0",
    "fig18_gaits_leg4",
    "fig19_gaits_leg2",
    "fig20_evolution",
    "fig21_evolution_best",
    "fig_trials",
)


#: The tables ``hexagait plot`` writes of a study.
STUDY_TABLES = ("table1.md", "table1.csv", "table1_terms.md", "table1_pairs.md", "table1_pairs.csv")


def study_figures(*legs: int) -> list[str]:
    """``STUDY_FIGURES`` of a study of the one-leg scenarios ``legs`` (all three by default)."""
    tags = {f"_leg{leg}" for leg in legs or (0, 4, 2)}
    return [
        name for name in STUDY_FIGURES if "_leg" not in name or name[name.index("_leg") :] in tags
    ]


def only_runner(monkeypatch, kind: str, check=None) -> list:
    """Patch the study's runners (``study.methods.METHODS``) so that only task kind ``kind``
    runs (``check(task)`` first, if given) and every other raises ("resume ran a finished run
    again"); returns the tasks it ran."""
    ran: list = []

    def only(runner):
        def run(setup, params, task):
            if check is not None:
                check(task)
            ran.append(task)
            return runner(setup, params, task)

        return run

    def no_run(*args):
        raise AssertionError("resume ran a finished run again")

    patch_runners(monkeypatch, lambda e: only(e.load()) if e.task_kind == kind else no_run)
    return ran


def patch_runners(monkeypatch, runner) -> None:
    """Replace every method's runner in the registry by ``runner(entry)``."""
    import dataclasses

    from hexagait.study.methods import METHODS

    for name, e in list(METHODS.items()):
        monkeypatch.setitem(METHODS, name, dataclasses.replace(e, runner=runner(e)))


# -- interrupted commands --------------------------------------------------------------------
HEXAGAIT = str(Path(sys.executable).parent / "hexagait")


def wait_for(predicate, timeout: float, proc: subprocess.Popen | None = None) -> bool:
    """Poll ``predicate`` until it holds or ``timeout`` s pass (or ``proc`` has ended)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        if proc is not None and proc.poll() is not None:
            return predicate()
        time.sleep(0.02)
    return False


#: A test that reads /proc (a command's worker processes).
linux_only = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs /proc")


def children_of(pid: int) -> set[int]:
    """The processes ``pid`` started (Linux: /proc)."""
    out: set[int] = set()
    for f in Path(f"/proc/{pid}/task").glob("*/children"):
        try:
            out |= {int(x) for x in f.read_text().split()}
        except OSError:
            pass
    return out


def workers_of(pid: int) -> set[int]:
    """The pool's worker processes among ``pid``'s children (not the resource tracker)."""
    out = set()
    for child in children_of(pid):
        try:
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                out.add(child)
        except OSError:
            pass
    return out


def alive_pid(pid: int) -> bool:
    """Running or sleeping; a zombie (ended, not yet reaped by init) counts as gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def start_command(args: list[str]) -> subprocess.Popen:
    """``hexagait ARGS`` in its own session, so that ``end_command`` kills it with its
    workers."""
    return subprocess.Popen(
        [HEXAGAIT, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )


def end_command(proc: subprocess.Popen) -> None:
    """Kill whatever is left of the command's session (its workers too, should a test fail)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def kill_9_when(args: list[str], ready, timeout: float) -> None:
    """Run ``hexagait ARGS`` and kill -9 it with its workers once ``ready()`` holds; the
    command must still be running then (interrupted, not finished or failed)."""
    proc = start_command(args)
    try:
        wait_for(ready, timeout, proc)
        assert proc.poll() is None, proc.stderr.read().decode()  # type: ignore[union-attr]
    finally:
        end_command(proc)


# -- a Dask cluster --------------------------------------------------------------------------
@contextlib.contextmanager
def _local_cluster():
    """A local Dask cluster of two single-threaded worker processes on 127.0.0.1 (free
    ports: safe beside other pytest-xdist workers; skipped without the dask extra)."""
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
    ) as cluster:
        yield cluster


@pytest.fixture
def dask_cluster():
    """A cluster of its own for the test (which may kill its workers)."""
    with _local_cluster() as cluster:
        yield cluster


@pytest.fixture(scope="module")
def shared_dask_cluster():
    """One cluster for a module's tests, which must leave its workers alone."""
    with _local_cluster() as cluster:
        yield cluster
