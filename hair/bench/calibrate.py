"""Calibration: an estimator's parameters fitted to the reaches of the people and the cell it will serve, and
the score they reach on reaches held out of their own fitting (k-fold), beside the default preset's.

:func:`calibrate` tunes with Optuna (TPE, seeded; the base preset is the first trial, so a fold never ends
below it on its own tuning reaches) on the quality score of ``hair tune`` (final accuracy - lock fraction
- ``wrong_weight`` x wrong commits beyond ``wrong_allowed``), once per fold on the other folds' reaches
and scored on the fold's own, then once on every reach for the preset it returns. The held-out figures
are pooled over the folds, one row per reach, so the paired bootstrap of :mod:`hair.bench.verdicts`
gives their intervals against the default on the very same reaches.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hair.bench.quality import WRONG_WEIGHT, Entry, evaluate, score, summarise
from hair.bench.reaches import Reach
from hair.bench.tune import _SPREAD, DEFAULT_PARAMS, Range, default_ranges, require_optuna
from hair.bench.verdicts import MEASURES, paired_bootstrap
from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation.params import EstimatorParams
from hair.estimation.presets import resolve_params

__all__ = [
    "MIN_REACHES",
    "PEER_THRESHOLD",
    "CalibrationResult",
    "CalibrationSpec",
    "calibrate",
    "calibrated_rows",
    "fit",
    "fitted",
    "folds",
    "scored",
    "space",
]

MIN_REACHES = 10
"""Fewer labelled reaches than this cannot be calibrated and scored held out (each fold needs reaches to
tune on and reaches to score): the command says how many it found and how many it needs."""


@dataclasses.dataclass(frozen=True)
class CalibrationSpec:
    """What to calibrate and how.

    Attributes:
        base: The preset (a name or a preset file) whose parameters are fitted; the default it is held against.
        params: The parameters fitted (default: ``hair tune``'s).
        folds: k of the k-fold [2, 10].
        trials: Optuna trials per fitting (k + 1 fittings in all).
        wrong_weight, wrong_allowed: The score's weight of wrong commits, and the share forgiven.
        seed: The fold split's and the sampler's seed.
    """

    base: str = "hair"
    params: tuple[str, ...] = DEFAULT_PARAMS
    folds: int = 3
    trials: int = 60
    wrong_weight: float = WRONG_WEIGHT
    wrong_allowed: float = 0.03
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.folds, bool) or not isinstance(self.folds, int) or not 2 <= self.folds <= 10:
            raise InvalidInputError(f"folds must be an integer in [2, 10], got {self.folds!r}")
        if isinstance(self.trials, bool) or not isinstance(self.trials, int) or self.trials < 1:
            raise InvalidInputError(f"trials must be an integer >= 1, got {self.trials!r}")
        if not 0.0 <= self.wrong_allowed <= 1.0:
            raise InvalidInputError(f"wrong_allowed must be a share in [0, 1], got {self.wrong_allowed!r}")
        if not self.params:
            raise InvalidInputError("params: name at least one parameter to calibrate")
        resolve_params(self.base)  # a valid base, or the error naming it
        unknown = sorted(set(self.params) - set(EstimatorParams.field_names()))
        if unknown:
            raise UnknownNameError(f"unknown estimator parameter(s) {unknown}; parameters: "
                                   f"{sorted(EstimatorParams.field_names())}")

    def objective(self, row: dict[str, Any]) -> float:
        """The score of one summary row, wrong commits up to ``wrong_allowed`` free."""
        return score({**row, "wrong_commits": max(0.0, row["wrong_commits"] - self.wrong_allowed)}, self.wrong_weight)


@dataclasses.dataclass(frozen=True)
class CalibrationResult:
    """The fitted parameters (on every reach), and the held-out comparison.

    Attributes:
        params: The fitted parameters (the changes to ``base``).
        held_out: Per estimator (``default``, ``calibrated``): final accuracy, median lock fraction,
            wrong commits over the held-out reaches of all folds.
        intervals: Per measure, calibrated - default and its 95% paired-bootstrap interval.
        fold_params: Each fold's fitted parameters.
        reaches: How many labelled reaches there were.
    """

    params: dict[str, Any]
    held_out: dict[str, dict[str, float]]
    intervals: dict[str, tuple[float, float, float]]
    fold_params: list[dict[str, Any]]
    reaches: int


def folds(n: int, k: int, seed: int = 0) -> list[np.ndarray]:
    """The reach indices of each of ``k`` folds: a seeded shuffle of ``range(n)`` cut in ``k`` near-equal
    parts (each index in exactly one)."""
    order = np.random.default_rng(seed).permutation(n)
    return [np.sort(part) for part in np.array_split(order, k)]


PAPER_PARAMS = ("alpha", "beta", "gamma", "delta", "phi_threshold", "m")
"""What calibration fits of a preset with the paper's emission (``paper``, ``unity``): its HMM's own
parameters (``hair tune``'s set is of the likelihood emission's terms, which the paper's does not read)."""
PEER_THRESHOLD = Range("threshold", 0.3, 0.95, log=False)
"""A peer's commitment threshold, fitted with its own parameters (an HMM preset commits by ``commit``)."""


def space(entry: Entry, spec: CalibrationSpec) -> list[Range]:
    """What calibration fits of ``entry``: an HMM preset's ``spec.params`` (base / 3 to base x 3), or a
    peer's own numeric parameters (the same spread) and its threshold."""
    if entry.preset is not None:
        base = resolve_params(entry.preset, **entry.params)
        names = spec.params if base.emission == "likelihood" else PAPER_PARAMS
        usable = [n for n in names if isinstance(v := getattr(base, n), (int, float)) and not isinstance(v, bool)
                  and 0 < v < float("inf")]  # a term the preset leaves off (0, None) stays off
        return default_ranges(base, usable)
    ranges = [Range(k, float(v) / _SPREAD, float(v) * _SPREAD) for k, v in entry.params.items()
              if isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0]
    return [*ranges, PEER_THRESHOLD]


def fitted(entry: Entry, values: dict[str, Any]) -> tuple[Entry, float | None]:
    """``entry`` with fitted ``values`` (a peer's threshold apart), and that threshold (None for a preset)."""
    values = dict(values)
    threshold = values.pop("threshold", None) if entry.preset is None else None
    return dataclasses.replace(entry, params={**entry.params, **values}), threshold


def scored(entry: Entry, values: dict[str, Any], reaches: Sequence[Reach], name: str | None = None
            ) -> list[dict[str, Any]]:
    """evaluate()'s rows of ``entry`` with ``values`` on ``reaches``, under ``name`` (default the entry's),
    a peer's fitted threshold folded in (the rows' threshold None)."""
    one, threshold = fitted(entry, values)
    rows = evaluate(reaches, [dataclasses.replace(one, name=name or entry.name)],
                    thresholds=() if threshold is None else (threshold,))
    for row in rows:
        row["threshold"] = None
    return rows


def fit(entry: Entry, reaches: Sequence[Reach], spec: CalibrationSpec, seed: int,
        say: Callable[[str], None] = lambda line: None, what: str = "") -> dict[str, Any]:
    """Optuna's best values of :func:`space` on ``reaches`` by ``spec``'s score; the entry's own values
    (a peer's threshold 0.5) are the first trial, so the fit never ends below them on these reaches."""
    optuna = require_optuna()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    ranges = space(entry, spec)
    own = resolve_params(entry.preset, **entry.params) if entry.preset is not None else None
    start = {r.name: getattr(own, r.name) if own is not None else entry.params.get(r.name, 0.5) for r in ranges}
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial({r.name: min(max(start[r.name], r.low), r.high) for r in ranges})

    def run(trial) -> float:
        value = spec.objective(summarise(scored(entry, {r.name: r.suggest(trial) for r in ranges}, reaches))[0])
        if (trial.number + 1) % 20 == 0 or trial.number + 1 == spec.trials:
            best = max(value, study.best_value) if trial.number else value
            say(f"{what}: trial {trial.number + 1}/{spec.trials}, best score {best:.3f}")
        return value

    study.optimize(run, n_trials=spec.trials, catch=(InvalidInputError,))
    return dict(study.best_params)


def calibrated_rows(entries: Sequence[Entry], reaches: Sequence[Reach], size: int, spec: CalibrationSpec,
                    say: Callable[[str], None] = lambda line: None) -> list[dict[str, Any]]:
    """Every estimator calibrated the same way and scored on reaches it was not calibrated on.

    The reaches are cut in max(2, round(n / size)) chunks (a seeded shuffle); each estimator is fitted on chunk c
    and scored on chunk c + 1 (cyclic), so each reach is scored once, by a fit that never saw it. Rows as
    :func:`evaluate`'s, one per estimator and reach, the reach indices those of ``reaches``."""
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise InvalidInputError(f"--calibrate: the reaches to calibrate on must be a whole number >= 1, got {size!r}")
    if len(reaches) < MIN_REACHES:
        raise InvalidInputError(f"--calibrate {size}: {len(reaches)} reaches, at least {MIN_REACHES} needed "
                                f"(to calibrate on and to score)")
    chunks = folds(len(reaches), max(2, round(len(reaches) / size)), spec.seed)
    rows: list[dict[str, Any]] = []
    for entry in entries:
        for c, chunk in enumerate(chunks):
            scoring = chunks[(c + 1) % len(chunks)]
            what = f"{entry.name}, chunk {c + 1}/{len(chunks)} ({len(chunk)} reaches)"
            values = fit(entry, [reaches[i] for i in chunk], spec, spec.seed + c, say, what)
            for row in scored(entry, values, [reaches[i] for i in scoring]):
                row["reach"] = int(scoring[row["reach"]])
                rows.append(row)
    return rows


def calibrate(spec: CalibrationSpec, reaches: Sequence[Reach], say: Callable[[str], None] | None = None
              ) -> CalibrationResult:
    """Fit ``spec.base``'s parameters to ``reaches``: k-fold for the held-out figures (each fold fitted
    on the others), then on all of them for the preset.

    Raises:
        InvalidInputError: fewer than :data:`MIN_REACHES` reaches.
    """
    say = say or (lambda line: print(line, file=sys.stderr, flush=True))
    if len(reaches) < MIN_REACHES:
        raise InvalidInputError(f"calibrate: {len(reaches)} labelled reach(es) found, at least {MIN_REACHES} needed "
                                f"(some 30 give a held-out score worth reading)")
    base = Entry("default", preset=spec.base)
    rows, fold_params = [], []
    for k, test in enumerate(folds(len(reaches), spec.folds, spec.seed)):
        train = [reaches[i] for i in np.setdiff1d(np.arange(len(reaches)), test)]
        params = fit(base, train, spec, spec.seed + k, say, f"fold {k + 1}/{spec.folds} ({len(train)} reaches)")
        fold_params.append(params)
        for name, values in (("default", {}), ("calibrated", params)):
            for row in scored(base, values, [reaches[i] for i in test], name):
                row["reach"] = int(test[row["reach"]])
                rows.append(row)
    params = fit(base, reaches, spec, spec.seed + spec.folds, say, f"all {len(reaches)} reaches")
    held = {r["estimator"]: {m: r[m] for m, _ in MEASURES} for r in summarise(rows)}
    intervals = {m: paired_bootstrap(rows, "calibrated", "default", m, seed=spec.seed) for m, _ in MEASURES}
    return CalibrationResult(params, held, intervals, fold_params, len(reaches))
