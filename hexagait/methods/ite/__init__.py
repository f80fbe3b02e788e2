"""Intelligent Trial and Error (Cully et al. 2015): the genome and descriptor (``genome``), the
behaviour map's run (MAP-Elites, pyribs: ``map_run``) and files (``map_file``), and M-BOA's
adaptation on the damaged robot: a GP with the map as its prior mean, as a pure ask/tell
(``mboa``), its run under a condition (``mboa_run``) and its files (``trial_file``)."""

from hexagait.methods.ite.genome import Gait, MapEvaluation, decode, score_gait
from hexagait.methods.ite.map_file import MAP_CSV, BehaviourMap, read_map
from hexagait.methods.ite.map_run import MapConfig, MapRun, run_map
from hexagait.methods.ite.mboa import IteParams, IteState, TrialMetrics, ask, observe, tell
from hexagait.methods.ite.mboa_run import Known, Outcome, run_ite
from hexagait.methods.ite.trial_file import TRIAL_COLUMNS, write_ite

__all__ = [
    "MAP_CSV",
    "TRIAL_COLUMNS",
    "IteState",
    "Known",
    "Outcome",
    "TrialMetrics",
    "ask",
    "observe",
    "tell",
    "write_ite",
    "BehaviourMap",
    "Gait",
    "IteParams",
    "MapConfig",
    "MapEvaluation",
    "MapRun",
    "decode",
    "read_map",
    "run_ite",
    "run_map",
    "score_gait",
]
