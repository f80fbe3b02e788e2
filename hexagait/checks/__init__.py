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

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.checks.alpha_sweep import (
        parse_alphas,
        parse_seeds,
        run_alpha_sweep,
        sweep_markdown,
    )
    from hexagait.checks.calibration import calibrate
    from hexagait.checks.fidelity import DEFAULT_LADDER, panel, run_fidelity
    from hexagait.checks.ranking import (
        CANDIDATES,
        GROUPS,
        JUDGES,
        ranking_markdown,
        run_ranking,
        write_ranking,
    )
    from hexagait.checks.throughput import ThroughputConfig, run_episode_throughput, run_throughput
    from hexagait.checks.throughput_gym import tripod_steps

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "CANDIDATES": "hexagait.checks.ranking",
    "DEFAULT_LADDER": "hexagait.checks.fidelity",
    "GROUPS": "hexagait.checks.ranking",
    "JUDGES": "hexagait.checks.ranking",
    "ThroughputConfig": "hexagait.checks.throughput",
    "calibrate": "hexagait.checks.calibration",
    "panel": "hexagait.checks.fidelity",
    "parse_alphas": "hexagait.checks.alpha_sweep",
    "parse_seeds": "hexagait.checks.alpha_sweep",
    "ranking_markdown": "hexagait.checks.ranking",
    "run_alpha_sweep": "hexagait.checks.alpha_sweep",
    "run_episode_throughput": "hexagait.checks.throughput",
    "run_fidelity": "hexagait.checks.fidelity",
    "run_ranking": "hexagait.checks.ranking",
    "run_throughput": "hexagait.checks.throughput",
    "sweep_markdown": "hexagait.checks.alpha_sweep",
    "tripod_steps": "hexagait.checks.throughput_gym",
    "write_ranking": "hexagait.checks.ranking",
}

__all__ = [
    "CANDIDATES",
    "DEFAULT_LADDER",
    "GROUPS",
    "JUDGES",
    "ThroughputConfig",
    "calibrate",
    "panel",
    "parse_alphas",
    "parse_seeds",
    "ranking_markdown",
    "run_alpha_sweep",
    "run_episode_throughput",
    "run_fidelity",
    "run_ranking",
    "run_throughput",
    "sweep_markdown",
    "tripod_steps",
    "write_ranking",
]

__getattr__ = lazy_names(__name__, _OWNERS)
