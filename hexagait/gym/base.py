"""The engine base of the environments (as Gymnasium's ``MujocoEnv`` is of ``ant_v5``): the
world's ``Setup``, the episode's damage and the claim on the process's one engine instance.

The environments drive the project's own simulation (``hexagait.sim.episode.simulation``: one
engine instance per process, reused) and score with ``hexagait.sim.reward``; nothing of the
physics is copied here.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import gymnasium
import numpy as np

from hexagait.model import Damage, check_walkable
from hexagait.sim import (
    RewardWeights,
    Setup,
    apply_sim_options,
    damaged_setup,
    load_weights,
    simulation,
)

#: Which environment last reset each engine instance (by the instance's id): two
#: environments in one process share the engine, so only the last one to reset may step.
_CLAIMS: dict[int, object] = {}
#: What ``reset(options=...)`` takes.
RESET_OPTIONS = ("damage", "damage_at", "terrain", "terrain_seed")


@dataclass(frozen=True)
class EpisodeDamage:
    """An episode's damage and when it strikes (``damage_at``, in the environment's steps)."""

    damage: Damage
    at: int

    @property
    def lost(self) -> tuple[int, ...]:
        return self.damage.lost


def make_setup(
    engine: str | None = None,
    sim: Iterable[str] = (),
    weights: str | RewardWeights = "calibrated",
    setup: Setup | None = None,
) -> Setup:
    """The world of an environment: ``setup`` (default ``Setup()``) on ``engine`` (default:
    the setup's, PyBullet), with ``sim`` settings (``NAME=VALUE``, the commands' simulation
    settings) and reward ``weights`` ('calibrated', 'thesis', a weights file, or a
    ``RewardWeights``)."""
    base = setup or Setup()
    config = base.sim if engine is None else replace(base.sim, engine=engine)
    config, morphology = apply_sim_options(tuple(sim), config, base.morphology)
    w = weights if isinstance(weights, RewardWeights) else load_weights(weights)
    return replace(base, sim=config, morphology=morphology, weights=w)


def parse_damage(specs: str | Iterable[str] | Damage | None) -> Damage:
    """A damage from damage specs as the commands take them (one string, a list of them, or
    a ``Damage``), with its lost legs checked walkable."""
    if isinstance(specs, Damage):
        damage = specs
    elif specs is None:
        damage = Damage()
    else:
        damage = Damage.parse([specs] if isinstance(specs, str) else list(specs))
    check_walkable(damage.lost)
    return damage


def count(value: Any, name: str, least: int = 1) -> int:
    """An integer of at least ``least``, or a ValueError naming the parameter ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
        raise ValueError(f"{name} must be an integer of at least {least}, got {value!r}")
    return int(value)


class HexapodBase(gymnasium.Env):
    """What both environments share: the world, the damage and the engine instance.

    ``engine`` ('pybullet', 'mujoco'; default the setup's), ``sim`` (``NAME=VALUE`` settings,
    the commands' simulation settings), ``weights`` and ``setup`` make the world
    (``make_setup``); ``damage`` (damage specs) and ``damage_at`` are the defaults of every
    episode, and ``reset(options={"damage": [...], "damage_at": k})`` overrides them for one
    episode, as ``"terrain"`` and ``"terrain_seed"`` override the ground (``sim.terrain``).
    The environments take these as keywords (``**world``).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        engine: str | None = None,
        damage: str | Iterable[str] | None = None,
        damage_at: int = 0,
        sim: Iterable[str] = (),
        weights: str | RewardWeights = "calibrated",
        setup: Setup | None = None,
    ) -> None:
        self.setup = make_setup(engine, sim, weights, setup)
        self.default_damage = parse_damage(damage)
        self.default_damage_at = self._check_at(damage_at)

    @property
    def engine(self) -> str:
        return self.setup.sim.engine

    @staticmethod
    def _check_at(at: Any) -> int:
        return count(at, "damage_at", 0)

    def episode_damage(self, options: Mapping[str, Any] | None) -> EpisodeDamage:
        """The damage of the episode ``reset`` starts: ``options`` over the defaults."""
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(
                f"reset options are {', '.join(RESET_OPTIONS)}, got {', '.join(unknown)}"
            )
        damage = parse_damage(options["damage"]) if "damage" in options else self.default_damage
        at = self._check_at(options.get("damage_at", self.default_damage_at))
        return EpisodeDamage(damage, at)

    def episode_ground(self, options: Mapping[str, Any] | None) -> Setup:
        """The setup of the episode ``reset`` starts: the environment's, on the ground that
        ``options``' terrain and terrain_seed give (``sim.terrain``; default the
        environment's). Another ground is another world: the process's engine instance is
        rebuilt for it, once per change of ground."""
        options = dict(options or {})
        changes = {k: options[k] for k in ("terrain", "terrain_seed") if k in options}
        if not changes:
            return self.setup
        if "terrain" in changes and not isinstance(changes["terrain"], str):
            raise ValueError(f"terrain must be a terrain spec string, got {changes['terrain']!r}")
        seed = changes.get("terrain_seed", 0)
        if isinstance(seed, np.integer):
            changes["terrain_seed"] = int(seed)
        return replace(self.setup, sim=replace(self.setup.sim, **changes))

    def world(self, damage: Damage, ground: Setup | None = None) -> Setup:
        """The episode's setup (``ground``, default the environment's): a shortened leg is
        another robot, so it acts from the start."""
        return damaged_setup(self.setup if ground is None else ground, damage)

    def claim(self, setup: Setup) -> Any:
        """The process's engine instance for ``setup``, claimed by this environment."""
        sim = simulation(setup)
        _CLAIMS[id(sim)] = self
        return sim

    def holds(self, sim: Any) -> bool:
        """Whether no other environment has reset ``sim`` since this one did."""
        return _CLAIMS.get(id(sim)) is self
