"""Intention estimation: numpy only, never imports the simulator."""

from hair.estimation.actions import ActionClassifier
from hair.estimation.estimator import GoalEstimator
from hair.estimation.hmm import ForwardFilter, Transition, ViterbiDecoder
from hair.estimation.params import PRESETS, EstimatorParams, resolve_params

__all__ = [
    "PRESETS",
    "ActionClassifier",
    "EstimatorParams",
    "ForwardFilter",
    "GoalEstimator",
    "Transition",
    "ViterbiDecoder",
    "resolve_params",
]
