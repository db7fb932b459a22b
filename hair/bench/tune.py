"""``hair tune``: the estimator's parameters searched with Optuna on the quality benchmark's score.

The objective is the quality benchmark's score (:func:`hair.bench.quality.score`: final accuracy - median
lock fraction - w x wrong commits) of the base preset with the trial's parameters, averaged over the
tuning sources (the reach suite's tuning half, each group of recorded sessions given, whole or with each
reach cut out as a trial), with one change: wrong commits up to ``wrong_allowed`` (default 0.03, the
target of docs/real_motion.md) cost nothing. With the plain score a search on real recordings learns
never to commit: an estimator that names nothing scores -1 (accuracy 0, lock 1, no wrong commit), above
any that is wrong on more than a tenth of the reaches, which a goal-to-goal recording forces (its reaches
start on the goal the hand leaves). The study lives in a storage (an SQLite file
or any Optuna RDB URL), so a search resumes where it stopped, and several processes (``workers``) or Ray
tasks share it. The first trial of a new study is the base preset itself, so the best is never worse
than the base on the tuning data. The held-out sources (the suite's held-out half, ``held_out`` sessions)
never inform the search; :func:`held_out_report` scores the base and the best on them at the end.
"""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hair.bench.quality import WRONG_WEIGHT, Entry, evaluate, score, summarise
from hair.bench.reaches import Reach, make_suite
from hair.bench.sessions import load_sessions, session_folders, starts_away, trials
from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation.params import EstimatorParams
from hair.estimation.presets import resolve_params

__all__ = ["DEFAULT_PARAMS", "Range", "TuneSpec", "default_ranges", "held_out_report", "objective", "optimise",
           "parse_ranges", "sources", "storage_path_check", "storage_url", "tune", "write_preset"]

DEFAULT_PARAMS = ("kappa", "unknown_margin", "kappa_near", "near_m", "near_ratio", "min_step", "dwell", "commit",
                  "commit_no_gaze", "alpha", "beta", "kappa_dir", "dir_window")
"""The parameters searched unless told otherwise: the hand path's evidence and commitment (the ones
docs/real_motion.md tuned by hand)."""

_PROBABILITIES = {"commit", "commit_no_gaze", "commit_fixation", "commit_heading", "near_ratio", "alpha", "beta",
                  "gamma", "delta", "phi_threshold"}
REACHES = ("whole", "trials", "both")
"""How recorded sessions are scored: whole, each reach as a trial (:func:`hair.bench.sessions.trials`), or both."""
_SPREAD = 3.0
"""Without a range, a parameter is searched from its base value / 3 to x 3 (log-uniform)."""


@dataclass(frozen=True)
class Range:
    """The search range of one parameter: ``low`` to ``high``, log-uniform when ``log``; integers for
    integer parameters."""

    name: str
    low: float
    high: float
    log: bool = True
    integer: bool = False

    def suggest(self, trial) -> float | int:
        if self.integer:
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)


def default_ranges(base: EstimatorParams, names: Sequence[str], given: dict[str, tuple[float, float]] | None = None
                   ) -> list[Range]:
    """The ranges of ``names``: those in ``given`` as given, the others from base / 3 to base x 3
    (probabilities capped at 0.99). A parameter whose base value is 0, infinite, None or not a number
    needs a given range."""
    given = given or {}
    valid = set(EstimatorParams.field_names())
    unknown = sorted((set(names) | set(given)) - valid)
    if unknown:
        raise UnknownNameError(f"unknown estimator parameter(s) {unknown}; parameters: {sorted(valid)}")
    out = []
    for name in dict.fromkeys([*names, *given]):
        value = getattr(base, name)
        integer = isinstance(value, int) and not isinstance(value, bool)
        if name in given:
            low, high = given[name]
        elif isinstance(value, bool) or not isinstance(value, (int, float)) or value == 0 or math.isinf(value):
            raise InvalidInputError(f"parameter {name} (base value {value!r}) needs a range: --range {name}=LOW:HIGH")
        else:
            low, high = value / _SPREAD, value * _SPREAD
            if name in _PROBABILITIES:
                high = min(high, 0.99)
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
            raise InvalidInputError(f"range of {name} must satisfy 0 < low < high, got {low!r}:{high!r}")
        out.append(Range(name, float(low), float(high), True, integer))
    return out


def parse_ranges(items: Sequence[str]) -> dict[str, tuple[float, float]]:
    """``["kappa=0.5:5"]`` -> ``{"kappa": (0.5, 5.0)}``."""
    out = {}
    for item in items:
        name, eq, span = item.partition("=")
        low, colon, high = span.partition(":")
        try:
            if not (eq and colon):
                raise ValueError
            out[name.strip()] = (float(low), float(high))
        except ValueError:
            raise InvalidInputError(f"--range must be NAME=LOW:HIGH, got {item!r}") from None
    return out


@dataclass(frozen=True)
class TuneSpec:
    """Everything a tuning worker needs, picklable (a Ray task rebuilds its data from it).

    ``storage``: an SQLite file or an Optuna RDB URL; ``sessions`` and ``held_out``: groups of session
    folders (each group one source, a folder of sessions standing for those in it);
    ``suite``: whether the reach suite (``n`` reaches of seed ``suite_seed``, worker ``human``) is a
    source; ``reaches``: the sessions scored ``whole``, as ``trials`` (each reach that sets off away from
    the goals cut out on its own) or ``both``; ``wrong_allowed``: the share of wrong commits the score
    forgives."""

    storage: str
    study: str
    ranges: tuple[Range, ...]
    base: str = "hair"
    sessions: tuple[tuple[str, ...], ...] = ()
    held_out: tuple[tuple[str, ...], ...] = ()
    suite: bool = True
    n: int = 1200
    suite_seed: int = 0
    human: str = "measured"
    reaches: str = "whole"
    wrong_weight: float = WRONG_WEIGHT
    wrong_allowed: float = 0.03
    seed: int = 0
    jobs: int = 1

    def __post_init__(self) -> None:
        if not self.ranges:
            raise InvalidInputError("tune: no parameter to search (give --params)")
        if not self.suite and not self.sessions:
            raise InvalidInputError("tune: no tuning data (the suite is off and no --sessions given)")
        if self.reaches not in REACHES:
            raise InvalidInputError(f"reaches must be one of {list(REACHES)}, got {self.reaches!r}")
        if not (isinstance(self.wrong_allowed, (int, float)) and 0 <= self.wrong_allowed <= 1):
            raise InvalidInputError(f"wrong_allowed must be a share in [0, 1], got {self.wrong_allowed!r}")
        resolve_params(self.base)  # a valid base preset, or the error naming it

    def fingerprint(self) -> str:
        """What the study's trials depend on (the searched ranges, the base, the data and the score), as
        text: a study is resumed only with the same (:func:`tune` refuses another)."""
        keep = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("storage", "study", "seed", "jobs")}
        return json.dumps(keep, sort_keys=True, default=str)

    def score(self, row: dict[str, Any]) -> float:
        """The objective of one source's summary row: the quality score, wrong commits up to
        ``wrong_allowed`` free."""
        return score({**row, "wrong_commits": max(0.0, row["wrong_commits"] - self.wrong_allowed)}, self.wrong_weight)


def storage_url(storage: str | Path) -> str:
    """An Optuna storage URL: an RDB URL as given, a file path as SQLite."""
    text = str(storage)
    return text if "://" in text else f"sqlite:///{Path(text).resolve()}"


def sources(spec: TuneSpec, part: str) -> dict[str, list[Reach]]:
    """The reaches of each source of ``part`` (``tune`` or ``held-out``)."""
    out: dict[str, list[Reach]] = {}
    if spec.suite:
        out[f"suite ({spec.human})"] = make_suite(spec.n, spec.suite_seed, part, spec.human)
    for group in spec.sessions if part == "tune" else spec.held_out:
        name = group[0] + (f" (+{len(group) - 1})" if len(group) > 1 else "")
        reaches = load_sessions(session_folders(list(group)))
        if spec.reaches in ("whole", "both"):
            out[f"sessions {name}"] = reaches
        away = starts_away(reaches) if spec.reaches in ("trials", "both") else []
        if away:
            out[f"trials {name}"] = trials(away)
    return out


def objective(spec: TuneSpec, data: dict[str, list[Reach]], params: dict[str, Any]
              ) -> tuple[float, dict[str, tuple[float, float, float]]]:
    """The mean over the sources of the quality score of the base preset with ``params``, and each
    source's final accuracy, median lock fraction and wrong commits."""
    entry = Entry("tuned", preset=spec.base, params=params)
    parts = {}
    for name, reaches in data.items():
        row = summarise(evaluate(reaches, [entry], jobs=spec.jobs))[0]
        parts[name] = (row["final_accuracy"], row["median_lock_fraction"], row["wrong_commits"])
    total = sum(spec.score({"final_accuracy": a, "median_lock_fraction": lk, "wrong_commits": w})
                for a, lk, w in parts.values()) / len(parts)
    return total, parts


def require_optuna():
    """Optuna, or a one-line error saying how to install it (it is an optional extra, as Ray is)."""
    try:
        import optuna
    except ImportError:
        raise InvalidInputError("hair tune needs Optuna: pip install -e '.[scale]'") from None
    return optuna


def _study(spec: TuneSpec, create: bool = False, worker: int = 0):
    """The study in its storage; worker k samples with seed + k, so that workers sharing it draw apart."""
    optuna = require_optuna()

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=spec.seed + worker)
    from sqlalchemy.exc import SQLAlchemyError

    try:
        if create:
            return optuna.create_study(storage=storage_url(spec.storage), study_name=spec.study, direction="maximize",
                                       sampler=sampler, load_if_exists=True)
        return optuna.load_study(storage=storage_url(spec.storage), study_name=spec.study, sampler=sampler)
    except (SQLAlchemyError, ValueError) as exc:
        why = str(getattr(exc, "orig", None) or exc).splitlines()[0]
        raise InvalidInputError(f"--storage {spec.storage}: cannot open the study {spec.study!r} there ({why})") from None


def _line(number: int, value: float, parts: dict, best: float) -> str:
    cells = "; ".join(f"{k} {a:.3f}/{lk:.2f}/{w:.3f}" for k, (a, lk, w) in parts.items())
    return f"trial {number}: {value:.4f} (best {best:.4f})  {cells}"


def optimise(spec: TuneSpec, n_trials: int, worker: int = 0, report: Callable[[str], None] | None = None) -> int:
    """Run ``n_trials`` trials of the study against its storage as worker number ``worker``; returns how
    many finished. Each trial's per-source figures are kept as its user attributes."""
    optuna = require_optuna()

    data = sources(spec, "tune")
    study = _study(spec, worker=worker)
    report = report or (lambda line: print(line, file=sys.stderr, flush=True))
    done = 0

    def run(trial: optuna.Trial) -> float:
        nonlocal done
        params = {r.name: r.suggest(trial) for r in spec.ranges}
        value, parts = objective(spec, data, params)
        for name, figures in parts.items():
            trial.set_user_attr(name, list(figures))
        done += 1
        try:
            best = max(value, study.best_value)
        except ValueError:  # no finished trial yet
            best = value
        report(_line(trial.number, value, parts, best))
        return value

    study.optimize(run, n_trials=n_trials, catch=(InvalidInputError,))
    return done


def _worker(spec: TuneSpec, n_trials: int, worker: int) -> int:
    return optimise(spec, n_trials, worker)


def tune(spec: TuneSpec, n_trials: int, workers: int = 1, backend: str = "local", address: str | None = None):
    """Create (or resume) the study and run ``n_trials`` more trials over ``workers`` processes (``local``)
    or Ray tasks (``ray``), all sharing the storage; returns the study. A new study's first trial is
    the base preset (its values of the searched parameters, where they lie in range)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"workers must be an integer >= 1, got {workers!r}")
    if isinstance(n_trials, bool) or not isinstance(n_trials, int) or n_trials < 1:
        raise InvalidInputError(f"trials must be an integer >= 1, got {n_trials!r}")
    if backend not in ("local", "ray"):
        raise InvalidInputError(f"backend must be 'local' or 'ray', got {backend!r}")
    if address and backend != "ray":
        raise InvalidInputError("--address is for --backend ray")
    if address:
        from hair.parallel import probe_ray

        probe_ray(address)  # an address nothing listens on fails at once, before the study is touched
    n_trials = _begin(spec, n_trials, workers)
    if not n_trials:
        return _study(spec)
    shares = [n_trials // workers + (k < n_trials % workers) for k in range(workers)]
    shares = [s for s in shares if s]
    if backend == "ray":
        _ray(spec, shares, address)
    elif len(shares) == 1:
        optimise(spec, shares[0])
    else:
        _processes(spec, shares)
    return _study(spec)


def _begin(spec: TuneSpec, n_trials: int, workers: int) -> int:
    """Open the study, refusing one made with another spec; a new one gets the base preset as its first
    trial, run here before any worker starts when there are several. Returns the trials left to run."""
    study = _study(spec, create=True)
    base = resolve_params(spec.base)
    made_with = study.user_attrs.get("spec")
    if made_with is None and not study.trials:
        study.set_user_attr("spec", spec.fingerprint())
    elif made_with != spec.fingerprint():
        raise InvalidInputError(f"tune: study {spec.study!r} in {spec.storage} was made with other parameters, data "
                                f"or score ({made_with or 'unrecorded'}); give another --study (or -o), or the same "
                                "flags to resume it")
    if study.trials:
        return n_trials
    first = {r.name: getattr(base, r.name) for r in spec.ranges if r.low <= getattr(base, r.name) <= r.high}
    study.enqueue_trial(first, skip_if_exists=True)
    if workers == 1:
        return n_trials
    # The base trial here, before the workers start: two workers sharing an SQLite file could otherwise
    # both take the one waiting trial (both report trial 0, and a trial is lost; Optuna issues 4621, 2925).
    optimise(spec, 1)
    return n_trials - 1


def _processes(spec: TuneSpec, shares: Sequence[int]) -> None:
    """One process per share of the trials, all on the study's storage; an error if any fails."""
    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    procs = [ctx.Process(target=_worker, args=(spec, s, k)) for k, s in enumerate(shares)]
    for p in procs:
        p.start()
    try:
        for p in procs:
            p.join()
    finally:
        for p in procs:
            if p.is_alive():
                p.terminate()
                p.join()
    failed = [p.exitcode for p in procs if p.exitcode]
    if failed:
        raise InvalidInputError(f"tune: {len(failed)} of {len(procs)} worker(s) failed (exit codes {failed})")


def _ray(spec: TuneSpec, shares: Sequence[int], address: str | None) -> None:
    from hair.parallel import ray_session

    if "://" not in spec.storage or spec.storage.startswith("sqlite"):
        print("note: the Ray workers share an SQLite file; on a cluster it must be on a file system every node "
              "sees (or give --storage an RDB URL such as postgresql://...)", file=sys.stderr)
    with ray_session(address, len(shares), log_to_driver=True) as ray:
        remote = ray.remote(num_cpus=1)(_worker)
        ray.get([remote.remote(dataclasses.replace(spec, jobs=1), s, k) for k, s in enumerate(shares)])


def held_out_report(spec: TuneSpec, params: dict[str, Any]) -> list[dict[str, Any]]:
    """The base preset and the tuned parameters on each held-out source: one row per (source, which)
    with the three measures and the score."""
    rows = []
    for name, reaches in sources(spec, "held-out").items():
        for which, p in (("base", {}), ("tuned", params)):
            row = summarise(evaluate(reaches, [Entry(which, preset=spec.base, params=p)], jobs=spec.jobs))[0]
            rows.append({"source": name, "estimator": f"{spec.base} ({which})", "reaches": row["reaches"],
                         "final_accuracy": row["final_accuracy"], "median_lock_fraction": row["median_lock_fraction"],
                         "wrong_commits": row["wrong_commits"], "score": spec.score(row)})
    return rows


def write_preset(path: str | Path, spec: TuneSpec, study) -> Path:
    """The best trial's parameters as a preset file (TOML) that ``--preset FILE`` loads."""
    from hair.estimation.presets import preset_parts, preset_text
    from hair.formats.outputs import atomic_write_text

    best = study.best_trial
    base, changed = preset_parts(spec.base)  # a preset file as base: its own changes stay
    comment = (f"hair tune: the best of {len(study.trials)} trial(s) of study {spec.study!r} ({spec.storage}),\n"
               f"trial {best.number}, score {best.value:.4f} on the tuning data (mean over its sources of final\n"
               f"accuracy - median lock fraction - {spec.wrong_weight:g} x wrong commits over {spec.wrong_allowed:g}).\n"
               f"Load with --preset {Path(path).resolve()}")
    return atomic_write_text(path, preset_text(base, {**changed, **best.params}, comment))


def storage_path_check(storage: str) -> None:
    """Refuse an SQLite file whose folder does not exist (before any work)."""
    if "://" not in storage and not Path(storage).resolve().parent.is_dir():
        raise InvalidInputError(f"--storage {storage}: the folder {Path(storage).resolve().parent} does not exist")

