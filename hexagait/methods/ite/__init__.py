"""Intelligent Trial and Error (Cully et al. 2015): the genome and descriptor (``genome``), the
behaviour map's run (MAP-Elites, pyribs: ``map_run``) and files (``map_file``), and M-BOA's
adaptation on the damaged robot: a GP with the map as its prior mean, as a pure ask/tell
(``mboa``), its run under a condition (``mboa_run``) and its files (``trial_file``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexagait.infra import lazy_names

if TYPE_CHECKING:
    from hexagait.methods.ite.genome import (
        BINS,
        DUTY_RANGE,
        SCALE_MAX,
        SCALE_MIN,
        Gait,
        MapEvaluation,
        decode,
        measured,
        score_gait,
    )
    from hexagait.methods.ite.hybrid import DEFAULT_ENTRY, ENTRIES, run_hybrid, walk_told
    from hexagait.methods.ite.map_file import MAP_CSV, BehaviourMap, read_map
    from hexagait.methods.ite.map_run import MapConfig, MapRun, run_map
    from hexagait.methods.ite.mboa import IteParams, IteState, TrialMetrics, ask, observe, tell
    from hexagait.methods.ite.mboa_run import Known, Outcome, run_ite
    from hexagait.methods.ite.priors import read_priors, run_priors, write_manifest
    from hexagait.methods.ite.rewalk import elite_sample, rewalk_elites
    from hexagait.methods.ite.trial_file import TRIAL_COLUMNS, write_ite

#: Each public name and the module that owns it; a name loads on first use (PEP 562).
_OWNERS = {
    "BINS": "hexagait.methods.ite.genome",
    "BehaviourMap": "hexagait.methods.ite.map_file",
    "DEFAULT_ENTRY": "hexagait.methods.ite.hybrid",
    "DUTY_RANGE": "hexagait.methods.ite.genome",
    "ENTRIES": "hexagait.methods.ite.hybrid",
    "Gait": "hexagait.methods.ite.genome",
    "IteParams": "hexagait.methods.ite.mboa",
    "IteState": "hexagait.methods.ite.mboa",
    "Known": "hexagait.methods.ite.mboa_run",
    "MAP_CSV": "hexagait.methods.ite.map_file",
    "MapConfig": "hexagait.methods.ite.map_run",
    "MapEvaluation": "hexagait.methods.ite.genome",
    "MapRun": "hexagait.methods.ite.map_run",
    "Outcome": "hexagait.methods.ite.mboa_run",
    "SCALE_MAX": "hexagait.methods.ite.genome",
    "SCALE_MIN": "hexagait.methods.ite.genome",
    "TRIAL_COLUMNS": "hexagait.methods.ite.trial_file",
    "TrialMetrics": "hexagait.methods.ite.mboa",
    "ask": "hexagait.methods.ite.mboa",
    "decode": "hexagait.methods.ite.genome",
    "elite_sample": "hexagait.methods.ite.rewalk",
    "measured": "hexagait.methods.ite.genome",
    "observe": "hexagait.methods.ite.mboa",
    "read_map": "hexagait.methods.ite.map_file",
    "read_priors": "hexagait.methods.ite.priors",
    "rewalk_elites": "hexagait.methods.ite.rewalk",
    "run_hybrid": "hexagait.methods.ite.hybrid",
    "run_ite": "hexagait.methods.ite.mboa_run",
    "run_map": "hexagait.methods.ite.map_run",
    "run_priors": "hexagait.methods.ite.priors",
    "score_gait": "hexagait.methods.ite.genome",
    "tell": "hexagait.methods.ite.mboa",
    "walk_told": "hexagait.methods.ite.hybrid",
    "write_ite": "hexagait.methods.ite.trial_file",
    "write_manifest": "hexagait.methods.ite.priors",
}

__all__ = [
    "BINS",
    "BehaviourMap",
    "DEFAULT_ENTRY",
    "DUTY_RANGE",
    "ENTRIES",
    "Gait",
    "IteParams",
    "IteState",
    "Known",
    "MAP_CSV",
    "MapConfig",
    "MapEvaluation",
    "MapRun",
    "Outcome",
    "SCALE_MAX",
    "SCALE_MIN",
    "TRIAL_COLUMNS",
    "TrialMetrics",
    "ask",
    "decode",
    "elite_sample",
    "measured",
    "observe",
    "read_map",
    "read_priors",
    "rewalk_elites",
    "run_hybrid",
    "run_ite",
    "run_map",
    "run_priors",
    "score_gait",
    "tell",
    "walk_told",
    "write_ite",
    "write_manifest",
]

__getattr__ = lazy_names(__name__, _OWNERS)
