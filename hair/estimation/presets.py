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
"""The improved preset: the paper's HMM with a filtered posterior (``decoder="forward"``) over
log-likelihood evidence (``emission="likelihood"``) from the hand's path (low-passed, updated every 4.6 cm),
the gaze (also while the hand is still), the at-goal zone and dwell, the direction of the last 0.3 s and
the displacement from the last rest; a goal is named once its probability passes ``commit`` (lower while
the gaze rests on or heads for it, higher without gaze); transitions per second, not per update. Why each
value is what it is: docs/real_motion.md, "The hair preset, value by value"."""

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
