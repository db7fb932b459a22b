"""hmmlearn's generic Viterbi as the reference decoder (tests and the estimator benchmark).

hmmlearn is a test dependency (``pip install -e '.[test]'``); it is imported when this module is.
"""

from __future__ import annotations

import numpy as np
from hmmlearn.base import BaseHMM

__all__ = ["LogEmissionHMM", "reference_model"]


class LogEmissionHMM(BaseHMM):
    """A generic HMM that decodes precomputed log-emissions: X is log B, one row per update."""

    def _compute_log_likelihood(self, X):
        return X

    def _get_n_fit_scalars_per_param(self):
        return {}

    def _init(self, X, lengths=None):
        pass

    def _check(self):
        pass


def reference_model(start: np.ndarray, transmat: np.ndarray) -> LogEmissionHMM:
    """An hmmlearn model with initial distribution ``start`` and transition matrix ``transmat``."""
    model = LogEmissionHMM(n_components=len(start))
    model.startprob_ = np.asarray(start, float)
    model.transmat_ = np.asarray(transmat, float)
    return model
