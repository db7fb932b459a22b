"""Intention estimation: numpy (numba for the compiled recursion of batches and long traces), never imports
the simulator."""

from hair.estimation.actions import ActionClassifier
from hair.estimation.estimator import GoalEstimator
from hair.estimation.hmm import ForwardFilter, Transition, ViterbiDecoder
from hair.estimation.params import EstimatorParams
from hair.estimation.presets import PRESETS, resolve_params
from hair.estimation.reader import HmdReader, Reading
from hair.estimation.two_hands import TwoHandEstimator

__all__ = [
    "PRESETS",
    "ActionClassifier",
    "EstimatorParams",
    "ForwardFilter",
    "GoalEstimator",
    "HmdReader",
    "Reading",
    "Transition",
    "TwoHandEstimator",
    "ViterbiDecoder",
    "resolve_params",
]
