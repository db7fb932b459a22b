"""Estimator parameters and the named presets.

``paper`` is the HAIR paper's estimator exactly (DESIGN.md): alpha = 0.3, beta = 0.05, gamma = 0.05,
delta = 0.1, circle validation, an update whenever the hand moved at all, Viterbi probabilities.
The paper leaves the window m of the rationality indicator φ open; we use m = 10 updates, 1/6 s at the
HMD's 60 Hz: long enough that a few noisy steps do not declare the worker irrational, short enough that
turning away from every goal does within a fraction of a second.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation.hmm import Transition

__all__ = ["EstimatorParams", "PRESETS", "Decoder", "resolve_params"]

Decoder = Literal["viterbi", "forward"]


@dataclass(frozen=True)
class EstimatorParams:
    """Every knob of :class:`~hair.estimation.GoalEstimator`, validated on construction.

    Attributes:
        alpha, beta, gamma, delta: Transition probabilities (see :class:`~hair.estimation.hmm.Transition`).
        m: Updates averaged for the rationality indicator φ (>= 1).
        validation: ``"circle"`` (the paper's 32 points) or ``"sphere"`` (exact extremes).
        min_step: A hand step of at most this length [m] brings no update (paper: 0).
        phi_threshold: φ above which the goal-emission branch is used (paper: 0.5).
        decoder: ``"viterbi"`` (the paper's δ_t / Σ δ_t) or ``"forward"`` (filtered posterior).
        lag: Updates kept for :meth:`~hair.estimation.GoalEstimator.path`.
    """

    alpha: float = 0.3
    beta: float = 0.05
    gamma: float = 0.05
    delta: float = 0.1
    m: int = 10
    validation: Literal["circle", "sphere"] = "circle"
    min_step: float = 0.0
    phi_threshold: float = 0.5
    decoder: Decoder = "viterbi"
    lag: int = 256

    def __post_init__(self) -> None:
        Transition(self.alpha, self.beta, self.gamma, self.delta)  # validates the four probabilities
        for name in ("m", "lag"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidInputError(f"{name} must be an integer >= 1, got {value!r}")
        if self.validation not in ("circle", "sphere"):
            raise InvalidInputError(
                f"validation must be 'circle' or 'sphere', got {self.validation!r}"
            )
        if self.decoder not in ("viterbi", "forward"):
            raise InvalidInputError(f"decoder must be 'viterbi' or 'forward', got {self.decoder!r}")
        if not isinstance(self.min_step, (int, float)) or not math.isfinite(self.min_step) or self.min_step < 0:
            raise InvalidInputError(f"min_step must be a finite length >= 0 [m], got {self.min_step!r}")
        if (
            not isinstance(self.phi_threshold, (int, float))
            or not math.isfinite(self.phi_threshold)
            or not 0.0 <= self.phi_threshold <= 1.0
        ):
            raise InvalidInputError(f"phi_threshold must lie in [0, 1], got {self.phi_threshold!r}")

    @property
    def transition(self) -> Transition:
        return Transition(self.alpha, self.beta, self.gamma, self.delta)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))


PRESETS: dict[str, EstimatorParams] = {
    "paper": EstimatorParams(),
}
"""Named parameter sets. ``paper`` reproduces the HAIR paper and must never change."""


def _coerce(name: str, raw: Any, like: Any) -> Any:
    """Turn a command-line string into the type of the preset's value for ``name``."""
    if not isinstance(raw, str):
        return raw
    try:
        if isinstance(like, bool):
            return raw.lower() in ("1", "true", "yes")
        if isinstance(like, int):
            return int(raw)
        if isinstance(like, float):
            return float(raw)
    except ValueError as exc:
        raise InvalidInputError(f"parameter {name} must be a {type(like).__name__}, got {raw!r}") from exc
    return raw


def resolve_params(preset: str = "paper", **overrides: Any) -> EstimatorParams:
    """The preset's parameters with ``overrides`` applied; strings are converted (for the CLI)."""
    if preset not in PRESETS:
        raise UnknownNameError(f"unknown preset {preset!r}; presets: {sorted(PRESETS)}")
    base = PRESETS[preset]
    valid = EstimatorParams.field_names()
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise UnknownNameError(f"unknown estimator parameter(s) {unknown}; parameters: {list(valid)}")
    typed = {k: _coerce(k, v, getattr(base, k)) for k, v in overrides.items()}
    return dataclasses.replace(base, **typed)
