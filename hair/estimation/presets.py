"""The named presets (``paper``, ``hair``, ``unity``) and preset files: a preset is a name of
:data:`PRESETS` or a TOML/JSON file of a base preset and the parameters it changes."""

from __future__ import annotations

import dataclasses
import json
import tomllib
from pathlib import Path
from typing import Any

from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation.params import EstimatorParams, commit_fields

__all__ = ["HAIR", "PRESETS", "PRESET_SUFFIXES", "UNITY", "load_preset_file", "preset_parts", "preset_text",
           "resolve_params"]


HAIR = EstimatorParams(
    validation="circle", decoder="forward", emission="likelihood", beta_per_goal=True, gaze_updates=True,
    kappa=1.9021, kappa_gaze=191.3329, unknown_margin=1.9497, kappa_near=0.2281, near_m=0.084, near_ratio=0.6,
    min_step=0.0459, alpha=0.019, beta=0.2059, commit=0.825, commit_no_gaze=0.72, m=10, unknown_floor=8.0467,
    kappa_dir=1.0, dir_window=0.3, dir_min_m=0.08, kappa_origin=100.0, origin_speed=0.1, origin_min_m=0.03, origin_cap=4.0,
    dwell=40.0, hand_tau=0.0063, gaze_dt=0.0209, gaze_off_goals=0.08, gaze_cone=0.12, transition_dt=0.0383,
    commit_fixation=0.65, fixation_window=0.16, fixation_speed=0.6, commit_heading=0.6, fixation_lead=0.05,
)
"""The improved preset. What it changes from ``paper`` and why (values as in the call above; the
history of each choice is in docs/real_motion.md and docs/quality.md):

- ``hand_tau`` 6 ms and ``min_step`` 4.6 cm: the hand point is low-passed, and an update comes only once
  it moved that far from the last update's position, so the motion direction is measured over a baseline
  longer than the tracking noise (up to 2 cm per sample);
- ``emission="likelihood"``: log-evidence kappa (m - 1) + kappa_gaze (s - 1) instead of tanh(v), sharp
  enough to tell goals 8 cm apart, with unknown kept ``unknown_margin`` nats below the best goal, a floor
  (8 nats) under unknown so that looking at no goal in particular does not pick the least-bad one, and
  at-goal evidence (``kappa_near`` per update, ``dwell`` 40 nats/s while the hand is still) for the goal
  nearest the hand once it is within 8.4 cm of it and at most 0.6 times as far as from the next
  (``near_ratio``): real hands come to rest a median 4.6 cm from the goal point (docs/human_model.json),
  so the zone is that wide, and the ratio keeps a hand resting between two goals from naming either;
  ``near_m`` 8.4 cm was chosen on the pooled tuning data of the measured suite and the real recordings
  (tools/tune_pooled.py), raising the held-out real hand-only accuracy from 0.73 to 0.78, and ``dwell``
  15.6 -> 40 nats/s on the same data, to 0.86 (real hands end their reach while still slowing down, so the
  evidence has little time: the estimate ended "unknown" with the true goal near 0.8);
- ``gaze_updates``: the gaze updates the estimate while the hand is still, as it leads the hand;
  ``gaze_dt`` 21 ms: its evidence is per second, not per sample; ``gaze_cone`` 0.12 rad: unknown is as
  likely as a goal that far off the gaze; ``gaze_off_goals`` 0.08 rad (4.6 degrees): a head pointing farther
  than that from every goal is read as no gaze (a real head points a median 36 degrees off the goal, so
  its evidence would otherwise veto the hand's; 0.17 before, narrowed on the pooled tuning data, which
  raised the held-out real accuracy with the head from 0.77 to 0.84, while 0.04-0.06 began to drop the
  simulated head's 2 degrees of noise);
- ``kappa_dir`` 1 nat, ``dir_window`` 0.3 s, ``dir_min_m`` 8 cm: direction evidence from the hand's
  displacement over the last 0.3 s, and ``commit_no_gaze`` 0.82 -> 0.7 (both chosen together on the tuning
  data of the real recordings, fair reaches, with the measured suite and a table-top proxy; held out, the
  real trials lock at 0.50 of a reach instead of 0.61-0.64 at the same wrong-commit rate,
  docs/real_motion.md);
- ``kappa_origin`` 100 nats/m, ``origin_speed`` 0.1 m/s, ``origin_min_m`` 3 cm, ``origin_cap`` 4 nats, on
  samples without gaze: evidence from where the reach started (the displacement from the hand's last rest,
  read as a line towards the goal), with ``commit_no_gaze`` 0.7 -> 0.72 beside it (chosen together on the
  tuning part of the real recordings, the suite and the ring proxies of reaches from a rest; held out,
  the ring proxy locks at 0.52 of a reach instead of 0.62 and the real whole sessions commit wrongly on
  0.35 instead of 0.43, for the measured suite's wrong commits 0.17 -> 0.22; docs/real_motion.md, "Evidence from where the reach started");
- ``decoder="forward"``, ``commit`` 0.825 and ``commit_no_gaze`` 0.72: the filtered posterior, naming a
  goal once it is that probable, else unknown or irrational; ``commit_fixation`` 0.65 and
  ``commit_heading`` 0.6 lower the threshold while the gaze rests on or heads for the goal;
- ``beta_per_goal``: beta is the total unknown-to-goals mass, so any number of goals is valid;
- ``transition_dt`` 38 ms: alpha, beta, gamma and delta are per 38 ms rather than per update, so the
  worker changes their mind as readily per second at 20 Hz as at 90 Hz; alpha 0.019, beta 0.21 and kappa
  1.9 as tuned on the real tuning recordings pooled with the suite. gamma, delta and phi_threshold keep
  the paper's values, so facing away from every goal still reads as irrational.
"""

UNITY = EstimatorParams(phi_mode="mean", phi_threshold=0.2, transpose_T=True, smooth=5)
"""The paper's parameters run the way the authors' public Unity code runs them (T indexed transposed, φ
from the mean over goals with threshold 0.2, the label smoothed by a 5-sample mode): for comparing with
recordings made by that code. Not the paper."""

PRESETS: dict[str, EstimatorParams] = {
    "paper": EstimatorParams(),
    "hair": HAIR,
    "unity": UNITY,
}
"""Named parameter sets. ``paper`` reproduces the HAIR paper and must never change; ``hair`` is the
improved preset (see docs/quality.md and docs/real_motion.md)."""


def _coerce(name: str, raw: Any, like: Any) -> Any:
    """Turn a command-line string into the type of the preset's value for ``name``."""
    if not isinstance(raw, str):
        return raw
    if name in commit_fields():  # None or a probability
        if raw.lower() == "none":
            return None
        like = 0.5
    try:
        if isinstance(like, bool):
            if raw.lower() not in ("1", "true", "yes", "0", "false", "no"):
                raise ValueError(raw)
            return raw.lower() in ("1", "true", "yes")
        if isinstance(like, int):
            return int(raw)
        if isinstance(like, float):
            return float(raw)
    except ValueError as exc:
        kind = "true or false" if isinstance(like, bool) else f"a {type(like).__name__}"
        raise InvalidInputError(f"parameter {name} must be {kind}, got {raw!r}") from exc
    return raw


PRESET_SUFFIXES = (".toml", ".json")
"""A preset that names a file with one of these endings is read from it (:func:`load_preset_file`)."""


def preset_text(base: str, params: dict[str, Any], comment: str = "") -> str:
    """A preset file (TOML) of ``base`` with ``params`` changed, as ``hair tune`` writes it and
    ``--preset FILE`` reads it; ``comment`` lines go on top."""
    if base not in PRESETS:
        raise UnknownNameError(f"unknown base preset {base!r}; presets: {sorted(PRESETS)}")
    lines = [f"# {line}" for line in comment.splitlines()]
    lines += [f'base = "{base}"', "", "[params]"]
    for name, value in params.items():
        if value is None:
            value = "none"  # TOML has no null; the commitment thresholds read "none" as off
        lines.append(f"{name} = {json.dumps(value)}")
    return "\n".join(lines) + "\n"


def preset_parts(preset: str) -> tuple[str, dict[str, Any]]:
    """A preset as (named base preset, parameters it changes): ``(name, {})`` for a name of
    :data:`PRESETS`, the file's ``base`` and ``params`` for a preset file (:func:`load_preset_file`)."""
    if not _is_file_preset(preset):
        if preset not in PRESETS:
            raise UnknownNameError(f"unknown preset {preset!r}; presets: {sorted(PRESETS)} or a preset file "
                                   f"({', '.join(PRESET_SUFFIXES)})")
        return preset, {}
    path = Path(preset)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise InvalidInputError(f"preset file {path}: cannot read it ({exc.strerror or exc})") from None
    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InvalidInputError(f"preset file {path}: not valid {path.suffix[1:].upper()}: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"preset file {path}: expected a table with base and params, got {type(data).__name__}")
    extra = sorted(set(data) - {"base", "params"})
    if extra:
        raise InvalidInputError(f"preset file {path}: unknown key(s) {extra}; a preset file has base and params")
    base, params = data.get("base", "hair"), data.get("params", {})
    if not isinstance(params, dict):
        raise InvalidInputError(f"preset file {path}: params must be a table, got {params!r}")
    if not isinstance(base, str) or base not in PRESETS:
        raise UnknownNameError(f"preset file {path}: unknown base preset {base!r}; presets: {sorted(PRESETS)}")
    return base, params


def load_preset_file(path: str | Path) -> EstimatorParams:
    """The parameters a preset file gives: ``base`` (a named preset, default ``hair``) with the table
    ``params`` applied, in TOML (as ``hair tune`` writes) or JSON (``{"base": ..., "params": {...}}``).

    Raises:
        InvalidInputError: The file is missing, not TOML/JSON, or a value is invalid (naming the file).
        UnknownNameError: An unknown base preset or parameter (naming the file).
    """
    base, params = preset_parts(str(path))
    try:
        return resolve_params(base, **params)
    except (InvalidInputError, UnknownNameError) as exc:
        raise type(exc)(f"preset file {path}: {exc}") from None


def _is_file_preset(preset: str) -> bool:
    return isinstance(preset, str) and preset.lower().endswith(PRESET_SUFFIXES)


def resolve_params(preset: str = "hair", **overrides: Any) -> EstimatorParams:
    """The preset's parameters with ``overrides`` applied; strings are converted (for the CLI).
    ``preset`` is a name of :data:`PRESETS` or a preset file (``.toml``/``.json``, :func:`load_preset_file`)."""
    base = load_preset_file(preset) if _is_file_preset(preset) else PRESETS[preset_parts(preset)[0]]
    valid = EstimatorParams.field_names()
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise UnknownNameError(f"unknown estimator parameter(s) {unknown}; parameters: {list(valid)}")
    typed = {k: _coerce(k, v, getattr(base, k)) for k, v in overrides.items()}
    return dataclasses.replace(base, **typed)
