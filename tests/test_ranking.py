"""The ranking panel (``hexagait fidelity --ranking``): rank agreement of a search setting
with the judge."""

import csv
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import needs_mujoco
from scipy import stats

from hexagait.analysis.evidence import seeded, spearman_ci, top_overlap
from hexagait.checks.ranking import (
    CANDIDATES,
    GROUPS,
    JUDGES,
    random_rhythms,
    recommended,
    run_ranking,
    write_ranking,
)
from hexagait.cli import main
from hexagait.infra.parallel import make_executor
from hexagait.sim.config import FAST_SEARCH
from hexagait.sim.episode import Setup


def test_spearman_is_scipys_with_an_interval_that_holds_it():
    rng = np.random.default_rng(1)
    x = rng.normal(size=80)
    y = x + rng.normal(scale=0.7, size=80)
    rho = spearman_ci(x, y, seeded("t"))
    assert rho.point == pytest.approx(stats.spearmanr(x, y).statistic)
    assert rho.low < rho.point < rho.high <= 1
    assert spearman_ci(x, y, seeded("t")) == rho  # seeded: the same interval every time
    same = spearman_ci(x, np.exp(x), seeded("t"))  # a monotone transform ranks the same
    assert (same.point, same.low, same.high) == (1.0, 1.0, 1.0)
    assert spearman_ci(x, -x, seeded("t")).point == pytest.approx(-1.0)
    wide = spearman_ci(x[:10], y[:10], seeded("t"))
    assert wide.high - wide.low > rho.high - rho.low  # fewer rhythms, a wider interval


def test_a_failed_episode_ranks_last_in_both_statistics():
    judge = np.array([5.0, 4.0, 3.0, 2.0, 1.0, 0.0, -1.0, -2.0, -3.0, -4.0])
    cheap = judge.copy()
    cheap[-1] = math.nan  # the worst gait fails in the cheap setting: the same ranking
    assert spearman_ci(cheap, judge, seeded("f")).point == pytest.approx(1.0)
    cheap[0] = math.nan  # the best fails: it is lost from the cheap setting's top
    assert top_overlap(cheap, judge, 0.1) == 0.0
    assert top_overlap(judge, judge, 0.2) == 1.0
    assert top_overlap(np.arange(20.0), np.arange(20.0)[::-1], 0.1) == 0.0
    assert top_overlap(np.r_[10.0, 9.0, np.zeros(8)], np.r_[9.0, 10.0, np.zeros(8)], 0.2) == 1.0


def test_the_recommendation_is_the_cheapest_candidate_passing_against_its_own_engine():
    candidates = {"a": ("engine=mujoco", "x=1"), "b": ("engine=mujoco", "x=2"), **JUDGES}
    judges = {"mujoco": JUDGES["mujoco"], "pybullet": JUDGES["pybullet"]}

    def row(setting, judge, rho, overlap, cpu):
        return dict(setting=setting, judge=judge, rho=rho, top10_overlap=overlap,
                    cpu_per_episode_s=cpu)  # fmt: skip

    rows = [row("a", "mujoco", 0.99, 0.9, 0.05), row("a", "pybullet", 0.5, 0.2, 0.05)]
    rows += [row("b", "mujoco", 0.99, 0.9, 0.10), row("b", "pybullet", 0.9, 0.9, 0.10)]
    rows += [row("pybullet", "mujoco", 1.0, 1.0, 0.01)]  # a judge is never recommended
    assert recommended(rows, candidates, judges) == "a"  # cross-engine rows do not count
    rows[0]["top10_overlap"] = 0.7  # one group below the overlap target
    assert recommended(rows, candidates, judges) == "b"
    rows[2]["rho"] = 0.97
    assert recommended(rows, candidates, judges) is None


def test_the_panel_draws_seeded_rhythms_and_has_fast_among_its_candidates():
    a, b = random_rhythms(5, 3), random_rhythms(5, 3)
    assert a == b and a != random_rhythms(5, 4)
    assert all(math.pi / 3 - 1e-9 <= r.swing <= math.pi + 1e-9 for r in a)
    assert FAST_SEARCH in CANDIDATES.values()
    assert set(JUDGES.values()) <= set(CANDIDATES.values())
    assert [g[0] for g in GROUPS] == ["intact", "leg 0 lost", "weak:0=0.5"]


@needs_mujoco
def test_a_small_panel_against_a_judge_it_contains(tmp_path):
    candidates = {"fast": FAST_SEARCH, "rk4": JUDGES["mujoco"]}
    with make_executor("inline") as ex:
        data = run_ranking(Setup(), ex, 12, 5, candidates, {"mujoco": JUDGES["mujoco"]})
    rows = data["rows"]
    assert len(rows) == len(candidates) * len(GROUPS)
    own = [r for r in rows if r["setting"] == "rk4"]
    assert all(r["rho"] == 1.0 and r["top10_overlap"] == 1.0 for r in own)
    assert all(r["cpu_ratio_to_judge"] == 1.0 for r in own)
    fast = [r for r in rows if r["setting"] == "fast"]
    assert all(-1 <= r["rho_low"] <= r["rho"] <= r["rho_high"] <= 1 for r in fast)
    assert all(r["cpu_per_episode_s"] > 0 for r in fast)
    assert data["recommended"] in (None, "fast")
    paths = write_ranking(tmp_path, data)
    table = list(csv.DictReader(paths["csv"].open()))
    assert [float(t["rho"]) for t in table] == [r["rho"] for r in rows]
    assert json.loads(paths["json"].read_text())["rows"] == rows
    assert paths["md"].read_text().count("\n| mujoco |") == len(rows)


def test_ranking_goes_without_a_ladder(tmp_path):
    r = CliRunner().invoke(
        main, ["fidelity", "--ranking", "--ladder", "0.005:5,0.0025:5", "--out", str(tmp_path)]
    )
    assert r.exit_code == 2
    assert r.output.startswith("hexagait: error: --ladder: goes without --ranking")
    r = CliRunner().invoke(main, ["fidelity", "--ranking", "--rhythms", "5"])
    assert r.exit_code == 2 and "--rhythms" in r.output
