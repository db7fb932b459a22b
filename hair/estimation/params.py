"""Estimator parameters: every knob of the estimator, validated (the named presets and preset files
are in :mod:`hair.estimation.presets`).

``paper`` is the HAIR paper's estimator exactly (docs/design.md): alpha = 0.3, beta = 0.05, gamma = 0.05,
delta = 0.1, circle validation, an update whenever the hand moved at all, Viterbi probabilities.
The paper leaves the window m of the rationality indicator φ open; we use m = 10 updates, 1/6 s at the
HMD's 60 Hz: long enough that a few noisy steps do not declare the worker irrational, short enough that
turning away from every goal does within a fraction of a second.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

from hair.errors import InvalidInputError
from hair.estimation.hmm import Transition

__all__ = ["Decoder", "EstimatorParams", "commit_fields", "flag_fields", "float_fields"]

Decoder = Literal["viterbi", "forward"]


_CHOICES = {"validation": ("circle", "sphere"), "emission": ("paper", "likelihood"), "phi_mode": ("max", "mean"),
            "decoder": ("viterbi", "forward")}
_OWN_CHECKS = ("alpha", "beta", "gamma", "delta", "min_step", "phi_threshold", "fixation_window", "fixation_speed",
               "fixation_lead")
"""Float parameters with a check of their own; every other float parameter is a finite number >= 0."""
_MAY_BE_INF = ("unknown_floor", "dwell_speed", "origin_cap")


def _number(value: object) -> bool:
    """A real number (int or float), not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


MAX_DWELL_DT_S = 0.1
"""Dwell, gaze and transition evidence accrue over at most this long a gap between samples [s] (so a hand
that reappears after a tracking loss does not bring the whole gap's evidence at once)."""
SPEED_BASELINE_S = 0.1
"""The hand's speed (``dwell_speed``) is measured over this long [s]: longer than one sample's jitter."""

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
        emission: ``"paper"`` (B from tanh(v)) or ``"likelihood"`` (log B_j = kappa (m_j - 1) +
            kappa_gaze (s_j - 1), unknown ``unknown_margin`` nats below the best goal).
        kappa, kappa_gaze, unknown_margin: Parameters of the ``likelihood`` emission.
        unknown_floor: With the ``likelihood`` emission, log B_? never drops below -unknown_floor, so an
            update that fits no goal well (e.g. the gaze points at none) leaves unknown likely (inf: off).
        kappa_near, near_m: At-goal evidence of the ``likelihood`` emission: the goal nearest the hand
            gains kappa_near nats while the hand is within near_m [m] of it (0: none).
        gaze_off_goals: A sample whose gaze lies farther than this [rad] from every goal (but within 90
            degrees of one) is read as one without gaze (0: off). A real head points 28-45 degrees
            (quartiles) off the goal as the hand arrives (docs/human_model.json), where the ideal
            simulated one points within 2: such a head cannot name one of goals 13 cm apart, and its
            evidence would veto the hand's.
        near_ratio: ... and no farther than near_ratio times the distance to the next nearest goal (1:
            any nearest goal; below 1, a hand resting between two goals names neither, so near_m can be as
            wide as real hands' rests, which end a median 5 cm from the goal point, without naming the
            neighbour of a goal 13 cm away).
        dwell: At-goal evidence while the hand rests [nats per second] (``likelihood`` only): a sample whose
            hand did not move beyond ``min_step`` but lies within ``near_m`` of a goal still updates, the
            nearest goal gaining dwell x (time since the previous hand sample, at most 0.1 s); 0: off
            (the paper never updates a still hand).
        dwell_speed: ... and only while the hand moves slower than this [m/s], measured over the last 0.1
            s (inf: at any speed). "Did not move beyond min_step since the last update" is true of a hand
            passing over a goal at 0.3-0.5 m/s on two samples of three at 20 Hz; real hands pass over other
            goals on their way (goals 13 cm apart), and come to rest on theirs.
        hand_tau: Time constant [s] of a first-order low-pass on the hand point before anything else (0:
            off, the paper): tracking noise averages out before the motion direction is taken.
        gaze_dt: The gaze evidence is per ``gaze_dt`` seconds instead of per sample (0: per sample, as the
            paper): kappa_gaze is scaled by the time since the previous sample over gaze_dt (at most
            0.1 s), so a head dwelling 0.1 s near a goal weighs the same at 20 Hz and at 90 Hz.
        gaze_cone: With the ``likelihood`` emission, unknown is at least as likely as a goal ``gaze_cone``
            [rad] off the gaze (0: off): a gaze resting between goals, or sweeping past one, names none,
            at any sample rate (the bound scales with kappa_gaze, unlike ``unknown_floor``).
        transition_dt: alpha, beta, gamma and delta are probabilities per ``transition_dt`` seconds
            instead of per update (0: per update, the paper): each update's transition spans the time since
            the previous one (at most 0.1 s), as in the chain's continuous-time equivalent, so a change of
            mind is as likely per second at 20 Hz as at 90 Hz.
        kappa_dir, dir_window, dir_min_m, dir_planar: Direction evidence of the ``likelihood`` emission
            (:mod:`hair.estimation.direction`; 0: off): each update adds kappa_dir (cos θ_j - 1) per goal, θ_j
            the angle between the hand's displacement over the last ``dir_window`` [s] and the direction from
            where it was then to goal j, once that displacement is ``dir_min_m`` [m] or longer; in the
            horizontal plane with ``dir_planar``. The paper's validation reads one step, which the
            tracker's noise scatters; a few tenths of a second of a reach point where it goes.
        kappa_origin, origin_speed, origin_min_m, origin_cap, origin_with_gaze: Evidence from where the
            reach started (:class:`hair.estimation.direction.Origin`; 0: off): the snapshot S_j =
            max(kappa_origin max(L - origin_min_m, 0) (cos θ_j - 1), -origin_cap) [nats], L the hand's
            displacement from where it last moved slower than ``origin_speed`` [m/s] (over ``dir_window``)
            and θ_j its angle to goal j seen from there; each motion update adds the change of S since the
            previous one, so a reach's evidence sums to its current snapshot and no displacement counts
            twice. Only on updates without gaze unless ``origin_with_gaze``. A reach from a rest heads for
            its goal from its first centimetres; the one-step validation cannot see that.
        beta_per_goal: beta is the total P(unknown -> any goal), split over the goals (any g is valid).
        first_transition: The first update also applies the transition (the chain starts in unknown, so
            in the paper's δ_1 = Π ⊙ B_1 the first update moves no mass and a goal can be named from the
            second update on; with it, from the first).
        gaze_updates: With the ``likelihood`` emission, a sample whose hand did not move (or is lost) but
            which has a gaze still updates, from the gaze alone (the paper never updates then).
        commit: None: the state is the MAP state (the paper). A probability: the state is the most
            probable goal once its probability reaches ``commit``, else the likelier of unknown and
            irrational.
        commit_no_gaze: The ``commit`` threshold for samples without gaze (None: ``commit``).
        commit_fixation: A lower ``commit`` threshold for samples whose gaze is at rest (None: off): the top
            goal is named once its probability reaches it while the gaze turns slower than
            ``fixation_speed`` [rad/s], measured over the last ``fixation_window`` [s]
            (:class:`~hair.estimation.fixation.GazeMotion`). A head that has come to rest on a goal names
            it sooner; one sweeping past a neighbour is moving, so the neighbour needs the full ``commit``.
        commit_heading: A lower ``commit`` threshold for the goal the gaze is heading for (None: off): the
            top goal is named once its probability reaches it while the gaze, extrapolated
            ``fixation_lead`` [s] ahead at its angular velocity over the last ``fixation_window``, points
            nearer that goal than any other. A head turn decelerates onto its target, so this names the
            target while the head is still arriving; a head sweeping past a neighbour is heading beyond it.
            Neither lower threshold has an effect without ``commit`` (the MAP state).
        phi_mode: ``"max"``: φ is the max over goals of the window means (the paper); ``"mean"``: their
            mean over goals (the authors' Unity code, with phi_threshold 0.2).
        transpose_T: Use T transposed, as the Unity code does (see :class:`Transition`).
        smooth: Report the most frequent of the last ``smooth`` states (the Unity code: 5); 0: off.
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
    emission: Literal["paper", "likelihood"] = "paper"
    kappa: float = 10.0
    kappa_gaze: float = 10.0
    unknown_margin: float = 1.0
    kappa_near: float = 0.0
    near_m: float = 0.05
    near_ratio: float = 1.0
    unknown_floor: float = math.inf
    dwell: float = 0.0
    dwell_speed: float = math.inf
    hand_tau: float = 0.0
    gaze_dt: float = 0.0
    gaze_cone: float = 0.0
    gaze_off_goals: float = 0.0
    transition_dt: float = 0.0
    kappa_dir: float = 0.0
    dir_window: float = 0.4
    dir_min_m: float = 0.05
    dir_planar: bool = False
    kappa_origin: float = 0.0
    origin_speed: float = 0.1
    origin_min_m: float = 0.0
    origin_cap: float = math.inf
    origin_with_gaze: bool = False
    beta_per_goal: bool = False
    first_transition: bool = False
    gaze_updates: bool = False
    commit: float | None = None
    commit_no_gaze: float | None = None
    commit_fixation: float | None = None
    fixation_window: float = 0.16
    fixation_speed: float = 0.6
    commit_heading: float | None = None
    fixation_lead: float = 0.05
    phi_mode: Literal["max", "mean"] = "max"
    transpose_T: bool = False
    smooth: int = 0

    def __post_init__(self) -> None:
        """Validate every field: the lists of which check applies are derived from the fields' types
        (:func:`float_fields`, :func:`commit_fields`), so a new parameter is checked where it is declared."""
        Transition(self.alpha, self.beta, self.gamma, self.delta, self.beta_per_goal)  # validates them
        self._check_choices()
        self._check_counts_and_flags()
        self._check_numbers()
        self._check_likelihood_only()
        self._check_commits()

    def _check_choices(self) -> None:
        for name, options in _CHOICES.items():
            value = getattr(self, name)
            if value not in options:
                raise InvalidInputError(f"{name} must be {' or '.join(repr(o) for o in options)}, got {value!r}")

    def _check_counts_and_flags(self) -> None:
        for name, low in (("m", 1), ("lag", 1), ("smooth", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InvalidInputError(f"{name} must be an integer >= {low}, got {value!r}")
        for name in (f.name for f in dataclasses.fields(self) if f.type == "bool"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(f"{name} must be True or False, got {getattr(self, name)!r}")

    def _check_numbers(self) -> None:
        for name in (f for f in float_fields() if f not in _OWN_CHECKS and f not in commit_fields()):
            value = getattr(self, name)
            if not _number(value) or math.isnan(value) or value < 0 or (math.isinf(value) and name not in _MAY_BE_INF):
                raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
        if not _number(self.min_step) or not math.isfinite(self.min_step) or self.min_step < 0:
            raise InvalidInputError(f"min_step must be a finite length >= 0 [m], got {self.min_step!r}")
        if not _number(self.phi_threshold) or not math.isfinite(self.phi_threshold) or not 0.0 <= self.phi_threshold <= 1.0:
            raise InvalidInputError(f"phi_threshold must lie in [0, 1], got {self.phi_threshold!r}")
        for name, low in (("fixation_window", "> 0"), ("fixation_speed", "> 0"), ("fixation_lead", ">= 0")):
            value = getattr(self, name)
            if not _number(value) or not math.isfinite(value) or value < 0 or (value == 0 and low == "> 0"):
                unit = "rad/s" if name == "fixation_speed" else "s"
                raise InvalidInputError(f"{name} must be a finite number {low} [{unit}], got {value!r}")

    def _check_likelihood_only(self) -> None:
        if self.emission == "likelihood":
            return
        if self.gaze_updates:
            raise InvalidInputError("gaze_updates needs emission='likelihood' (the paper's emission has no gaze-only form)")
        for name in ("gaze_dt", "gaze_cone", "dwell"):
            if getattr(self, name) > 0:
                raise InvalidInputError(f"{name} needs emission='likelihood', got {name}={getattr(self, name)!r} "
                                        f"with emission={self.emission!r}")

    def _check_commits(self) -> None:
        for name in commit_fields():
            value = getattr(self, name)
            if value is not None and (not _number(value) or not 0.0 < value <= 1.0):
                raise InvalidInputError(f"{name} must be None or a probability in (0, 1], got {value!r}")

    @property
    def transition(self) -> Transition:
        return Transition(self.alpha, self.beta, self.gamma, self.delta, self.beta_per_goal, self.transpose_T,
                          self.first_transition)

    @property
    def fixation_gate(self) -> bool:
        """Whether ``commit_fixation`` or ``commit_heading`` applies: each lowers a commitment threshold,
        so it needs ``commit``."""
        return self.commit is not None and (self.commit_fixation is not None or self.commit_heading is not None)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))


def float_fields() -> tuple[str, ...]:
    """The float parameters of :class:`EstimatorParams`, in declaration order (the compiled kernel reads
    them in this order, :mod:`hair.estimation.compiled`)."""
    return tuple(f.name for f in dataclasses.fields(EstimatorParams) if f.type in ("float", "float | None"))


def commit_fields() -> tuple[str, ...]:
    """The commitment thresholds: the parameters that are None (off) or a probability."""
    return tuple(f.name for f in dataclasses.fields(EstimatorParams) if f.type == "float | None")


def flag_fields() -> tuple[str, ...]:
    """The integer and True/False parameters of :class:`EstimatorParams`, in declaration order."""
    return tuple(f.name for f in dataclasses.fields(EstimatorParams) if f.type in ("int", "bool"))
