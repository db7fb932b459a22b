"""Estimators side by side on the reach suite: final accuracy, median lock fraction, wrong commits
(docs/design.md, "Measuring an estimator"), overall and per condition group.

Each reach is scored from its onset (:mod:`hair.bench.onset`: once the hand has left the goal it set off
from, or began to move) to its end; the rows keep the lock fraction and wrong commit from the labelled
start as well (``*_labelled``), so what the fair reach moves stays visible.

HMM presets commit through their own states (a goal, or unknown / irrational); a peer commits to its top
goal once its posterior passes a threshold, and is reported at each threshold.
"""

from __future__ import annotations

import csv
import statistics
import sys
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hair.bench.onset import onset_index
from hair.bench.reaches import Reach
from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation import GoalEstimator, TwoHandEstimator
from hair.estimation.baselines import PEERS, commit
from hair.estimation.batch import run_batch
from hair.estimation.metrics import lock_fraction, wrong_commit
from hair.estimation.presets import PRESET_SUFFIXES
from hair.estimation.two_hands import HandSelector, left_view
from hair.formats.outputs import atomic_open
from hair.parallel import can_fork, fork_map
from hair.progress import Progress
from hair.types import IRRATIONAL, UNKNOWN

__all__ = [
    "ESTIMATORS",
    "THRESHOLDS",
    "WRONG_WEIGHT",
    "Entry",
    "best_threshold",
    "evaluate",
    "label",
    "resolve",
    "score",
    "summarise",
    "variant",
    "write_csv",
]

THRESHOLDS = (0.5, 0.7, 0.9)
WRONG_WEIGHT = 10.0
"""How many lock-fraction points one wrong commit costs in the tuning score (a wrong commit moves the
robot; a late one only waits)."""


def score(row: dict[str, Any], wrong_weight: float = WRONG_WEIGHT) -> float:
    """The tuning score of a summary row: final accuracy - median lock fraction - w x wrong commits."""
    return row["final_accuracy"] - row["median_lock_fraction"] - wrong_weight * row["wrong_commits"]



@dataclass(frozen=True)
class Entry:
    """An estimator of the comparison: an HMM preset (with parameter overrides) or a peer."""

    name: str
    preset: str | None = None  # an HMM preset, or None for a peer
    params: dict[str, Any] = field(default_factory=dict)
    peer: str | None = None

    def trace(self, goals: Sequence, observations: Sequence, thresholds: Sequence[float] = THRESHOLDS
              ) -> tuple[np.ndarray, list[str], dict[float | None, list[str]]]:
        """One run over a trace: per sample the probability of each state (n, k), the states' names (the
        goals, unknown and irrational for an HMM; the goals for a peer, whose "unknown" is its posterior
        under a threshold), and the states reported at every sample ({None: states} for an HMM,
        {threshold: states} for a peer)."""
        ids = [g.id for g in goals]
        if self.preset is not None:
            estimates = self._estimates(goals, observations)
            probs = np.array([e.probs for e in estimates])
            return probs, [*ids, UNKNOWN, IRRATIONAL], {None: [e.state for e in estimates]}
        peer = PEERS[self.peer](**self.params)
        post = peer.posteriors(goals, observations)
        if TwoHandEstimator.wanted(observations):  # the peer follows the same active hand as the HMM
            left = peer.posteriors(goals, [left_view(o) for o in observations])
            post = np.where(HandSelector().run(observations)[:, None] == 1, left, post)
        return post, ids, {thr: commit(post, ids, thr) for thr in thresholds}

    def timeline(self, goals: Sequence, observations: Sequence, thresholds: Sequence[float] = THRESHOLDS
                 ) -> dict[float | None, list[str]]:
        """States at every sample of a trace: {None: states} for an HMM, {threshold: states} for a peer."""
        return self.trace(goals, observations, thresholds)[2]

    def _estimates(self, goals: Sequence, observations: Sequence) -> list:
        """An HMM preset's estimates over a trace; one that tracks both hands is read by both, reported
        for the active one."""
        kind = TwoHandEstimator if TwoHandEstimator.wanted(observations) else GoalEstimator
        return kind(goals, preset=self.preset, **self.params).run(observations)

    def probabilities(self, goals: Sequence, observations: Sequence) -> tuple[np.ndarray, list[str]]:
        """Per sample, the probability of each state (n, k) and the states' names (see :meth:`trace`)."""
        probs, names, _ = self.trace(goals, observations, ())
        return probs, names

    def states(self, reach: Reach, thresholds: Sequence[float] = THRESHOLDS) -> dict[float | None, list[str]]:
        """Scored states of one reach (its samples from its onset to ``end``)."""
        a = onset_index(reach)
        return {k: v[a:reach.end] for k, v in self.timeline(reach.goals, reach.observations, thresholds).items()}


ESTIMATORS: dict[str, Entry] = {
    "paper": Entry("paper", preset="paper"),
    "paper_sphere": Entry("paper_sphere", preset="paper", params={"validation": "sphere"}),
    "unity": Entry("unity", preset="unity"),
    "hair": Entry("hair", preset="hair"),
    # Peers with their parameters tuned on the same pooled tuning data as ``hair`` (the measured and the
    # ideal suite's tuning halves, the real tuning recordings whole and as trials), by the same score at
    # their best threshold per source (tools/tune_pooled.py --peer NAME --passes 2 --wrong-weight 1.5,
    # from the parameters tuned on the ideal suite before).
    "cost_inference": Entry("cost_inference", peer="cost_inference", params={"beta": 20.6145, "hand_tau": 0.068}),
    "angle_filter": Entry("angle_filter", peer="angle_filter",
                          params={"kappa": 0.406, "switch": 0.0048, "min_speed": 0.157, "hand_tau": 0.145}),
    "angle_filter_gaze": Entry("angle_filter_gaze", peer="angle_filter_gaze",
                               params={"kappa": 0.2744, "switch": 0.0197, "min_speed": 0.016, "kappa_gaze": 544.7683,
                                       "hand_tau": 0.22}),
    "nearest_goal": Entry("nearest_goal", peer="nearest_goal", params={"tau": 0.0367}),
    "gaze_only": Entry("gaze_only", peer="gaze_only", params={"kappa": 76.3063}),
}
"""The estimators compared by default (peers with their tuned parameters, see tools/tune_pooled.py)."""


def _assignments(name: str, text: str) -> dict[str, str]:
    """A variant's ``K=V,K=V`` changes."""
    changes: dict[str, str] = {}
    for item in filter(None, (a.strip() for a in text.split(","))):
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise InvalidInputError(f"variant {name!r}: parameters must look like K=V, got {item!r}")
        changes[key.strip()] = value.strip()
    return changes


def preset_entry(name: str, path: str, changes: dict[str, str] | None = None) -> Entry:
    """An HMM preset file as an estimator of the comparison, under ``name`` (its parameters checked now:
    a file that does not load, or an unknown parameter, is one clear error before any work)."""
    from hair.estimation.presets import resolve_params

    if name in ESTIMATORS:
        raise InvalidInputError(f"estimator name {name!r} is taken; choose another (estimators: {list(ESTIMATORS)})")
    changes = changes or {}
    typed = resolve_params(path, **changes)
    return Entry(name, preset=path, params={k: getattr(typed, k) for k in changes})


def variant(spec: str) -> Entry:
    """An estimator of the comparison from the command line: ``NAME=BASE[:K=V,K=V...]``, the entry
    ``BASE`` of :data:`ESTIMATORS` (an HMM preset or a peer) with these parameters changed, under its own
    name, e.g. ``fast=hair:commit=0.7,kappa_gaze=300`` or ``sharp=gaze_only:kappa=600``; so a change is
    measured, with its significance, against ``hair`` and the rest on the same reaches."""
    name, sep, rest = spec.partition("=")
    base, _, assignments = rest.partition(":")
    name, base = name.strip(), base.strip()
    if not sep or not name or not base:
        raise InvalidInputError(f"a variant must look like NAME=BASE[:K=V,...], got {spec!r}")
    if name in ESTIMATORS or "@" in name:
        raise InvalidInputError(f"variant name {name!r} is taken or has an @; choose another (estimators: {list(ESTIMATORS)})")
    if base.endswith(PRESET_SUFFIXES):  # a preset file (hair tune's, hair calibrate's) as an HMM preset
        return preset_entry(name, base, _assignments(name, assignments))
    if base not in ESTIMATORS:
        raise UnknownNameError(f"unknown estimator {base!r} in variant {spec!r}; estimators: {list(ESTIMATORS)} "
                               f"or a preset file ({', '.join(PRESET_SUFFIXES)})")
    changes = _assignments(name, assignments)
    entry = ESTIMATORS[base]
    if entry.preset is not None:
        from hair.estimation.presets import resolve_params

        typed = resolve_params(entry.preset, **entry.params, **changes)  # validates names, types and values
        params = {**entry.params, **{k: getattr(typed, k) for k in changes}}
        return Entry(name, preset=entry.preset, params=params)
    params = dict(entry.params)
    for key, value in changes.items():
        try:
            params[key] = float(value)
        except ValueError:
            raise InvalidInputError(f"variant {name!r}: {key} must be a number, got {value!r}") from None
    try:
        PEERS[entry.peer](**params)  # validates them
    except TypeError as exc:
        raise UnknownNameError(f"variant {name!r}: {entry.peer} has no parameter among {sorted(changes)} ({exc})") from None
    return Entry(name, peer=entry.peer, params=params)


def resolve(names: Sequence[str] | None) -> list[Entry]:
    if not names:
        return list(ESTIMATORS.values())
    unknown = [n for n in names if n not in ESTIMATORS]
    if unknown:
        raise UnknownNameError(f"unknown estimator(s) {unknown}; estimators: {list(ESTIMATORS)}")
    return [ESTIMATORS[n] for n in names]


def evaluate(reaches: Sequence[Reach], entries: Sequence[Entry], progress: bool = False,
             thresholds: Sequence[float] = THRESHOLDS, jobs: int = 1) -> list[dict[str, Any]]:
    """One row per (estimator, threshold, reach): the reach's truth and scored time span, final_correct,
    lock_fraction, wrong_commit, and its condition groups. ``jobs`` > 1 spreads the reaches over that
    many forked worker processes (same rows, same order)."""
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"jobs must be an integer >= 1, got {jobs!r}")
    entries = runnable(entries, {len(r.goals) for r in reaches})
    n = len(reaches)
    bar = Progress(n, "reaches", show=progress)
    # Workers are forked (they inherit the reaches instead of unpickling them); where forking is not
    # available or not safe (macOS system libraries), the reaches are evaluated here.
    if jobs == 1 or n < 2 or not can_fork():
        rows: list[dict[str, Any]] = []
        cache: dict[int, tuple[Sequence, dict]] = {}
        chunk = 300 if BATCH else 20  # a batch reads its samples in one pass: it pays off with many reaches
        for a in range(0, n, chunk):
            rows += _evaluate_range(reaches, entries, thresholds, a, min(n, a + chunk), cache)
            bar.update(min(n, a + chunk))
        return rows
    global _SHARED
    _SHARED = (reaches, entries, thresholds)  # inherited by the forked workers, not pickled
    step = max(1, min(300 if BATCH else 20, -(-n // (2 * jobs)) if BATCH else n // (4 * jobs)))
    spans = [(a, min(n, a + step)) for a in range(0, n, step)]
    rows = []
    try:
        for a, b, chunk in fork_map(_evaluate_shared, spans, jobs):
            rows += chunk
            bar.update(b)
    finally:
        _SHARED = None
    return rows


_SHARED: tuple | None = None


def runnable(entries: Sequence[Entry], goal_counts: set[int]) -> list[Entry]:
    """The entries that can take every goal count of the reaches; each one that cannot (an HMM preset
    whose beta and gamma leave T non-stochastic for that many goals, as the paper's do past 19) is left
    out with a one-line reason on stderr, instead of failing the whole comparison."""
    from hair.estimation.presets import resolve_params

    out = []
    for entry in entries:
        if entry.preset is not None:
            try:
                transition = resolve_params(entry.preset, **entry.params).transition
                for g in sorted(goal_counts):
                    transition.check(g)
            except InvalidInputError as exc:
                print(f"skipping {entry.name}: {exc}", file=sys.stderr)
                continue
        out.append(entry)
    if not out:
        raise InvalidInputError(f"no estimator can take these reaches' goal counts {sorted(goal_counts)}")
    return out


def _evaluate_shared(span: tuple[int, int]) -> tuple[int, int, list[dict[str, Any]]]:
    reaches, entries, thresholds = _SHARED
    return span[0], span[1], _evaluate_range(reaches, entries, thresholds, *span)


def _evaluate_range(reaches: Sequence[Reach], entries: Sequence[Entry], thresholds: Sequence[float],
                    first: int, stop: int, cache: dict[int, tuple[Sequence, dict]] | None = None) -> list[dict[str, Any]]:
    """:func:`evaluate`'s rows for reaches[first:stop] (reach indices stay those of the whole list).
    ``cache``: per entry, the trace it last ran on and its timeline, kept across calls."""
    rows = []
    last = {} if cache is None else cache
    batched = _batch_timelines(reaches[first:stop], entries) if BATCH else {}
    for k in range(first, stop):
        reach = reaches[k]
        groups = reach.condition.groups()
        for i, entry in enumerate(entries):
            # Reaches of one recorded session share their trace: each estimator runs over it once.
            if i not in last or last[i][0] is not reach.observations:
                timeline = batched.get((i, id(reach.observations)))
                if timeline is None:
                    timeline = entry.timeline(reach.goals, reach.observations, thresholds)
                last[i] = (reach.observations, timeline)
            onset = onset_index(reach)
            scored = reach.observations[onset:reach.end]
            for thr, timeline in last[i][1].items():
                states = timeline[onset:reach.end]
                labelled = timeline[reach.start:reach.end]  # the reach as labelled, from before the onset
                rows.append({
                    "estimator": entry.name, "threshold": thr, "reach": k, "truth": reach.truth,
                    "t_start": scored[0].t if scored else None, "t_end": scored[-1].t if scored else None,
                    "final": states[-1] if states else None,
                    "final_correct": bool(states and states[-1] == reach.truth),
                    "lock_fraction": lock_fraction(states, reach.truth),
                    "wrong_commit": wrong_commit(states, reach.truth),
                    "lock_fraction_labelled": lock_fraction(labelled, reach.truth),
                    "wrong_commit_labelled": wrong_commit(labelled, reach.truth),
                    **groups,
                })
    return rows


BATCH = True
"""Run the HMM presets over many reaches at once (:func:`hair.estimation.batch.run_batch`, equal to the
per-sample path; several times faster for ``hair``). False: each reach on its own, as before."""


def _batch_timelines(reaches: Sequence[Reach], entries: Sequence[Entry]) -> dict[tuple[int, int], dict]:
    """{(entry index, id of a trace): timeline} for every HMM entry over the distinct one-hand traces of
    ``reaches``, computed in one batch per entry (two-hand traces are left to the entry)."""
    traces: dict[int, Reach] = {}
    for reach in reaches:
        if id(reach.observations) not in traces and not TwoHandEstimator.wanted(reach.observations):
            traces[id(reach.observations)] = reach
    out: dict[tuple[int, int], dict] = {}
    if not traces:
        return out
    for i, entry in enumerate(entries):
        if entry.preset is None:
            continue
        results = run_batch([(r.goals, r.observations) for r in traces.values()], entry.preset, **entry.params)
        for key, result in zip(traces, results):
            out[(i, key)] = {None: result.state_names}
    return out


def label(row: dict[str, Any]) -> str:
    """An evaluate() row's estimator label: its name, with @threshold for a peer."""
    return row["estimator"] if row["threshold"] is None else f"{row['estimator']}@{row['threshold']:g}"


def summarise(rows: Sequence[dict[str, Any]], by: str | None = None) -> list[dict[str, Any]]:
    """Metrics per estimator (and per value of the condition group ``by``, over the rows that have it)."""
    buckets: dict[tuple, list] = defaultdict(list)
    for row in rows:
        if by is None or by in row:  # reaches of another source may lack the group
            buckets[(label(row), row[by] if by else "all")].append(row)
    out = []
    for (name, group), items in buckets.items():
        out.append({
            "estimator": name, "group": group, "reaches": len(items),
            "final_accuracy": sum(r["final_correct"] for r in items) / len(items),
            "median_lock_fraction": statistics.median(r["lock_fraction"] for r in items),
            # The mean as well: with half the reaches locking at once (gaze) and half late, the median
            # sits on the border between the two and hides how late the late half is.
            "mean_lock_fraction": statistics.fmean(r["lock_fraction"] for r in items),
            "wrong_commits": sum(r["wrong_commit"] for r in items) / len(items),
            # From the labelled start instead of the onset (hair.bench.onset): what moved by the fair reach.
            "wrong_commits_labelled": sum(r.get("wrong_commit_labelled", r["wrong_commit"]) for r in items) / len(items),
        })
    return out


def best_threshold(summary: Sequence[dict[str, Any]], key: Callable[[dict], float] = score) -> dict[str, dict]:
    """Per estimator (thresholds folded), its best row by ``key`` (default: the tuning score)."""
    best: dict[str, dict] = {}
    for row in summary:
        base = row["estimator"].split("@")[0]
        if base not in best or key(row) > key(best[base]):
            best[base] = row
    return best


def write_csv(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Rows as CSV; the columns are every row's keys in first-seen order (reaches of several sources have
    different condition groups; a row lacking one leaves its cell empty)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
        writer.writeheader()
        writer.writerows(rows)
    return path
