"""The genome and the behaviour descriptor of Intelligent Trial and Error's map (Cully et
al., Nature 521:503, 2015), and the episode that measures both.

* **Genome** (``GENOMES``): ``rhythm`` is the gait rhythm, the swing starts of legs 0, 1, 2, 4
  and 5 (leg 3 is held at phase 0, as in the evolution) and the swing duration in [P/6, P/2];
  ``rhythm+amplitudes`` adds, per leg, a stride scale on the BC relative amplitude and a lift
  scale on the CF swing bump (thesis 7.3). pyribs searches the unit cube; ``decode`` turns a
  point of it into a :class:`Gait`.
* **Descriptor**: the duty factor of each leg, the fraction of the scored window's control
  iterations in which its foot touches the ground (``duty_factors``), as Cully's; five bins
  per duty factor centred on 0, 0.25, 0.5, 0.75 and 1 (``BINS``, ``DUTY_RANGE``).
* **Performance**: r_GP of the same 5-MC episode as every other method (``score_gait``, full
  sensing: the contacts are needed); ``measured`` keeps what a map or a trial needs of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from hexagait.model import (
    ITERATIONS_PER_MC,
    N_LEGS,
    NO_DAMAGE,
    SWING_MAX,
    SWING_MIN,
    Condition,
    GaitRhythm,
    P,
    Trajectory,
    damage_vector,
    fixed_rhythm,
    free_legs,
)
from hexagait.sim import (
    SCORE_CYCLES,
    RunResult,
    Setup,
    damaged_setup,
    play_batch,
    score,
    window_start,
)

GENOMES = ("rhythm", "rhythm+amplitudes")
FREE_LEGS = free_legs(())
#: Range of the per-leg stride (BC) and lift (CF) scales of ``rhythm+amplitudes``.
SCALE_MIN, SCALE_MAX = 0.25, 1.0
#: Bins per duty factor and their range: centres 0, 0.25, 0.5, 0.75, 1 (Cully et al. 2015).
BINS = 5
DUTY_RANGE = (-0.125, 1.125)


# -- the gait and its episode ----------------------------------------------------------------
@dataclass(frozen=True)
class Gait:
    """A rhythm and per-leg amplitude scales (1: the thesis's primitives unchanged)."""

    rhythm: GaitRhythm
    stride: tuple[float, ...] = (1.0,) * N_LEGS  # scale of the BC relative amplitude
    lift: tuple[float, ...] = (1.0,) * N_LEGS  # scale of the CF swing bump above foot-down

    def __post_init__(self) -> None:
        for name in ("stride", "lift"):
            v = getattr(self, name)
            if len(v) != N_LEGS or not all(0.0 <= float(x) <= 1.0 for x in v):
                raise ValueError(f"{name} needs {N_LEGS} scales in [0, 1], got {v!r}")
            object.__setattr__(self, name, tuple(float(x) for x in v))


def scaled(tr: Trajectory, gait: Gait, mapping) -> Trajectory:
    """The trajectory with the gait's amplitude scales applied to BC and CF.

    BC is scaled about its mid-range (u -> s u), CF's swing bump above foot-down
    (u -> u - (1 - l)(u + 1)); a scale of 1 leaves the numbers exactly as they were."""
    s, lift = np.asarray(gait.stride), np.asarray(gait.lift)
    if (s == 1.0).all() and (lift == 1.0).all():
        return tr
    bc = tr.bc * s
    cf = tr.cf - (1.0 - lift) * (tr.cf + 1.0)
    return replace(tr, bc=bc, cf=cf, targets=mapping.joint_targets(bc, cf, tr.amputated))


def score_gait(
    gait: Gait, condition: Condition = NO_DAMAGE, setup: Setup | None = None
) -> RunResult:
    """Walk the gait for 5 MCs with full sensing and score it (``score_rhythm`` when every
    scale is 1, to the bit). The condition's damage acts from the start, as in
    ``score_rhythm``: the legs it treats as lost (``Condition.told``) are lifted, its
    shortened legs change the robot, its joint damage the servos."""
    return score_gaits([gait], condition, setup)[0]


def score_gaits(
    gaits: Sequence[Gait], condition: Condition = NO_DAMAGE, setup: Setup | None = None
) -> list[RunResult]:
    """``score_gait`` of many gaits in one batch (``episode.play_batch``: batched rollouts
    on an engine that batches, the same recordings)."""
    setup = setup or Setup()
    damage = condition.injury
    walked = damaged_setup(setup, damage)
    amp = damage_vector(condition.told())
    trajectories = [
        scaled(
            fixed_rhythm(g.rhythm, SCORE_CYCLES * ITERATIONS_PER_MC, amp, walked.mapping),
            g,
            walked.mapping,
        )
        for g in gaits
    ]
    recordings = play_batch(trajectories, setup, [damage] * len(trajectories), full=True)
    return [score(tr, rec, walked) for tr, rec in zip(trajectories, recordings, strict=True)]


def duty_factors(contacts: np.ndarray, start: int = 0) -> np.ndarray:
    """Fraction of the iterations from ``start`` on in which each foot touches the ground.

    ``contacts`` is (n, 6) booleans (``Recording.contacts``); the result is six numbers in
    [0, 1] (Cully et al. 2015's behaviour descriptor)."""
    c = np.asarray(contacts, dtype=bool)[start:]
    if c.ndim != 2 or c.shape[1] != N_LEGS or len(c) == 0:
        raise ValueError(f"contacts must be (n, {N_LEGS}) with n > {start}, got {c.shape}")
    return c.mean(axis=0)


# -- the genome ------------------------------------------------------------------------------
def genome_dim(genome: str) -> int:
    check_genome(genome)
    return len(FREE_LEGS) + 1 + (2 * N_LEGS if genome == "rhythm+amplitudes" else 0)


def check_genome(genome: str) -> str:
    if genome not in GENOMES:
        raise ValueError(f"genome: must be one of {', '.join(GENOMES)}, got {genome!r}")
    return genome


def decode(x: Sequence[float], genome: str) -> Gait:
    """A point of the unit cube -> the gait (phases x P, swing and scales over their ranges)."""
    u = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    if len(u) != genome_dim(genome):
        raise ValueError(f"a {genome} genome has {genome_dim(genome)} numbers, got {len(u)}")
    phases = np.zeros(N_LEGS)
    phases[list(FREE_LEGS)] = np.mod(u[: len(FREE_LEGS)] * P, P)
    swing = SWING_MIN + u[len(FREE_LEGS)] * (SWING_MAX - SWING_MIN)
    rhythm = GaitRhythm(tuple(phases), float(swing), "map")
    if genome == "rhythm":
        return Gait(rhythm)
    rest = SCALE_MIN + u[len(FREE_LEGS) + 1 :] * (SCALE_MAX - SCALE_MIN)
    return Gait(rhythm, tuple(rest[:N_LEGS]), tuple(rest[N_LEGS:]))


# -- evaluation (runs in the workers) ------------------------------------------------------
@dataclass(frozen=True)
class MapEvaluation:
    r_gp: float | None  # None: the episode failed
    status: str
    duty: tuple[float, ...]  # six duty factors over the scored window
    speed: float | None  # forward metres per MC over the scored window
    steps: int  # physics steps, settling included


def measured(res: RunResult, setup: Setup) -> MapEvaluation:
    """What a map (or a trial) keeps of a scored episode: r_GP, status, duty factors, speed."""
    rec = res.recording
    assert rec.contacts is not None  # map episodes sense the feet
    duty = duty_factors(rec.contacts, window_start(rec.n)) if rec.n else np.zeros(N_LEGS)
    status = res.status if res.r_gp is not None or res.status != "ok" else "incomplete"
    steps = (setup.sim.settle_iterations + res.n) * setup.sim.steps_per_iteration
    return MapEvaluation(res.r_gp, status, tuple(map(float, duty)), res.speed, steps)


def evaluate_batch(
    setup: Setup,
    genome: str,
    batch: list[tuple[float, ...]],
    condition: Condition = NO_DAMAGE,
) -> list[MapEvaluation]:
    """Score each unit-cube genome of ``batch`` under ``condition`` (the intact robot by
    default; a map built on a damaged robot, a prior) (top level: picklable), the
    batch in one call."""
    gaits = [decode(x, genome) for x in batch]
    return [measured(res, setup) for res in score_gaits(gaits, condition, setup)]


def evaluate_gaits(
    setup: Setup, amputated: tuple[int, ...], batch: list[Gait]
) -> list[MapEvaluation]:
    """Score each gait of ``batch`` with ``amputated`` lost (top level: picklable), e.g. every
    elite of a map on the damaged robot, the best ITE could find in that map."""
    return [measured(res, setup) for res in score_gaits(batch, Condition.of(amputated), setup)]
