"""A sweep's specification: scenarios x a grid of parameters x seeds, from a TOML file or from flags.

A spec file (``scenarios/sweeps/*.toml``)::

    name = "paper_alpha"
    scenarios = ["paper_test1"]
    seeds = "0-9"            # or [0, 1, 2]
    record = false           # recordings off unless asked
    [grid]
    preset = ["paper", "hair"]
    alpha = [0.1, 0.2, 0.3, 0.5, 0.8]

Grid keys are estimator parameters (``hair.estimation.EstimatorParams``) or one of :data:`RUN_KEYS`
(``preset``, ``human``, ``safety``). Every combination of the grid runs on every scenario and seed.
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hair.errors import InvalidInputError, UnknownNameError

__all__ = ["RUN_KEYS", "RunSpec", "SweepSpec", "load_spec", "parse_grid"]

RUN_KEYS = ("preset", "human", "safety")
"""Grid keys that choose how a run is made rather than an estimator parameter."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a scenario, the grid point and a seed; ``key`` names its folder."""

    scenario: str
    point: tuple[tuple[str, Any], ...]  # the grid point, in the grid's key order
    seed: int

    @property
    def key(self) -> str:
        point = ",".join(f"{k}={_text(v)}" for k, v in self.point) or "default"
        return f"{self.scenario}/{point}/seed={self.seed}"

    def split(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The run keys (preset, human, safety) and the estimator parameters of the grid point."""
        run = {k: v for k, v in self.point if k in RUN_KEYS}
        return run, {k: v for k, v in self.point if k not in RUN_KEYS}


def _text(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


@dataclass(frozen=True)
class SweepSpec:
    """What to run: ``scenarios`` x every combination of ``grid`` x ``seeds``."""

    name: str
    scenarios: tuple[str, ...]
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    seeds: tuple[int, ...] = (0,)
    record: bool = False

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise InvalidInputError(f"sweep {self.name!r}: no scenarios")
        if not self.seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.seeds):
            raise InvalidInputError(f"sweep {self.name!r}: seeds must be integers >= 0, got {list(self.seeds)}")
        for key, values in self.grid.items():
            if not values:
                raise InvalidInputError(f"sweep {self.name!r}: grid key {key!r} has no values")
            if len(set(map(_text, values))) != len(values):
                raise InvalidInputError(f"sweep {self.name!r}: grid key {key!r} repeats a value: {list(values)}")
        self.check()

    def check(self) -> None:
        """Every scenario, grid key and value is valid: a clear error before any run starts."""
        from hair.estimation import resolve_params
        from hair.human.model import HUMANS
        from hair.robot.safety import MODES
        from hair.scenario import load_scenario

        scenarios = {name: load_scenario(name) for name in self.scenarios}
        params = [k for k in self.grid if k not in RUN_KEYS]
        for key, options in (("human", sorted(HUMANS)), ("safety", list(MODES))):
            for value in self.grid.get(key, ()):
                if value not in options:
                    raise InvalidInputError(f"sweep {self.name!r}: {key} {value!r} is not one of {options}")
        if "safety" in self.grid:
            armless = [n for n, s in scenarios.items() if s.robot is None]
            if armless:
                raise InvalidInputError(f"sweep {self.name!r}: grid key safety, but {armless} have no arm")
        for preset in self.grid.get("preset", ("hair",)):
            for values in itertools.product(*(self.grid[k] for k in params)):
                try:
                    resolve_params(str(preset), **dict(zip(params, values)))
                except UnknownNameError as exc:
                    raise UnknownNameError(f"sweep {self.name!r}: {exc}") from None
                except InvalidInputError as exc:
                    raise InvalidInputError(f"sweep {self.name!r}: {exc}") from None

    def runs(self) -> list[RunSpec]:
        """Every run, scenario-major, then the grid (last key fastest), then the seed."""
        keys = list(self.grid)
        return [RunSpec(scenario, tuple(zip(keys, values)), seed)
                for scenario in self.scenarios
                for values in itertools.product(*(self.grid[k] for k in keys))
                for seed in self.seeds]


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    from hair.bench.reaches import parse_seeds

    if isinstance(value, str):
        return tuple(parse_seeds(value))
    if isinstance(value, int) and not isinstance(value, bool):
        return (value,)
    if isinstance(value, list) and all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        return tuple(value)
    raise InvalidInputError(f"{where}: seeds must be a range like \"0-9\", an integer or a list of integers, got {value!r}")


def _value(text: str) -> Any:
    """A grid value from the command line: an int, a float, true/false, or the text."""
    low = text.strip()
    if low.lower() in ("true", "false"):
        return low.lower() == "true"
    for kind in (int, float):
        try:
            number = kind(low)
        except ValueError:
            continue
        if isinstance(number, float) and not math.isfinite(number):
            raise InvalidInputError(f"grid value {text!r} is not finite")
        return number
    return low


def parse_grid(items: list[str] | None) -> dict[str, tuple[Any, ...]]:
    """``--grid k=v1,v2,...`` flags as a grid."""
    grid: dict[str, tuple[Any, ...]] = {}
    for item in items or ():
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise InvalidInputError(f"--grid must be KEY=V1,V2,..., got {item!r}")
        if key in grid:
            raise InvalidInputError(f"--grid {key} given twice")
        grid[key] = tuple(_value(v) for v in values.split(",") if v.strip())
    return grid


def load_spec(path: str | Path) -> SweepSpec:
    """A sweep from a TOML spec file; a broken file or field is an error naming it."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInputError(f"cannot read sweep spec {path}: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"sweep spec {path} is not TOML: {exc}") from None
    where = f"sweep spec {path}"
    unknown = sorted(set(data) - {"name", "scenarios", "seeds", "record", "grid"})
    if unknown:
        raise InvalidInputError(f"{where}: unknown field(s) {unknown}; fields: name, scenarios, seeds, record, grid")
    scenarios = data.get("scenarios")
    if isinstance(scenarios, str):
        scenarios = [scenarios]
    if not isinstance(scenarios, list) or not scenarios or not all(isinstance(s, str) for s in scenarios):
        raise InvalidInputError(f"{where}: scenarios must be a non-empty list of scenario names, got {scenarios!r}")
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise InvalidInputError(f"{where}: grid must be a table of KEY = [values], got {grid!r}")
    for key, values in grid.items():
        if not isinstance(values, list):
            raise InvalidInputError(f"{where}: grid.{key} must be a list of values, got {values!r}")
    record = data.get("record", False)
    if not isinstance(record, bool):
        raise InvalidInputError(f"{where}: record must be true or false, got {record!r}")
    return SweepSpec(str(data.get("name", path.stem)), tuple(scenarios), {k: tuple(v) for k, v in grid.items()},
                     _seeds(data.get("seeds", 0), where), record)
