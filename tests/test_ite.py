"""Intelligent Trial and Error: the descriptor, the GP of M-BOA and its stopping rule without
simulating; then tiny simulated maps for worker-count independence, kill -9 + resume and the
determinism of ``ite``."""

from __future__ import annotations

import json
import math
import os
import signal
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import (
    alive_pid,
    end_command,
    kill_9_when,
    linux_only,
    start_command,
    wait_for,
    workers_of,
)

pytest.importorskip("ribs")
pytest.importorskip("sklearn")

from hexagait.cli import main  # noqa: E402
from hexagait.infra import logs  # noqa: E402
from hexagait.methods.ite.genome import (  # noqa: E402
    Gait,
    decode,
    duty_factors,
    genome_dim,
    score_gait,
)
from hexagait.methods.ite.map_file import read_map  # noqa: E402
from hexagait.methods.ite.mboa import (  # noqa: E402
    IteParams,
    ask,
    best_predicted,
    initial_state,
    posterior,
    posterior_shift,
    stop_reason,
    tell,
)
from hexagait.methods.ite.mboa_run import Outcome, run_ite  # noqa: E402
from hexagait.methods.scoring import score_rhythm  # noqa: E402
from hexagait.model.condition import Condition
from hexagait.model.rhythm import ITERATIONS_PER_MC, TRIPOD, swing_from_phase  # noqa: E402


# -- the descriptor ------------------------------------------------------------------------------
def test_tripod_contact_pattern_gives_duty_factor_one_half_each():
    """A synthetic contact record of the ideal tripod: each leg on the ground exactly when it
    is not swinging, the swing lasting half the cycle."""
    n = 5 * ITERATIONS_PER_MC
    phi = (np.arange(n) % ITERATIONS_PER_MC) * (2 * math.pi / ITERATIONS_PER_MC)
    contacts = np.array([~swing_from_phase(p, TRIPOD.array, TRIPOD.swing) for p in phi])
    assert np.allclose(duty_factors(contacts), 0.5)
    # from a later start (the scored window) too, and a wave-like pattern: one leg in six up
    assert np.allclose(duty_factors(contacts, ITERATIONS_PER_MC), 0.5)
    wave = np.ones((600, 6), bool)
    for leg in range(6):
        wave[leg * 100 : (leg + 1) * 100, leg] = False
    assert np.allclose(duty_factors(wave), 5 / 6)
    with pytest.raises(ValueError):
        duty_factors(np.ones((10, 5), bool))


def test_genome_decoding_and_unit_scales_change_nothing():
    g = decode(np.full(genome_dim("rhythm"), 0.5), "rhythm")
    assert g.rhythm.phases[3] == 0.0 and g.stride == (1.0,) * 6 and g.lift == (1.0,) * 6
    g = decode(np.zeros(genome_dim("rhythm+amplitudes")), "rhythm+amplitudes")
    assert g.rhythm.swing == pytest.approx(math.pi / 3) and g.stride == (0.25,) * 6
    assert (
        score_gait(Gait(TRIPOD), Condition.of((0,))).r_gp
        == score_rhythm(TRIPOD, Condition.of((0,))).r_gp
    )


# -- the GP -----------------------------------------------------------------------------------
def _line_map(n: int = 21):
    """Elites on a line in descriptor space, prior mean rising along it."""
    t = np.linspace(0.0, 1.0, n)
    d = np.column_stack([t, np.full(n, 0.5), np.full(n, 0.5), t, np.full(n, 0.5), 0.5 + 0 * t])
    return d, 0.5 + 0.5 * t


def test_posterior_shift_is_how_far_the_trials_moved_the_map():
    d, prior = _line_map()
    s = initial_state(d, prior, IteParams(), 0)
    assert posterior_shift(s) == 0.0  # no trial: the posterior mean is the map
    confirmed, _ = tell(s, 10, float(prior[10]))  # the damaged robot does what the map says
    assert posterior_shift(confirmed) == pytest.approx(0.0, abs=1e-3)
    worse, _ = tell(s, 10, float(prior[10]) - 0.5)
    much_worse, _ = tell(s, 10, float(prior[10]) - 1.0)
    shift = posterior_shift(worse)
    assert 0 < shift < 0.5 and posterior_shift(much_worse) == pytest.approx(2 * shift, rel=1e-2)
    mu = posterior(worse)[0]
    assert shift == pytest.approx(float(np.mean(np.abs(mu - prior))))


def test_prior_mean_is_the_map_and_an_observation_pulls_its_neighbourhood():
    d, prior = _line_map()
    s = initial_state(d, prior, IteParams(), 0)
    mu, sigma = posterior(s)
    assert np.array_equal(mu, prior) and np.allclose(sigma, 1.0)
    s1, m1 = tell(s, 10, 0.1)  # the middle elite does far worse than the map says
    assert (m1.trial, m1.index, m1.observed, m1.best_observed) == (1, 10, 0.1, 0.1)
    assert m1.max_predicted == best_predicted(s1) and m1.target == 0.9 * m1.max_predicted
    assert m1.stop is None and m1.stop == stop_reason(s1)
    mu1, sigma1 = posterior(s1)
    assert mu1[10] == pytest.approx(0.1, abs=0.01)  # up to the noise
    assert sigma1[10] < 0.05
    moved = prior - mu1
    assert (moved[[9, 11]] > 0).all() and moved[9] > moved[5] > moved[0] > 0  # nearer: more
    assert abs(moved[0]) < abs(moved[9])
    # the same numbers as scikit-learn's GP with the fixed kernel on the residuals
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    s2, m2 = tell(s1, 20, 0.3)
    assert m2.best_observed == 0.3 and m2.trial == 2
    kernel = ConstantKernel(1.0, "fixed") * Matern(s.length, "fixed", nu=2.5)
    gp = GaussianProcessRegressor(kernel, alpha=0.001, optimizer=None)
    gp.fit(d[[10, 20]], np.array([0.1, 0.3]) - prior[[10, 20]])
    m, sd = gp.predict(d, return_std=True)
    mu2, sigma2 = posterior(s2)
    assert np.allclose(mu2, prior + m, atol=1e-12) and np.allclose(sigma2, sd, atol=1e-10)


def test_the_length_scale_is_rho_in_units_of_the_maps_spread():
    from hexagait.methods.ite.mboa import descriptor_spread, kernel_length

    cube = np.random.default_rng(7).uniform(0.0, 1.0, (200_000, 6))
    assert descriptor_spread(cube) == pytest.approx(1.0, abs=0.01)  # Cully's maps: rho as is
    d, prior = _line_map()
    packed = 0.3 + 0.25 * d  # the same map shrunk into a quarter of each axis
    assert descriptor_spread(packed) == pytest.approx(0.25 * descriptor_spread(d), rel=1e-12)
    assert kernel_length(packed, IteParams()) == pytest.approx(0.4 * descriptor_spread(packed))
    assert kernel_length(packed, IteParams(length_scale="cube")) == 0.4
    # the GP sees a shrunk map as the original: the same posterior after the same trial
    a, _ = tell(initial_state(d, prior), 10, 0.1)
    b, _ = tell(initial_state(packed, prior), 10, 0.1)
    assert np.allclose(posterior(a)[0], posterior(b)[0], atol=1e-12)
    assert initial_state(np.full((1, 6), 0.5), np.ones(1)).length == 0.4  # no spread: as is
    with pytest.raises(ValueError, match="length_scale: must be one of map, cube"):
        IteParams(length_scale="unit")


def test_ask_takes_the_highest_ucb_and_breaks_exact_ties_by_seed():
    d, prior = _line_map()
    j, _ = ask(initial_state(d, prior))
    assert j == 20  # no observation: the map's best
    flat = np.full(len(prior), 0.7)
    picks = {ask(initial_state(d, flat, seed=seed))[0] for seed in range(12)}
    assert len(picks) > 1  # ties go to the generator...
    assert ask(initial_state(d, flat, seed=3))[0] == ask(initial_state(d, flat, seed=3))[0]


# -- the stopping rule ------------------------------------------------------------------------
def _fake_map(r_gp, duty):
    from hexagait.methods.ite.map_file import BehaviourMap

    n = len(r_gp)
    gaits = tuple(Gait(TRIPOD) for _ in range(n))
    return BehaviourMap(
        np.arange(n), "rhythm", gaits, np.asarray(duty, float), np.asarray(r_gp, float), np.ones(n)
    )


def test_stops_when_the_best_trial_reaches_90_percent_of_the_best_prediction():
    d, prior = _line_map()
    bmap = _fake_map(1000 * prior, d)
    # the damaged robot: the better half of the map collapses, the rest keeps 70 % of its value
    truth = np.where(np.arange(21) >= 14, 50.0, 700 * prior)
    calls = []

    def evaluate(j):
        calls.append(j)
        return Outcome(float(truth[j]), speed=0.1)

    summary, history = run_ite(bmap, Condition.of((0,)), 0, params=IteParams(), evaluate=evaluate)
    assert summary["stop"] == "target" and summary["trials"] == len(history) == len(calls)
    assert len(set(calls)) == len(calls)  # never the same elite twice
    last = history[-1]
    assert last["best_r_gp"] >= 0.9 * last["max_predicted"]
    for h in history[:-1]:  # it did not stop earlier: the rule did not hold after those trials
        assert h["best_r_gp"] < 0.9 * h["max_predicted"]
    assert summary["r_gp"] == max(truth[calls])
    assert summary["damaged_seconds"] == pytest.approx(summary["trials"] * 5 * 1.11)

    # a robot on which everything fails: the cap ends it
    summary, history = run_ite(
        bmap,
        Condition.of((0,)),
        0,
        params=IteParams(max_trials=4),
        evaluate=lambda j: Outcome(None, None, "x"),
    )
    assert summary["stop"] == "cap" and summary["trials"] == 4 and summary["r_gp"] is None


def test_stop_reason_is_pure():
    d, prior = _line_map()
    s = initial_state(d, prior)
    assert stop_reason(s) is None
    s1, metrics = tell(s, 20, 1.0)  # the map's best, as good as predicted
    assert stop_reason(s1) == "target" and best_predicted(s1) == pytest.approx(1.0, abs=0.01)
    assert metrics.stop == "target" and metrics.best_observed >= metrics.target
    assert s.tried == () and stop_reason(s) is None  # the old state is unchanged


# -- simulated: tiny maps ---------------------------------------------------------------------
TINY = [
    "--genome",
    "rhythm+amplitudes",
    "--evaluations",
    "30",
    "--batch",
    "10",
    "--initial",
    "10",
    "--no-plot",
]


def cli(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _files(out: Path) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in ("map.csv", "map.json")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("map") / "ref"
    r = cli("map", *TINY, "--executor", "inline", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    assert r.stderr == ""
    return out, json.loads(r.stdout)


def test_map_files_and_two_workers_give_the_inline_result(reference, tmp_path):
    ref, data = reference
    assert data["evaluations"] == 30 and data["elites"] == len(read_map(ref)) > 0
    bmap = read_map(ref)
    assert bmap.genome == "rhythm+amplitudes" and bmap.duty.shape == (len(bmap), 6)
    assert list(bmap.cell) == sorted(bmap.cell) and data["best"]["r_gp"] == bmap.r_gp.max()
    out = tmp_path / "two"
    r = cli("map", *TINY, "--workers", "2", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    assert _files(out) == _files(ref)
    # an existing run is not overwritten
    r = CliRunner().invoke(main, ["map", *TINY, "--executor", "inline", "--out", str(out)])
    assert r.exit_code == 2 and "--resume" in r.stderr


def _evaluated(out: Path) -> int:
    try:
        return json.loads((out / "map.json").read_text())["summary"]["evaluations"]
    except (OSError, ValueError, KeyError):
        return -1


def test_kill_9_and_resume_gives_the_uninterrupted_map(reference, tmp_path):
    ref, _ = reference
    out = tmp_path / "killed"
    _kill_9_and_resume(TINY, out, 10, 30)
    assert _files(out) == _files(ref)
    # other settings are refused
    r = CliRunner().invoke(main, ["map", *TINY, "--seed", "1", "--out", str(out), "--resume"])
    assert r.exit_code == 2 and "seed" in r.stderr


@linux_only
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_during_map_exits_128_plus_it_and_resumes_to_the_same_map(
    sig, reference, tmp_path
):
    """map stops as every long command does: 143 on SIGTERM, 130 on SIGINT, one line naming
    the signal and --resume, the checkpoint intact."""
    ref, _ = reference
    out = tmp_path / "signalled"
    proc = start_command(["map", *TINY, "--workers", "1", "--out", str(out)])
    try:
        assert wait_for(lambda: _evaluated(out) >= 10, 180, proc)
        os.kill(proc.pid, sig)
        assert proc.wait(timeout=60) == 128 + sig
        last = proc.stderr.read().decode().strip().splitlines()[-1]  # type: ignore[union-attr]
        assert last == (
            f"hexagait: interrupted by {sig.name}; continue with the same options and --resume"
        )
    finally:
        end_command(proc)
    assert 10 <= _evaluated(out) < 30
    r = cli("map", *TINY, "--executor", "inline", "--out", str(out), "--resume")
    assert r.exit_code == 0, r.stderr
    assert _files(out) == _files(ref)


def _kill_9_and_resume(args: list[str], out: Path, stop_at: int, total: int) -> None:
    """A map run of ``args`` into ``out`` killed with -9 after ``stop_at`` episodes, then
    resumed inline to its ``total``."""
    kill_9_when(
        ["map", *args, "--workers", "1", "--out", str(out)],
        lambda: _evaluated(out) >= stop_at,
        180,
    )
    assert stop_at <= _evaluated(out) < total
    r = cli("map", *args, "--executor", "inline", "--out", str(out), "--resume")
    assert r.exit_code == 0, r.stderr
    assert "resumed from" in r.stdout


def test_ite_is_deterministic_for_a_seed(reference, tmp_path):
    ref, _ = reference
    outs = []
    for k in range(2):
        out = tmp_path / f"ite{k}"
        args = ["ite", "--leg", "4", "--map", str(ref / "map.csv"), "--max-trials", "3"]
        r = cli(*args, "--seed", "5", "--out", str(out), "--json")
        assert r.exit_code == 0, r.stderr
        outs.append(out)
    a = {n: (outs[0] / n).read_bytes() for n in ("trials.csv", "ite.json")}
    b = {n: (outs[1] / n).read_bytes() for n in ("trials.csv", "ite.json")}
    assert a == b
    data = json.loads(a["ite.json"])
    s = data["summary"]
    assert 1 <= s["trials"] <= 3 and s["amputated"] == [4]
    assert len(data["history"]) == s["trials"]
    # the best trial scores the same when its gait is walked alone
    bmap = read_map(ref)
    j = s["best"]["map_row"]
    assert score_gait(bmap.gaits[j], Condition.of((4,))).r_gp == s["r_gp"]


def test_ite_user_errors(reference, tmp_path):
    ref, _ = reference
    r = CliRunner().invoke(main, ["ite", "--map", str(ref)])
    assert r.exit_code == 2 and "--leg" in r.stderr
    r = CliRunner().invoke(main, ["ite", "--leg", "0", "--map", str(tmp_path / "none.csv")])
    assert r.exit_code == 2 and "no such file" in r.stderr
    r = CliRunner().invoke(main, ["ite", "--leg", "0", "--map", str(ref), "--max-trials", "0"])
    assert r.exit_code == 2 and "--max-trials" in r.stderr


def test_draw_map_draws_every_elite_on_a_given_ax(reference):
    from matplotlib.figure import Figure

    from hexagait.figures.ite import draw_map

    bmap = read_map(reference[0])
    ax = Figure().subplots()
    im = draw_map(ax, bmap)
    grid = im.get_array()
    assert grid.shape == (125, 125) and np.isfinite(grid).sum() == len(bmap)
    assert np.nanmax(grid) == bmap.r_gp.max()


def test_a_map_resumed_with_a_larger_budget_is_the_map_of_that_budget(reference, tmp_path):
    ref, _ = reference
    out = tmp_path / "grown"
    small = [a if a != "30" else "20" for a in TINY]
    r = cli("map", *small, "--executor", "inline", "--out", str(out))
    assert r.exit_code == 0, r.stderr
    r = cli("map", *TINY, "--executor", "inline", "--out", str(out), "--resume")
    assert r.exit_code == 0, r.stderr
    assert _files(out) == _files(ref)
    r = CliRunner().invoke(main, ["map", *small, "--out", str(out), "--resume"])
    assert r.exit_code == 2 and "extended, not shrunk" in r.stderr


def test_without_the_extra_both_commands_name_it(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ribs", None)  # import ribs now raises ImportError
    for args in (["map", "--out", str(tmp_path)], ["ite", "--leg", "0", "--map", str(tmp_path)]):
        r = CliRunner().invoke(main, args)
        assert r.exit_code == 2 and "pip install 'hexagait[ite]'" in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1


class _Stop(Exception):
    """A controlled stop of a map run (as an interrupt between two batches)."""


def test_a_map_stopped_after_two_batches_and_resumed_is_the_uninterrupted_map(reference, tmp_path):
    """The checkpoint is data (JSON: the archive's elites in their order, thresholds,
    statistics and every generator's state), and restores the run bit for bit."""
    from hexagait.cli.base import setup_from
    from hexagait.infra.parallel import make_executor
    from hexagait.methods.ite.map_run import MapConfig, MapRun

    ref, _ = reference
    out = tmp_path / "stopped"
    config = MapConfig(genome="rhythm+amplitudes", evaluations=30, batch=10, initial=10)
    batches = []

    def stop_after_two(progress):
        batches.append(progress)
        if len(batches) == 2:
            raise _Stop

    run = MapRun(config, 0, setup_from("calibrated"), out)
    run.open(resume=False)
    with make_executor("inline") as ex, pytest.raises(_Stop):
        run.run(ex, on_step=stop_after_two)
    assert _evaluated(out) == 20
    saved = json.loads((out / "checkpoint.json").read_bytes())  # plain JSON
    assert saved["evaluated"] == 20 and len(saved["scheduler"]["emitters"]) == 2
    assert len(saved["scheduler"]["archive"]["elites"]["index"]) == saved["progress"][-1]["elites"]
    r = cli("map", *TINY, "--executor", "inline", "--out", str(out), "--resume")
    assert r.exit_code == 0, r.stderr
    assert "resumed from  20 evaluations" in r.stdout
    assert _files(out) == _files(ref)
    # a damaged checkpoint is one line naming it, whatever the damage
    good = (out / "checkpoint.json").read_text()
    data = json.loads(good)
    data["scheduler"]["archive"]["elites"]["index"][0] = 10**6
    for bad in (good[: len(good) // 2], json.dumps(data)):
        (out / "checkpoint.json").write_text(bad)
        r = CliRunner().invoke(main, ["map", *TINY, "--out", str(out), "--resume"])
        assert r.exit_code == 2 and "not a readable map checkpoint" in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1


class _Payload:
    """Unpickling this creates a file: what a checkpoint from elsewhere could do."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_an_old_pickle_checkpoint_is_refused_and_never_unpickled(tmp_path):
    import pickle

    out, marker = tmp_path / "old", tmp_path / "unpickled"
    out.mkdir()
    (out / "checkpoint.pkl").write_bytes(pickle.dumps({"scheduler": _Payload(marker)}))
    for extra in ([], ["--resume"]):
        r = CliRunner().invoke(main, ["map", *TINY, *extra, "--out", str(out)])
        assert r.exit_code == 2, r.stderr
        line = r.stderr.strip()
        assert "\n" not in line and "checkpoint.pkl: old pickle checkpoint: start afresh" in line
    assert not marker.exists()
    assert not (out / "map.csv").exists()


# -- a cvt archive on MuJoCo's batched path ---------------------------------------------------
TINY_CVT = [
    "--archive",
    "cvt",
    "--cells",
    "12",
    "--evaluations",
    "40",
    "--batch",
    "10",
    "--initial",
    "20",
    "--no-plot",
    "--sim",
    "engine=mujoco",
]


@pytest.fixture(scope="module")
def cvt_reference(tmp_path_factory):
    pytest.importorskip("mujoco")
    out = tmp_path_factory.mktemp("cvt") / "ref"
    r = cli("map", *TINY_CVT, "--executor", "inline", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    return out, json.loads(r.stdout)


def _cvt_files(out: Path) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in ("map.csv", "map.json", "centroids.csv")}


def test_a_cvt_map_reports_pyribs_statistics_and_is_the_same_on_two_workers(
    cvt_reference, tmp_path
):
    ref, data = cvt_reference
    bmap = read_map(ref)
    # pyribs' archive.stats: coverage of the cells, the QD score with its offset, per cell
    assert data["archive"] == "cvt" and data["cells"] == 12
    assert data["coverage"] == len(bmap) / 12 and 0 < len(bmap) <= 12
    offset = data["qd_score_offset"]
    assert offset < 0 and data["qd_score"] == pytest.approx(float(np.sum(bmap.r_gp - offset)))
    assert data["norm_qd_score"] == pytest.approx(data["qd_score"] / 12)
    side = json.loads((ref / "map.json").read_text())
    assert side["descriptor"]["archive"] == "cvt" and side["config"]["map"]["cells"] == 12
    assert side["config"]["setup"]["sim"]["engine"] == "mujoco"
    assert set(bmap.cell) <= set(range(12)) and len(set(bmap.cell)) == len(bmap)
    # every elite lies in the Voronoi cell of its centroid
    c = logs.read_columns(ref / "centroids.csv")
    centroids = np.column_stack([c[f"d{k}"] for k in range(6)])
    nearest = np.argmin(((bmap.duty[:, None, :] - centroids[None]) ** 2).sum(-1), axis=1)
    assert list(nearest) == list(bmap.cell)
    out = tmp_path / "two"
    r = cli("map", *TINY_CVT, "--workers", "2", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    assert _cvt_files(out) == _cvt_files(ref)


@pytest.mark.parametrize("stop_at", [10, 20])  # before and once the archive exists
def test_a_cvt_map_killed_and_resumed_is_the_uninterrupted_map(cvt_reference, tmp_path, stop_at):
    ref, _ = cvt_reference
    out = tmp_path / "killed"
    _kill_9_and_resume(TINY_CVT, out, stop_at, 40)
    assert _cvt_files(out) == _cvt_files(ref)
    r = CliRunner().invoke(main, ["map", *TINY_CVT, "--cells", "13", "--out", str(out), "--resume"])
    assert r.exit_code == 2 and "cells" in r.stderr


def test_rewalk_finds_each_scenarios_best_elite(reference, tmp_path):
    from hexagait.methods.ite.rewalk import elite_sample

    ref, _ = reference
    bmap = read_map(ref)
    out = tmp_path / "rewalk"
    args = ["rewalk", "--map", str(ref), "--legs", "4,0+3", "--sample", "3", "--seed", "2"]
    r = cli(*args, "--executor", "inline", "--out", str(out), "--json")
    assert r.exit_code == 0, r.stderr
    rows = json.loads(r.stdout)["scenarios"]
    assert [row["tag"] for row in rows] == ["4", "0+3"]
    sampled = elite_sample(bmap, 3, 2)
    assert len(sampled) == 3 == rows[0]["walked"] and len(set(sampled)) == 3
    for row, legs in zip(rows, ((4,), (0, 3)), strict=True):
        walked = {int(j): score_gait(bmap.gaits[j], Condition.of(legs)).r_gp for j in sampled}
        ok = {j: v for j, v in walked.items() if v is not None}
        assert row["best_r_gp"] == max(ok.values())
        assert row["best_row"] == max(ok, key=ok.get)
        assert row["best_intact_r_gp"] == bmap.r_gp[row["best_row"]]
    assert (out / "rewalk.json").is_file()
    assert list(elite_sample(bmap, None, 0)) == list(range(len(bmap)))


def _walking(workers: set[int]) -> bool:
    """Whether a worker has started its simulation (PyBullet's library is mapped): signalled
    while a worker is still being spawned, it would print the spawn's own EOFError."""
    for w in workers:
        try:
            if b"pybullet" in Path(f"/proc/{w}/maps").read_bytes():
                return True
        except OSError:
            pass
    return False


@linux_only
def test_sigterm_during_rewalk_exits_143_and_leaves_no_rewalk_json(reference, tmp_path):
    """rewalk keeps nothing until its end (a rerun starts over): SIGTERM ends it with 143 and
    the one line without a resume hint, its workers gone and no rewalk.json, half or whole."""
    ref, _ = reference
    out = tmp_path / "rewalk"
    legs = "0,4,2,0+3,0+5,0+1"  # every elite on six scenarios: far longer than the wait
    proc = start_command(
        ["rewalk", "--map", str(ref), "--legs", legs, "--workers", "1", "--out", str(out)]
    )
    try:
        assert wait_for(lambda: _walking(workers_of(proc.pid)), 180, proc)
        workers = workers_of(proc.pid)
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=60) == 143
        stderr = proc.stderr.read().decode()  # type: ignore[union-attr]
        assert stderr.strip().splitlines() == ["hexagait: interrupted by SIGTERM"], stderr
        assert not any(alive_pid(w) for w in workers)
    finally:
        end_command(proc)
    assert not out.exists() or not list(out.iterdir())
