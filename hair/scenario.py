"""Scenarios: a layout, a scripted worker and sensor settings, defined by thin scripts in scenarios/.

A scenario file ``scenarios/<name>.py`` defines ``SCENARIO = Scenario(...)``; its docstring's first line
is what ``hair list`` shows.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hair.errors import HairError, InvalidInputError, UnknownNameError
from hair.human.model import HumanModel
from hair.paths import data_dir
from hair.regression.expect import Expect
from hair.robot.supervisor import RobotConfig
from hair.sim.layout import Layout, load_layout
from hair.sim.script import Motion, Script
from hair.sim.sensors import SensorConfig
from hair.sim.survey import SurveyConfig

__all__ = ["Scenario", "load_scenario", "scenario_dir", "scenario_names"]


@dataclass(frozen=True)
class Scenario:
    """Everything that makes a run but the seed and the estimator.

    Attributes:
        name: The scenario's name (its file name).
        description: One line for ``hair list``; more lines may follow.
        layout: Name of a goal layout (scenes/layouts).
        script: Writes the worker's actions on a :class:`~hair.sim.script.Script`.
        sensors: HMD sample rate and noise.
        physics_dt: Physics step [s].
        gaze_lead: How long the gaze leads the hand [s].
        robot: The arm's behaviour; None: the arm holds its home pose.
        survey: Survey the cell first and run on what the HMD perceived (:mod:`hair.sim.survey`); None:
            the estimator and the arm use the true goal and base poses.
        expect: What a run must do (:class:`hair.regression.expect.Expect`; ``hair run --expect``, ``pytest --hair``).
        human: How the worker moves (:mod:`hair.human.model`): ``ideal`` (the scripted paths exactly,
            as the paper's tests), or ``measured`` (as real people do; ``hair run --human``).
        elbow_swivel_deg: How far out from straight down the worker holds the elbows [deg]
            (:class:`hair.sim.rig_arm.RigArms`); None: drawn per run.
    """

    name: str
    description: str
    layout: str
    script: Callable[[Script], None]
    sensors: SensorConfig = field(default_factory=SensorConfig)
    physics_dt: float = 0.001
    gaze_lead: float = 0.3
    robot: RobotConfig | None = None
    survey: SurveyConfig | None = None
    human: str = "ideal"
    expect: Expect | None = None
    elbow_swivel_deg: float | None = None

    @property
    def summary_line(self) -> str:
        return (self.description or "").strip().splitlines()[0] if self.description else ""

    def motion(self, layout: Layout, human: HumanModel | str | None = None,
               rng: np.random.Generator | None = None) -> Motion:
        """The scripted worker's motion, moving as ``human`` (default: the scenario's) with draws from ``rng``."""
        s = Script(layout, gaze_lead=self.gaze_lead, human=self.human if human is None else human, rng=rng)
        self.script(s)
        return s.build()


def scenario_dir() -> Path:
    """``HAIR_SCENARIOS`` if set, else the checkout's scenarios/ folder."""
    env = os.environ.get("HAIR_SCENARIOS")
    return Path(env) if env else data_dir("scenarios")


def scenario_names() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.py") if not p.stem.startswith("_"))


def load_scenario(name_or_path: str) -> Scenario:
    """A scenario by name (scenarios/<name>.py) or by the path of a scenario file."""
    path = Path(name_or_path)
    if path.suffix != ".py":
        path = scenario_dir() / f"{name_or_path}.py"
        if not path.is_file():
            raise UnknownNameError(f"unknown scenario {name_or_path!r}; scenarios: {scenario_names()}")
    spec = importlib.util.spec_from_file_location(f"hair_scenario_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise HairError(f"cannot import scenario file {path}")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except FileNotFoundError as exc:
        raise UnknownNameError(f"no scenario file {path}; scenarios: {scenario_names()}") from exc
    except InvalidInputError as exc:  # a malformed Expect (or config) names the field; say which file
        raise InvalidInputError(f"scenario file {path}: {exc}") from None
    scenario = getattr(module, "SCENARIO", None)
    if not isinstance(scenario, Scenario):
        raise InvalidInputError(f"scenario file {path} must define SCENARIO = Scenario(...)")
    if scenario.expect is not None:
        try:
            scenario.expect.check_names(o.name for o in load_layout(scenario.layout).objects)
        except UnknownNameError as exc:
            raise UnknownNameError(f"scenario file {path}: {exc}") from None
    return scenario
