"""The benchmark protocol's settings (docs/benchmark.md): the damages of its two splits, its
tracks, and ``BenchmarkConfig``, the defaults, ranges and help of ``hexagait benchmark``.

Here rather than in ``hexagait.benchmark.run``, which runs the protocol, because that module
needs the gym extra and the command's options are made before it is imported.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from hexagait.infra import check_ranges, param
from hexagait.sim import Setup, parse_terrain

#: Damages an agent may be tuned on: legs 0, 4 and 2 (the thesis's scenarios) lost or weak.
TRAIN_DAMAGES = ("lost:0", "lost:4", "lost:2", "weak:0=0.3", "weak:4=0.3", "weak:2=0.3")
#: The held-out damages: the mirror legs 1, 5, 3 lost, a short and a locked leg, and two
#: two-leg losses (a front and a hind leg on opposite sides, a front and a middle one).
TEST_DAMAGES = (
    "lost:1",
    "lost:5",
    "lost:3",
    "short:1=0.5",
    "locked:5.cf=0.3",
    "lost:0+lost:3",
    "lost:0+lost:5",
)
#: Held-out damage on rough ground (docs/terrain.md): the test split's losses of one and of two
#: legs on 1 cm rough ground. A split of its own, so that the test split's scores stay
#: comparable with earlier ones.
ROUGH_TEST_DAMAGES = ("lost:1", "lost:5", "lost:3", "lost:0+lost:3", "lost:0+lost:5")
SPLITS = {"train": TRAIN_DAMAGES, "test": TEST_DAMAGES, "test-rough": ROUGH_TEST_DAMAGES}
#: The ground of each split not on flat ground: (terrain, terrain_seed) (``sim.terrain``).
SPLIT_GROUNDS = {"test-rough": ("rough:0.01", 0)}
#: The tracks: the rhythm environment (one trial per step) and the joint-level one.
TRACK_NAMES = ("rhythm", "joint")
#: Trials per run on the rhythm track: a few dozen, the scale of IT&E's adaptations.
BUDGET = 24


@dataclass(frozen=True)
class BenchmarkConfig:
    """What a benchmark runs: the split, runs per damage, the budget, the track, the seed."""

    split: str = param(
        "test",
        "The damages to evaluate on (docs/benchmark.md); test-rough: held-out damage on 1 cm "
        "rough ground.",
        choices=("test", "train", "test-rough"),
    )
    runs: int = param(3, "Runs per damage.", low=1)
    budget: int = param(BUDGET, "Trials per run on the rhythm track.", low=1)
    track: str = param(
        "rhythm",
        "The environment the given agents run on: HexapodRhythm-v0 or Hexapod-v0.",
        choices=TRACK_NAMES,
    )
    seed: int = param(0, "Root seed of every run.")

    def __post_init__(self) -> None:
        check_ranges(self)


def split_setup(setup: Setup, split: str) -> Setup:
    """``setup`` on the ground of ``split`` (``SPLIT_GROUNDS``; flat ground for the others). A
    ``setup`` already on another terrain than the split's is refused (a one-line ValueError)."""
    if split not in SPLIT_GROUNDS:
        return setup
    terrain, seed = SPLIT_GROUNDS[split]
    here = (setup.sim.terrain, setup.sim.terrain_seed)
    if here != (terrain, seed) and not parse_terrain(setup.sim.terrain).flat:
        raise ValueError(
            f"split {split} walks on terrain {terrain} (seed {seed}), not on {here[0]}: drop the "
            "terrain setting or evaluate on damages of your own"
        )
    return replace(setup, sim=replace(setup.sim, terrain=terrain, terrain_seed=seed))
