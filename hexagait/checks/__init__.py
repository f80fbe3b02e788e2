"""The tool checking its own settings: physics convergence (``fidelity``), whether a cheap
search setting ranks gaits as the judge does (``ranking``), episodes per second and the
loop's overhead (``throughput``; ``throughput_gym``: the same walk through a Gymnasium
environment, extra ``[gym]``), β from the reference gaits (``calibration``) and the
competitor's sensitivity to α (``alpha_sweep``). None of them is the study; each answers
whether a setting the study uses holds.

The names load on first use (PEP 562): the command line imports ``checks.throughput`` for
its options without importing the physics ladders behind the others.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hexagait.checks.alpha_sweep import run_alpha_sweep, sweep_markdown
    from hexagait.checks.calibration import calibrate
    from hexagait.checks.fidelity import run_fidelity
    from hexagait.checks.ranking import run_ranking, write_ranking
    from hexagait.checks.throughput import (
        ThroughputConfig,
        run_episode_throughput,
        run_throughput,
    )

#: Each public name and the module that owns it.
_OWNERS = {
    "run_alpha_sweep": "alpha_sweep",
    "sweep_markdown": "alpha_sweep",
    "calibrate": "calibration",
    "run_fidelity": "fidelity",
    "run_ranking": "ranking",
    "write_ranking": "ranking",
    "ThroughputConfig": "throughput",
    "run_episode_throughput": "throughput",
    "run_throughput": "throughput",
}

__all__ = [
    "ThroughputConfig",
    "run_alpha_sweep",
    "calibrate",
    "run_episode_throughput",
    "run_fidelity",
    "run_ranking",
    "run_throughput",
    "sweep_markdown",
    "write_ranking",
]


def __getattr__(name: str) -> Any:
    if name in _OWNERS:
        return getattr(import_module(f"hexagait.checks.{_OWNERS[name]}"), name)
    raise AttributeError(f"module 'hexagait.checks' has no attribute {name!r}")
