"""The reach suite: synthetic HMD traces of single reaches over a grid of conditions, from a seed.

Generated without the simulator (the estimator never sees it): a worker at the origin faces +x, the hand
rests at the side and reaches one goal of a layout, moving and looking as the human model
(:mod:`hair.human.model`) says: by default as measured on real people (the hand comes to rest a few cm
off the goal point, the head points some 36 degrees off it and turns in a third of the reaches), or the
``ideal`` worker of the earlier figures (a minimum-jerk path that ends on the goal point, the head
turning to point at it ahead of the hand). Conditions vary the goal count (3-8), their spacing (8-40 cm), the layout (an arc
around the worker, or rows on a table top), the HMD rate (20-90 Hz), the hand noise (0-2 cm per
coordinate and sample), gaze or none, the reach duration (0.6-2.5 s), straight or curved paths, and a
mid-reach pause in some. Every reach starts at rest and stops at its goal.

The suite splits by condition, not by reach: the tuning half holds the (layout, rate) pairs
(arc, 30), (arc, 90), (table, 20), (table, 60); the held-out half the other four.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.human.model import MEASURED, HumanModel, resolve_human, sample
from hair.types import Goal, Observation

__all__ = ["SPLITS", "Condition", "Reach", "goal_layout", "make_reach", "make_suite", "make_suites", "parse_seeds"]

LAYOUTS = ("arc", "table")
RATES = (20, 30, 60, 90)
GOAL_COUNTS = (3, 4, 6, 8)
SPACINGS = (0.08, 0.15, 0.25, 0.40)
NOISES = (0.0, 0.005, 0.01, 0.02)
TUNE = {("arc", 30), ("arc", 90), ("table", 20), ("table", 60)}
SPLITS = ("tune", "held-out")
HEAD = np.array([0.05, 0.0, 1.55])
REST = np.array([0.2, -0.22, 0.95])
PRE_REST_S, POST_HOLD_S = 0.2, 0.3


@dataclass(frozen=True)
class Condition:
    """The conditions of one reach."""

    layout: str
    goals: int
    spacing: float
    rate: int
    noise: float
    gaze: bool
    duration: float
    curved: bool
    pause: bool
    human: str = "measured"

    @property
    def split(self) -> str:
        return "tune" if (self.layout, self.rate) in TUNE else "held-out"

    def groups(self) -> dict[str, str]:
        """The condition groups a report breaks results down by."""
        return {
            "source": f"suite ({self.human} human)",
            "layout": self.layout,
            "goals": str(self.goals),
            "spacing": f"{self.spacing * 100:.0f} cm",
            "rate": f"{self.rate} Hz",
            "noise": f"{self.noise * 100:g} cm",
            "gaze": "gaze" if self.gaze else "no gaze",
            "path": ("curved" if self.curved else "straight") + (" + pause" if self.pause else ""),
        }


class Reach(NamedTuple):
    """One reach: its conditions, goals, the true goal, the HMD samples, and which samples are scored:
    from ``start`` (the hand sets off there; the samples before are the worker at rest) to ``end``
    (exclusive; None: the last sample)."""

    condition: Condition
    goals: tuple[Goal, ...]
    truth: str
    observations: tuple[Observation, ...]
    start: int
    end: int | None = None


def goal_layout(layout: str, count: int, spacing: float) -> list[Goal]:
    """Goal points: an arc of radius 0.55 m around the worker, or rows of up to four on a table top,
    neighbours ``spacing`` apart (chord length), centred in front of the worker."""
    if layout == "arc":
        radius = 0.55
        step = 2 * math.asin(min(1.0, spacing / (2 * radius)))
        angles = (np.arange(count) - (count - 1) / 2) * step
        pts = [(radius * math.cos(a), radius * math.sin(a), 0.8) for a in angles[::-1]]
    elif layout == "table":
        per_row = min(count, 4)
        rows = math.ceil(count / per_row)
        pts = []
        for k in range(count):
            r, c = divmod(k, per_row)
            in_row = min(per_row, count - r * per_row)
            pts.append((0.45 + (r - (rows - 1) / 2) * spacing, ((in_row - 1) / 2 - c) * spacing, 0.8))
    else:
        raise InvalidInputError(f"layout must be one of {list(LAYOUTS)}, got {layout!r}")
    return [Goal(f"g{k}", p) for k, p in enumerate(pts)]


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 + s * (-15 + 6 * s))


def _profile(tau: np.ndarray, duration: float, pause: tuple[float, float] | None, blend: float) -> np.ndarray:
    """Progress along the path (0 to 1) at times ``tau`` after the hand sets off: minimum jerk (blended
    with constant speed by ``1 - blend``), in two legs from rest to rest with a hesitation between them
    when ``pause`` = (where, how long) is given."""
    def leg(x: np.ndarray) -> np.ndarray:
        return blend * _min_jerk(x) + (1.0 - blend) * np.clip(x, 0.0, 1.0)

    if pause is None:
        return np.clip(leg(tau / duration), 0.0, 1.0)
    at, length = pause
    first = at * duration
    second = (tau - first - length) / (duration - first)
    s = np.where(tau < first, at * leg(tau / first), np.where(tau < first + length, at, at + (1 - at) * leg(second)))
    return np.clip(s, 0.0, 1.0)


def _path(s: np.ndarray, target: np.ndarray, curved: bool, rng: np.random.Generator) -> np.ndarray:
    """The hand's points at progress ``s`` from REST to ``target``: a straight line, or a quadratic curve
    through a via point 5-15 cm to one side and up to 8 cm up."""
    if not curved:
        return REST + s[:, None] * (target - REST)
    side = rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.15)
    lateral = np.cross([0, 0, 1.0], target - REST)
    lateral /= np.linalg.norm(lateral)
    via = 0.5 * (REST + target) + side * lateral + [0, 0, rng.uniform(0.0, 0.08)]
    ctrl = 2 * via - 0.5 * (REST + target)
    return ((1 - s) ** 2)[:, None] * REST + (2 * (1 - s) * s)[:, None] * ctrl + (s ** 2)[:, None] * target


def _turn(t: np.ndarray, start: np.ndarray, end: np.ndarray, t0: float, duration: float) -> np.ndarray:
    """Unit directions turning from ``start`` to ``end`` over [t0, t0 + duration] (minimum jerk)."""
    w = _min_jerk((t - t0) / duration)[:, None]
    d = (1 - w) * start / np.linalg.norm(start) + w * end / np.linalg.norm(end)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def make_reach(condition: Condition, rng: np.random.Generator, human: HumanModel | str = MEASURED) -> Reach:
    """One reach under ``condition`` by the worker ``human`` (:mod:`hair.human.model`); all randomness
    from ``rng``. The ``ideal`` worker's reach is scored to the end of its hold at the goal, the
    ``measured`` worker's to the hand's arrival (where a labelled real reach ends)."""
    human = resolve_human(human)
    if not human.ideal:
        return _measured_reach(condition, rng, human)
    c = condition
    goals = goal_layout(c.layout, c.goals, c.spacing)
    target_k = int(rng.integers(c.goals))
    target = goals[target_k].position
    dt = 1.0 / c.rate
    pause_at, pause_len = (rng.uniform(0.35, 0.6), rng.uniform(0.2, 0.4)) if c.pause else (0.0, 0.0)
    total = PRE_REST_S + c.duration + pause_len + POST_HOLD_S
    t = np.arange(0.0, total + 1e-9, dt)
    s = _profile(t - PRE_REST_S, c.duration, (pause_at, pause_len) if c.pause else None, 1.0)
    path = _path(s, np.asarray(target), c.curved, rng)
    hand = path + rng.normal(0.0, c.noise, path.shape)
    start = int(np.searchsorted(t, PRE_REST_S - 1e-9))
    observations = []
    if c.gaze:
        lead = rng.uniform(0.2, 0.4)
        ahead = np.array([0.55, 0.0, 0.8]) - HEAD
        to_goal = target - HEAD
        w = _min_jerk((t - (PRE_REST_S - lead)) / 0.25)[:, None]
        forward = (1 - w) * ahead / np.linalg.norm(ahead) + w * to_goal / np.linalg.norm(to_goal)
        forward += rng.normal(0.0, 0.03, forward.shape)  # ~2 degrees of head-pose noise
        head = HEAD + rng.normal(0.0, 0.003, (t.size, 3))
        for k in range(t.size):
            observations.append(Observation(float(t[k]), hand[k], head[k], forward[k]))
    else:
        observations = [Observation(float(t[k]), hand[k]) for k in range(t.size)]
    return Reach(c, tuple(goals), goals[target_k].id, tuple(observations), start)


def _measured_reach(c: Condition, rng: np.random.Generator, human: HumanModel) -> Reach:
    """:func:`make_reach` for a measured human: the hand rests off the goal point, moves on a real speed
    profile (sometimes with a corrective second movement), is tracked late, with a bias and sometimes lost;
    the head points off the goal and turns only sometimes. The condition's layout, goals, spacing, rate,
    noise, gaze, path shape and pause hold as for the ideal worker; its duration is the measured one."""
    goals = goal_layout(c.layout, c.goals, c.spacing)
    target_k = int(rng.integers(c.goals))
    goal = np.asarray(goals[target_k].position, float)
    target = goal + human.rest_offset(rng)
    duration = sample(human.duration_s, rng, 0.35) if human.duration_s else c.duration
    pause = (rng.uniform(0.35, 0.6), rng.uniform(0.2, 0.4)) if c.pause else None
    blend = human.speed_blend(rng)
    corrective = rng.random() < human.submovement_share
    motion = duration + (pause[1] if pause else 0.0)
    arrive = motion + (0.4 * duration if corrective else 0.0)  # after the hand sets off [s]
    latency = human.hand_latency_s
    lead = min(sample(human.head_lead_s, rng, 0.0), arrive + 0.9) if human.head_lead_s else 0.0  # turns within the second before
    pre = max(PRE_REST_S, lead - arrive + 0.5)  # the trace holds the whole head turn
    total = pre + arrive + latency + POST_HOLD_S
    t = np.arange(0.0, total + 1e-9, 1.0 / c.rate)
    tau = t - pre - latency  # the tracker reports the hand ``latency`` late
    if corrective:  # the first movement ends short of the target and off to one side; a second one corrects it
        miss = rng.uniform(0.1, 0.3) * np.linalg.norm(target - REST)
        aside = np.cross([0, 0, 1.0], target - REST)
        short = target - miss * (target - REST) / np.linalg.norm(target - REST) \
            + rng.uniform(-0.5, 0.5) * miss * aside / np.linalg.norm(aside)
        path = _path(_profile(tau, duration, pause, blend), short, c.curved, rng)
        path = path + _min_jerk((tau - motion) / (arrive - motion))[:, None] * (target - short)
    else:
        path = _path(_profile(tau, duration, pause, blend), target, c.curved, rng)
    hand = path + rng.normal(0.0, human.hand_bias_m, 3) + rng.normal(0.0, c.noise, path.shape)
    seen = np.ones(t.size, dtype=bool)
    if rng.random() < human.loss_share:
        gap_at, gap_len = rng.uniform(0.1, 0.9) * arrive, rng.uniform(*human.loss_s)
        seen &= ~((tau >= gap_at) & (tau < gap_at + gap_len))
    start = int(np.searchsorted(t, pre + latency - 1e-9))
    end = int(np.searchsorted(t, pre + latency + arrive - 1e-9)) + 1
    head = forward = None
    if c.gaze:
        ahead = np.array([0.55, 0.0, 0.8]) - HEAD
        aim = human.head_aim(goal - HEAD, rng)
        if rng.random() < human.head_turned_share:
            forward = _turn(t, human.head_start(aim, goal - HEAD, ahead, rng), aim, pre + arrive - lead - 0.125, 0.25)
        else:
            forward = np.tile(aim, (t.size, 1))
        forward = forward + rng.normal(0.0, human.head_noise_rad, forward.shape)
        head = HEAD + rng.normal(0.0, 0.003, (t.size, 3))
    observations = tuple(
        Observation(float(t[k]), hand[k] if seen[k] else None,
                    None if head is None else head[k], None if forward is None else forward[k])
        for k in range(t.size))
    return Reach(c, tuple(goals), goals[target_k].id, observations, start, min(end, t.size))


def make_suite(n: int = 1200, seed: int = 0, split: str | None = None,
               human: HumanModel | str = MEASURED) -> list[Reach]:
    """``n`` reaches of the worker ``human`` over the condition grid (balanced over the factors, then
    randomised), optionally only one split. Deterministic for ``seed``."""
    human = resolve_human(human)
    if split is not None and split not in SPLITS:
        raise InvalidInputError(f"split must be one of {list(SPLITS)}, got {split!r}")
    rng = np.random.default_rng(seed)
    grid = list(itertools.product(LAYOUTS, GOAL_COUNTS, SPACINGS, RATES, NOISES, (True, False)))
    order = rng.permutation(len(grid))
    reaches = []
    for k in range(n):
        layout, goals, spacing, rate, noise, gaze = grid[order[k % len(grid)]]
        cond = Condition(layout, goals, spacing, rate, noise, gaze, round(float(rng.uniform(0.6, 2.5)), 3),
                         bool(rng.random() < 0.5), bool(rng.random() < 0.25), human.name)
        reach = make_reach(cond, rng, human)
        if split is None or cond.split == split:
            reaches.append(reach)
    return reaches


def make_suites(n: int = 1200, seeds: Sequence[int] = (0,), split: str | None = None,
                human: HumanModel | str = MEASURED) -> list[Reach]:
    """The reaches of several suites, one per seed, in seed order: more reaches of the same conditions
    (e.g. the held-out conditions four times over), so a difference of a few reaches between two
    estimators can be told from chance."""
    return [r for seed in seeds for r in make_suite(n, seed, split, human)]


def parse_seeds(text: str) -> list[int]:
    """Suite seeds from the command line: "0", "0,1,2,3" or a range "0-3"."""
    seeds: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            seeds += list(range(int(lo), int(hi) + 1)) if hi else [int(lo)]
    except ValueError:
        raise InvalidInputError(f"seeds must be integers like 0, 0,1,2 or 0-3, got {text!r}") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise InvalidInputError(f"seeds must be distinct and at least one, got {text!r}")
    return seeds
