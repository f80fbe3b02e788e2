"""The physics engines hexagait can run on: one registry, name -> entry.

Everything that names an engine reads it from here: ``SimConfig``'s validation of ``engine``,
``episode.simulation`` (which class to build), ``episode.environment`` (which versions a
sidecar records), the command line's choice of engine and ``throughput``. An entry names its
class by import path and loads it only when asked, so importing the registry imports no engine
(MuJoCo is an optional extra). docs/architecture.md shows how a third engine is added.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class EngineCapabilities:
    """What an engine can do besides the episode interface every engine has.

    ``gui``: a window a person can watch (``Setup.gui``). ``batched``: several episodes in
    one call (``Engine.play_batch``)."""

    gui: bool
    batched: bool


@dataclass(frozen=True)
class EngineEntry:
    """One engine: its class and version function by import path ("module:name"), what it
    can do, and what to install when its library is missing (None: a core dependency)."""

    name: str  # as ``SimConfig.engine`` spells it
    title: str  # as people spell it, in messages
    engine_class: str
    capabilities: EngineCapabilities
    #: The key of the engine library's version in a sidecar's ``environment``.
    version_key: str
    version: str
    install_hint: str | None = None

    def load(self) -> type:
        """The engine's class, a ``hexagait.sim.engine.Engine`` (imports its module, not its
        physics library; the registry imports no engine module, which imports the registry)."""
        cls: type = _attribute(self.engine_class)
        return cls

    def library_version(self) -> str:
        """The engine library's version (imports the library; ValueError naming the
        install hint when it is missing)."""
        return str(_attribute(self.version)())

    def missing_library(self) -> ValueError:
        """The one-line error for this engine when its optional library is not installed."""
        return ValueError(f"engine: {self.name} needs the {self.title} extra: {self.install_hint}")


def _attribute(path: str) -> Any:
    module, _, name = path.partition(":")
    return getattr(importlib.import_module(module), name)


#: The engine of a default ``SimConfig``; its library is a core dependency, so every
#: sidecar records its version.
DEFAULT_ENGINE = "pybullet"

ENGINES: dict[str, EngineEntry] = {
    entry.name: entry
    for entry in (
        EngineEntry(
            name="pybullet",
            title="PyBullet",
            engine_class="hexagait.sim.world:PyBulletSimulation",
            capabilities=EngineCapabilities(gui=True, batched=False),
            version_key="pybullet_api",
            version="hexagait.sim.world:pybullet_version",
        ),
        EngineEntry(
            name="mujoco",
            title="MuJoCo",
            engine_class="hexagait.sim.mujoco_world:MujocoSimulation",
            capabilities=EngineCapabilities(gui=False, batched=True),
            version_key="mujoco",
            version="hexagait.sim.mujoco_world:mujoco_version",
            install_hint="pip install 'hexagait[mujoco]'",
        ),
    )
}


def engine_entry(name: str) -> EngineEntry:
    """The registry's entry for ``name``, or a one-line ValueError listing the engines."""
    entry = ENGINES.get(name)
    if entry is None:
        raise ValueError(f"engine: must be one of {', '.join(ENGINES)}, got {name!r}")
    return entry
