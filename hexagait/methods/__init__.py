"""The methods that find a gait for the damaged robot.

``adapt`` (the coordination-rule method, thesis ch. 4), ``miguel`` (the sensory-feedback
competitor, Miguel-Blanco & Manoonpong 2020), ``evolution`` (the upper bound, thesis 5.4),
``ite`` (Intelligent Trial and Error, Cully et al. 2015; needs the ``ite`` extra) and
``scoring`` (a fixed rhythm walked and scored).
"""

from hexagait.methods.adapt import AdaptParams, run_adapt
from hexagait.methods.miguel import MiguelParams, run_miguel
from hexagait.methods.scoring import score_rhythm

__all__ = ["AdaptParams", "MiguelParams", "run_adapt", "run_miguel", "score_rhythm"]
