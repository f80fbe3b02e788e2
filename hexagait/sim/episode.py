"""One episode: a controller's trajectory played in the simulation and scored.

Every method ends in a :class:`RunResult`: what the controller commanded (a
:class:`~hexagait.model.trajectory.Trajectory`), what the simulation measured (a
:class:`~hexagait.sim.recording.Recording`), the reward terms per iteration and r_GP over the final
five MCs. ``log_columns`` turns it into the per-iteration CSV and ``write_run`` writes the
CSV and the JSON sidecar.
"""

from __future__ import annotations

import platform
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from hexagait.infra import logs
from hexagait.model import (
    ITERATIONS_PER_MC,
    JOINTS,
    N_LEGS,
    Damage,
    JointMapping,
    Morphology,
    Trajectory,
)
from hexagait.sim.config import SimConfig
from hexagait.sim.engine import Engine
from hexagait.sim.engines import DEFAULT_ENGINE, ENGINES
from hexagait.sim.recording import Recording, roll_pitch, yaw
from hexagait.sim.reward import (
    RAW_COLUMNS,
    WEIGHTED_COLUMNS,
    RewardWeights,
    r_gp,
    reward_terms,
    total_reward,
    weighted_terms,
)

SCORE_CYCLES = 5
#: Measured joint angles in the log, in URDF joint order: q0_bc, q0_cf, q0_ft, q1_bc, ...
JOINT_COLUMNS = tuple(f"q{leg}_{j}" for leg in range(N_LEGS) for j in JOINTS)


@dataclass(frozen=True)
class Setup:
    """Everything about the world and the scoring that is not the method itself."""

    sim: SimConfig = field(default_factory=SimConfig)
    morphology: Morphology = field(default_factory=Morphology)
    mapping: JointMapping = field(default_factory=JointMapping)
    weights: RewardWeights = field(default_factory=RewardWeights)
    #: Show the world in PyBullet's window, paced to real time. How a run is
    #: watched, not what it is: left out of ``as_dict``, so sidecars and identities ignore it.
    gui: bool = False

    def __post_init__(self) -> None:
        # a posture is solved for the robot that walks (``model.posture``): bind it here,
        # so that every ``replace`` of the morphology (a shortened leg) rebinds it
        if self.mapping.posture != "none" and self.mapping.design != self.morphology:
            object.__setattr__(self, "mapping", replace(self.mapping, design=self.morphology))

    def as_dict(self) -> dict[str, Any]:
        return {
            "sim": self.sim.as_dict(),
            "morphology": self.morphology.as_dict(),
            "morphology_digest": self.morphology.digest(),
            "joint_mapping": self.mapping.as_dict(),
            "reward": self.weights.as_dict(),
            "iterations_per_mc": ITERATIONS_PER_MC,
        }


def damaged_setup(setup: Setup, damage: Damage | None) -> Setup:
    """The setup whose robot carries ``damage``'s shortened legs (a new ``Morphology``)."""
    if damage is None or not damage.changes_geometry:
        return setup
    scale = tuple(
        a * b for a, b in zip(setup.morphology.tibia_scale, damage.tibia_scale(), strict=True)
    )
    return replace(setup, morphology=replace(setup.morphology, tibia_scale=scale))


#: This process's engine instances, one per engine, each with the settings it was built for
#: (a cache, not configuration: a new setup of the same engine replaces that engine's).
_SIMS: dict[str, tuple[tuple, Engine]] = {}


def simulation(setup: Setup) -> Engine:
    """The process's simulation for this setup: one instance per engine per process, reused.

    A search on one engine judged on another keeps both engines' instances
    in a worker; a setup of the same engine with other settings replaces that engine's.
    ``setup.sim.engine`` picks the class from the registry (``hexagait.sim.engines``), which
    imports an engine only when asked for."""
    key = (setup.sim, setup.morphology, setup.gui)
    held = _SIMS.get(setup.sim.engine)
    if held is not None and held[0] == key:
        return held[1]
    if held is not None:
        del _SIMS[setup.sim.engine]
        held[1].close()
    sim: Engine = ENGINES[setup.sim.engine].load()(setup.sim, setup.morphology, gui=setup.gui)
    _SIMS[setup.sim.engine] = (key, sim)
    return sim


@dataclass(frozen=True)
class RunResult:
    """A scored episode (``score`` makes it; nothing changes it afterwards)."""

    trajectory: Trajectory
    recording: Recording
    terms: np.ndarray  # (n, 5) raw reward terms
    weights: RewardWeights
    r_gp: float | None  # None when the run failed (tipped over, blew up, too short)
    extra_columns: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def status(self) -> str:
        return self.recording.status

    @property
    def n(self) -> int:
        return self.recording.n

    @property
    def speed(self) -> float | None:
        """Forward metres per MC over the scored window (None when the run got no r_GP)."""
        if self.r_gp is None:
            return None
        return float(self.terms[window_start(self.n) :, 0].sum() / SCORE_CYCLES)

    @property
    def weighted(self) -> np.ndarray:
        return weighted_terms(self.terms, self.weights)

    @property
    def reward(self) -> np.ndarray:
        return total_reward(self.weighted)


def play(
    trajectory: Trajectory,
    setup: Setup,
    full: bool = True,
    damage: Damage | None = None,
    damage_at: int = 0,
    per_step: bool = False,
) -> Recording:
    """Run a precomputed trajectory in a fresh world of this process's simulation.

    ``full=False`` reads only what the reward needs (``Engine.reset``). ``damage`` (its
    joint damage: weak, slow, free, locked) strikes before iteration ``damage_at``; lost legs
    are already in the trajectory, and a shortened leg in ``setup.morphology``. On an engine
    that batches, an episode damaged from the start (or not at all: ``damage_at`` is then
    moot, as for adapt's amputations, which are in the trajectory) is one rollout
    (``play_batch``), the same recording as the per-step path, iteration by iteration
    (``advance``), which ``per_step`` takes whatever the engine."""
    no_change = damage is None or damage_at <= 0
    if not per_step and batched(setup) and no_change:  # one call: no Python per iteration
        return simulation(setup).play_batch([trajectory.targets], full, damage)[0]
    sim = simulation(setup)
    if damage is None or damage_at <= 0:
        sim.reset(trajectory.targets[0], full, damage)
        sim.advance(trajectory.targets)
    else:
        sim.reset(trajectory.targets[0], full)
        if sim.advance(trajectory.targets[:damage_at]) == "ok":
            sim.set_damage(damage)
            sim.advance(trajectory.targets[damage_at:])
    return sim.recording()


def play_batch(
    trajectories: Sequence[Trajectory],
    setup: Setup,
    damages: Sequence[Damage | None] | None = None,
    threads: int = 1,
    full: bool = False,
) -> list[Recording]:
    """Recordings of precomputed trajectories, each with its damage from the start (its
    shortened legs, its joint damage), as ``play(tr, damaged_setup(setup, d), full, d)``
    records them one by one (lean by default: what r_GP needs).

    On an engine whose capabilities are ``batched`` (MuJoCo) the episodes of each robot and
    damage go to its ``Engine.play_batch`` in one call, on ``threads`` threads; elsewhere
    they run one after the other in this process's world."""
    damages = list(damages) if damages is not None else [None] * len(trajectories)
    if len(damages) != len(trajectories):
        raise ValueError(f"play_batch: {len(trajectories)} trajectories but {len(damages)} damages")
    if not batched(setup):
        return [
            play(tr, damaged_setup(setup, d), full, d, per_step=True)
            for tr, d in zip(trajectories, damages, strict=True)
        ]
    groups: dict[Damage | None, list[int]] = {}
    for i, d in enumerate(damages):
        groups.setdefault(d, []).append(i)
    out: list[Recording | None] = [None] * len(trajectories)
    for d, idx in groups.items():
        sim = simulation(damaged_setup(setup, d))
        recordings = sim.play_batch([trajectories[i].targets for i in idx], full, d, threads)
        for i, rec in zip(idx, recordings, strict=True):
            out[i] = rec
    return [r for r in out if r is not None]


def batched(setup: Setup) -> bool:
    """Open-loop episodes of this setup run batched (``Engine.play_batch``): its engine's
    capabilities say ``batched``, and no window is asked for."""
    return ENGINES[setup.sim.engine].capabilities.batched and not setup.gui


def score(
    trajectory: Trajectory,
    recording: Recording,
    setup: Setup,
    extra_columns: dict[str, np.ndarray] | None = None,
) -> RunResult:
    """Reward terms over the whole run and r_GP over its final five MCs."""
    n = recording.n
    functional = ~trajectory.amputated[:n]
    terms = reward_terms(recording, functional)
    complete = recording.status == "ok" and n == trajectory.n
    value = None
    if complete and n >= SCORE_CYCLES * ITERATIONS_PER_MC:
        reward = total_reward(weighted_terms(terms, setup.weights))
        value = r_gp(reward, ITERATIONS_PER_MC, SCORE_CYCLES)
    return RunResult(trajectory, recording, terms, setup.weights, value, extra_columns or {})


def check_cycles(cycles: int, name: str = "cycles") -> int:
    """``cycles`` MCs are enough for r_GP's 5-MC window, or a ValueError naming ``name``."""
    if cycles < SCORE_CYCLES:
        raise ValueError(f"{name}: must be at least {SCORE_CYCLES}: r_GP uses a 5-MC window")
    return cycles


def window_start(n: int) -> int:
    return max(0, n - SCORE_CYCLES * ITERATIONS_PER_MC)


def log_columns(result: RunResult, control_dt: float) -> dict[str, np.ndarray]:
    """The per-iteration CSV columns (see docs/architecture.md for their meaning)."""
    tr, rec = result.trajectory, result.recording
    n = rec.n
    k = np.arange(n)
    cols: dict[str, np.ndarray] = {
        "iteration": k,
        "time": (k + 1) * control_dt,
        "mc": k // ITERATIONS_PER_MC,
        "phi_mc": tr.phi_mc[:n],
    }
    phases = np.where(tr.amputated[:n], np.nan, tr.phases[:n])
    for leg in range(N_LEGS):
        cols[f"phi{leg}"] = phases[:, leg]
    cols["swing"] = tr.swing[:n]
    for leg in range(N_LEGS):
        cols[f"sw{leg}"] = tr.s_sw[:n, leg]
    for leg in range(N_LEGS):
        cols[f"amp{leg}"] = tr.amputated[:n, leg]
    pos = rec.position[1:]
    quat = rec.quaternion[1:]
    roll, pitch = roll_pitch(quat)
    cols.update(x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], yaw=yaw(quat), roll=roll, pitch=pitch)
    if rec.contacts is not None:
        for leg in range(N_LEGS):
            cols[f"contact{leg}"] = rec.contacts[:, leg]
    for leg in range(N_LEGS):
        cols[f"tau_cf{leg}"] = rec.cf_torque[:, leg]
    if rec.body_contact is not None:
        cols["body_contact"] = rec.body_contact
    if rec.joint_positions is not None:
        for j, name in enumerate(JOINT_COLUMNS):
            cols[name] = rec.joint_positions[:, j]
    weighted = result.weighted
    for j, column in enumerate(RAW_COLUMNS):
        cols[column] = result.terms[:, j]
    for j, column in enumerate(WEIGHTED_COLUMNS):
        cols[column] = weighted[:, j]
    reward = total_reward(weighted)
    cols["r"] = reward
    start = window_start(n)
    cum = np.full(n, np.nan)
    cum[start:] = np.cumsum(reward[start:])
    cols["r_cum"] = cum
    cols.update({name: np.asarray(v)[:n] for name, v in result.extra_columns.items()})
    return cols


#: The format of a run's sidecar, ``<name>.json`` beside its log (``write_run``).
LOG_FORMAT = "hexagait-log/1"

#: What a reader needs of a run log (``log_columns`` writes more); ``is_log_header`` and
#: ``read_log`` are the one rule for what a run log is.
LOG_REQUIRED = (
    ("iteration", "mc", "phi_mc", "swing", "x", "y")
    + tuple(f"phi{leg}" for leg in range(N_LEGS))
    + tuple(f"sw{leg}" for leg in range(N_LEGS))
)


def is_log_header(header: list[str]) -> bool:
    return all(c in header for c in LOG_REQUIRED)


def read_log(path: Path) -> dict[str, np.ndarray]:
    """A run's CSV log, checked for the columns a reader needs and for at least one row."""
    cols = logs.read_columns(path)
    missing = [c for c in LOG_REQUIRED if c not in cols]
    if missing:
        raise ValueError(f"{path}: not a hexagait run log (missing columns {', '.join(missing)})")
    if len(cols["iteration"]) == 0:
        raise ValueError(f"{path}: the log has no iterations")
    return cols


def phases_json(phases: np.ndarray, amputated: np.ndarray) -> list[float | None]:
    return [None if amputated[i] else float(phases[i]) for i in range(N_LEGS)]


def environment(engine: str = DEFAULT_ENGINE) -> dict[str, str]:
    """The versions a sidecar records: the package's, Python's, NumPy's, the default engine's
    (a core dependency, always there) and ``engine``'s."""
    env = {
        "hexagait": logs.package_version(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    for name in dict.fromkeys((DEFAULT_ENGINE, engine)):
        entry = ENGINES[name]
        env[entry.version_key] = entry.library_version()
    return env


def write_run(
    out: Path,
    name: str,
    result: RunResult,
    summary: dict[str, Any],
    config: dict[str, Any],
    setup: Setup,
) -> dict[str, Path]:
    """Write ``<name>.csv`` and ``<name>.json`` (the sidecar, ``LOG_FORMAT``) into ``out``;
    returns their paths."""
    out = logs.ensure_dir(out)
    csv_path = logs.write_columns(out / f"{name}.csv", log_columns(result, setup.sim.control_dt))
    json_path = logs.write_sidecar(
        out / f"{name}.json",
        LOG_FORMAT,
        summary=summary,
        config=config,
        setup=setup.as_dict(),
        environment=environment(setup.sim.engine),
        log=csv_path.name,
    )
    return {"csv": csv_path, "json": json_path}
