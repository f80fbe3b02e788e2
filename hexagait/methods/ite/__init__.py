"""Intelligent Trial and Error (Cully et al. 2015): the behaviour map (MAP-Elites, pyribs) and
M-BOA's adaptation on the damaged robot (a GP with the map as its prior mean)."""

from hexagait.methods.ite.map import BehaviourMap, MapConfig, read_map, run_map
from hexagait.methods.ite.mboa import IteParams, run_ite

__all__ = ["BehaviourMap", "IteParams", "MapConfig", "read_map", "run_ite", "run_map"]
