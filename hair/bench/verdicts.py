"""Is one estimator better than another on these reaches? Head-to-head verdicts with paired-bootstrap
intervals over the reaches (docs/quality.md): what ``hair bench quality`` prints and writes."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hair.bench.quality import best_threshold, label
from hair.errors import InvalidInputError, UnknownNameError

__all__ = ["IDEAL", "MEASURES", "MIN_REACHES", "Verdict", "head_to_head", "interval_verdict", "paired_bootstrap",
           "significant", "verdicts_against"]


MEASURES = (("final_accuracy", 1.0), ("median_lock_fraction", -1.0), ("wrong_commits", -1.0))
"""The three measures and their sense (+1: higher is better)."""
IDEAL = {"final_accuracy": 1.0, "median_lock_fraction": 0.0, "wrong_commits": 0.0}
"""Each measure's best possible value: two estimators tied there cannot be told apart by any estimator."""


def head_to_head(summary: Sequence[dict[str, Any]], name: str = "hair", digits: int = 3) -> dict[str, dict[str, str]]:
    """``name`` against every other estimator at its best threshold (overall rows): per opponent and
    measure, "better", "tie", "worse" (compared at ``digits`` decimals, as the table prints them), or
    "best" when both hold the measure's best possible value exactly (:data:`IDEAL`, e.g. no wrong commit
    for either): nothing can be better there."""
    overall = [r for r in summary if r["group"] == "all"]
    best = best_threshold(overall)
    if name not in best:
        raise UnknownNameError(f"no estimator {name!r} in the summary; estimators: {sorted(best)}")
    mine = best[name]
    out: dict[str, dict[str, str]] = {}
    for base, row in best.items():
        if base == name:
            continue
        verdicts = {}
        for key, sense in MEASURES:
            diff = sense * (round(mine[key], digits) - round(row[key], digits))
            if mine[key] == row[key] == IDEAL[key]:  # exactly, not as printed: 1 wrong in 2,413 is not none
                verdicts[key] = "best"
            else:
                verdicts[key] = "better" if diff > 0 else "tie" if diff == 0 else "worse"
        out[row["estimator"]] = verdicts
    return out


_PER_REACH = {"final_accuracy": ("final_correct", "mean"), "median_lock_fraction": ("lock_fraction", "median"),
              "wrong_commits": ("wrong_commit", "mean")}


def paired_bootstrap(rows: Sequence[dict[str, Any]], a: str, b: str, key: str, n_boot: int = 2000, seed: int = 0,
                     level: float = 0.95) -> tuple[float, float, float]:
    """How far estimator ``a`` is from ``b`` on the measure ``key`` (one of MEASURES), and how sure that is:
    the difference a - b on the reaches both ran, and its ``level`` interval over ``n_boot`` resamples of
    those reaches (the same resampled reaches for both, so the interval is that of the difference, not of
    two separate figures). ``a`` and ``b`` are labels as :func:`label` makes them (``peer@0.7``).

    An interval that holds 0 means the suite cannot tell the two apart on that measure: a difference of
    a reach or two, or a median that sits on the border between the reaches with gaze and those without.
    """
    if key not in _PER_REACH:
        raise UnknownNameError(f"unknown measure {key!r}; measures: {list(_PER_REACH)}")
    if isinstance(n_boot, bool) or not isinstance(n_boot, int) or n_boot < 1:
        raise InvalidInputError(f"n_boot must be an integer >= 1, got {n_boot!r}")
    if not 0.0 < level < 1.0:
        raise InvalidInputError(f"level must lie in (0, 1), got {level!r}")
    field, stat = _PER_REACH[key]
    values: dict[str, dict[int, float]] = {a: {}, b: {}}
    for row in rows:
        name = label(row)
        if name in values:
            values[name][row["reach"]] = float(row[field])
    for name, got in values.items():
        if not got:
            raise UnknownNameError(f"no estimator {name!r} in the rows; estimators: {sorted({label(r) for r in rows})}")
    reaches = sorted(set(values[a]) & set(values[b]))
    if not reaches:
        raise InvalidInputError(f"estimators {a!r} and {b!r} share no reach")
    xa = np.array([values[a][k] for k in reaches])
    xb = np.array([values[b][k] for k in reaches])
    reduce = np.median if stat == "median" else np.mean
    diff = float(reduce(xa) - reduce(xb))
    rng = np.random.default_rng(seed)
    boot = np.empty(n_boot)
    block = max(1, 500_000 // len(reaches))  # resamples at a time: a few MB, whatever the suite's size
    for first in range(0, n_boot, block):
        idx = rng.integers(0, len(reaches), (min(block, n_boot - first), len(reaches)))
        boot[first:first + len(idx)] = reduce(xa[idx], axis=1) - reduce(xb[idx], axis=1)
    lo, hi = np.quantile(boot, [(1 - level) / 2, (1 + level) / 2])
    return diff, float(lo), float(hi)


MIN_REACHES = 30
"""Fewer reaches than this and no difference counts as significant: a bootstrap of a handful of reaches
(three that all agree, say) gives an interval far narrower than the truth."""


def interval_verdict(lo: float, hi: float, sense: float, n: int) -> str:
    """"better" or "worse" when the interval [lo, hi] of a difference over ``n`` reaches lies on one side
    of 0 (``sense`` +1: higher is better, -1: lower is), else "within noise"; below MIN_REACHES an interval
    off 0 is "too few reaches to call" (a handful of reaches makes intervals too narrow to trust)."""
    lo, hi = sorted((sense * lo, sense * hi))
    side = "better" if lo > 0 else "worse" if hi < 0 else "within noise"
    return "too few reaches to call" if n < MIN_REACHES and side != "within noise" else side


def significant(rows: Sequence[dict[str, Any]], mine: str, other: str, key: str, sense: float) -> str:
    """:func:`interval_verdict` of :func:`paired_bootstrap`'s 95% interval of mine - other on ``key``."""
    _, lo, hi = paired_bootstrap(rows, mine, other, key)
    n = len({r["reach"] for r in rows if label(r) == mine} & {r["reach"] for r in rows if label(r) == other})
    return interval_verdict(lo, hi, sense, n)


@dataclass(frozen=True)
class Verdict:
    """``name`` against one other estimator at its best threshold: per measure the verdict
    (:func:`head_to_head`), the 95% paired-bootstrap interval of ``name`` - other on the same reaches,
    whether it is significant, and both values."""

    name: str
    against: str
    verdicts: dict[str, str]
    intervals: dict[str, tuple[float, float]]
    sure: dict[str, bool]
    mine: dict[str, Any]
    theirs: dict[str, Any]
    calls: dict[str, str] = field(default_factory=dict)  # per measure: interval_verdict's word

    def rows(self) -> list[dict[str, Any]]:
        """One row per measure, for the verdicts CSV."""
        return [{"estimator": self.name, "against": self.against, "measure": k, self.name: self.mine[k],
                 "other": self.theirs[k], "verdict": v, "interval_low": self.intervals[k][0],
                 "interval_high": self.intervals[k][1], "significant": self.sure[k]} for k, v in self.verdicts.items()]

    def summary(self) -> str:
        """One clause: better on all three, or where it is not better and how sure that is."""
        worse = [k for k, v in self.verdicts.items() if v not in ("better", "best")]
        at_best = [k for k, v in self.verdicts.items() if v == "best"]
        if worse:
            return "not better on " + ", ".join(
                f"{k} ({self.verdicts[k]}: {self.mine[k]:.3f} vs {self.theirs[k]:.3f}, difference 95% interval "
                f"[{self.intervals[k][0]:+.3f}, {self.intervals[k][1]:+.3f}]: "
                f"{'significant' if self.sure[k] else self.calls.get(k, 'within noise')})" for k in worse)
        if at_best:
            return ("better on " + ", ".join(k for k in self.verdicts if k not in at_best) + ", and as good as can be on "
                    + ", ".join(f"{k} ({self.mine[k]:.3f} each)" for k in at_best))
        return "better on all three"


def verdicts_against(rows: Sequence[dict[str, Any]], overall: Sequence[dict[str, Any]], n_reaches: int,
                     name: str = "hair") -> list[Verdict]:
    """``name``'s :class:`Verdict` against every other estimator at its best threshold, from the
    :func:`evaluate` rows and their :func:`summarise` summary."""
    best = best_threshold(overall)
    out = []
    for other, verdicts in head_to_head(overall, name).items():
        intervals = {k: paired_bootstrap(rows, name, other, k)[1:] for k in verdicts}
        calls = {k: interval_verdict(*intervals[k], dict(MEASURES)[k], n_reaches) for k in verdicts}
        sure = {k: calls[k] in ("better", "worse") for k in verdicts}
        out.append(Verdict(name, other, verdicts, intervals, sure, best[name], best[other.split("@")[0]], calls))
    return out
