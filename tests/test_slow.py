"""Long experiments behind the claims of the method issues: opt in with `make test-slow`."""

import math

import numpy as np
import pytest

from hexagait.infra.parallel import make_executor
from hexagait.methods.adapt import run_adapt
from hexagait.methods.evolution.optimiser import EvolutionConfig
from hexagait.methods.evolution.run import run_evolution
from hexagait.methods.miguel import run_miguel
from hexagait.methods.scoring import score_rhythm
from hexagait.model.condition import NO_DAMAGE, Condition
from hexagait.model.rhythm import REFERENCE_GAITS
from hexagait.sim.episode import Setup

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("leg", [0, 4, 2])
def test_adapt_with_physics_over_ten_seeds(leg):
    """Shorter swings towards 2pi/3, rules obeyed when settled, never a failed walk."""
    settled = 0
    for seed in range(10):
        result, data = run_adapt(Condition.of([leg]), seed)
        assert data["status"] == "ok" and data["r_gp"] > 0
        assert data["swing"] < 0.75 * math.pi
        if data["settled"]:
            settled += 1
            assert max(data["conflict_overlap"].values()) < 0.03
            assert data["support_fraction"] > 0.97
    assert settled >= {0: 7, 4: 9, 2: 5}[leg]


def test_miguel_self_organises_on_the_intact_robot_and_keeps_walking_after_amputation():
    intact = [run_miguel(NO_DAMAGE, s)[1] for s in range(5)]
    locking = np.median(
        [np.median([x for x in d["phase_locking"] if x is not None]) for d in intact]
    )
    assert locking > 0.8
    speed = np.median([d["speed_m_per_mc"] for d in intact])
    lost = np.median([run_miguel(Condition.of((0,)), s)[1]["speed_m_per_mc"] for s in range(5)])
    # It keeps walking without leg 0. It no longer slows down: with the physical servo and
    # the rescaled learner its median speed over these seeds is 0.1999 m per MC against
    # 0.1972 intact (the severity study finds the same, docs/damage.md), so only the floor
    # is a property of the method.
    assert 0.3 * speed < lost


def test_full_thesis_evolution_beats_every_reference_gait_without_leg_0(tmp_path):
    setup = Setup()
    best_reference = max(
        score_rhythm(g, Condition.of((0,)), 5, setup).r_gp for g in REFERENCE_GAITS.values()
    )
    with make_executor("local", workers=2) as ex:
        summary = run_evolution(EvolutionConfig(), Condition.of((0,)), 0, setup, tmp_path, ex)
    assert summary["generations"] == 50 and summary["best"]["r_gp"] >= best_reference
