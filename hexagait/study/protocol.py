"""The benchmark protocol's settings (docs/benchmark.md): the damages of its two splits, its
tracks, and ``BenchmarkConfig``, the defaults, ranges and help of ``hexagait benchmark``.

Here rather than in ``hexagait.gym.benchmark``, which runs the protocol, because that module
needs the gym extra and the command's options are made before it is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexagait.infra.params import check_ranges, param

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
SPLITS = {"train": TRAIN_DAMAGES, "test": TEST_DAMAGES}
#: The tracks: the rhythm environment (one trial per step) and the joint-level one.
TRACK_NAMES = ("rhythm", "joint")
#: Trials per run on the rhythm track: a few dozen, the scale of IT&E's adaptations.
BUDGET = 24


@dataclass(frozen=True)
class BenchmarkConfig:
    """What a benchmark runs: the split, runs per damage, the budget, the track, the seed."""

    split: str = param(
        "test", "The damages to evaluate on (docs/benchmark.md).", choices=("test", "train")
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
