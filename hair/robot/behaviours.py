"""The arm's behaviours: what it does with the worker's estimated goal at each HMD tick, one class each,
registered by name (``RobotConfig.behaviour``). A new behaviour is a subclass with a ``name`` and a
:meth:`Behaviour.tick`, decorated with :func:`register`; it acts through the supervisor's motion
vocabulary (``move_to``, ``choose``, ``halt``, ``event``, the ``schedule``).

- ``yield``: the arm visits goals in a seeded random order (dwelling briefly at each); when the estimate
  says the worker heads for the arm's goal, the arm stops (jerk-limited) and picks another goal.
- ``assist``: the arm moves to hover above the worker's estimated goal and holds where it is while the
  estimate is unknown or irrational (the paper's teleoperation use); a goal the worker points at takes
  precedence over the estimate (the paper's pointing cue).
- ``ignore``: the same random goal sequence as ``yield``, blind to the worker: the baseline.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from typing import ClassVar, Protocol

import numpy as np

from hair.errors import InvalidInputError
from hair.robot.modes import ArmMode
from hair.robot.planning import JointLimits, plan_move, plan_stop
from hair.robot.schedule import ArmSchedule, Hold

__all__ = ["BEHAVIOURS", "Assist", "Behaviour", "Ignore", "Motions", "Yield", "behaviour", "register"]


class _Timing(Protocol):
    """The parts of the arm's configuration a behaviour reads."""

    preview_s: float
    dwell_s: float
    limits: JointLimits


class Motions(Protocol):
    """What a behaviour sees of the arm's supervisor (:class:`~hair.robot.supervisor.Supervisor` is one):
    its state, the schedule, and the motion vocabulary it acts through. A behaviour proposes motions
    through these and never reaches further into the supervisor."""

    config: _Timing
    schedule: ArmSchedule
    goal: str | None
    mode: ArmMode
    dwell_until: float
    events: list
    goal_q: dict[str, np.ndarray]
    retreat_q: dict[str, np.ndarray]
    in_the_way: Callable[[np.ndarray, str], bool]

    def limits(self) -> JointLimits: ...

    def event(self, t: float, kind: str, goal: str | None, detail: str = "") -> None: ...

    def move_to(self, t: float, goal: str, preview: float, kind: str = "chosen") -> None: ...

    def choose(self, t: float, exclude: set[str], preview: float) -> None: ...

    def halt(self, t: float, mode: ArmMode, limits: JointLimits | None = None) -> None: ...


class Behaviour(ABC):
    """What the arm does with the estimate; one instance per supervisor."""

    name: ClassVar[str]

    @abstractmethod
    def tick(self, sup: Motions, t: float, human: str | None, pointed: str | None,
             occupied: Iterable[str]) -> None:
        """Adjust ``sup``'s schedule at ``t``: ``human`` is the worker's goal under the lock rule (None:
        unknown), ``pointed`` the goal the worker points at, ``occupied`` the goals their hands are at."""


_REGISTRY: dict[str, type[Behaviour]] = {}


def register(cls: type[Behaviour]) -> type[Behaviour]:
    """Make ``cls`` a behaviour ``RobotConfig(behaviour=cls.name)`` can name."""
    _REGISTRY[cls.name] = cls
    return cls


def behaviour(name: str) -> Behaviour:
    """A fresh instance of the behaviour registered as ``name``."""
    if name not in _REGISTRY:
        raise InvalidInputError(f"behaviour must be one of {list(_REGISTRY)}, got {name!r}")
    return _REGISTRY[name]()


@register
class Yield(Behaviour):
    """Visit goals in a seeded random order; give way to the goal the worker heads for (and those their
    hands are at)."""

    name = "yield"
    react = True

    def tick(self, sup: Motions, t: float, human: str | None, pointed: str | None,
             occupied: Iterable[str]) -> None:
        unknown = sorted(set(occupied) - set(sup.goal_q))
        if unknown:
            raise InvalidInputError(f"occupied goal(s) {unknown} are not among {list(sup.goal_q)}")
        self._visit(sup, t, human, react=self.react, occupied=set(occupied))

    def _leave(self, sup: Motions, t: float, zone: str, exclude: set[str]) -> None:
        """Get out of ``zone`` (a goal the worker heads for) at once: straight up to its retreat pose if
        there is one, then on to another goal; else directly to another goal."""
        if zone in sup.retreat_q:
            traj = plan_move(sup.schedule.state(t), sup.retreat_q[zone], sup.limits())
            sup.schedule.schedule(t, traj)
            sup.mode = ArmMode.RETREATING
        else:
            sup.choose(t, exclude, 0.0)

    def _clear_out(self, sup: Motions, t: float, human: str, exclude: set[str]) -> bool:
        """If the arm stands in the zone of the worker's goal (it is about to leave it, or dwells there
        for another reason), get out at once instead of after the preview. Returns whether it acted."""
        if sup.mode == ArmMode.RETREATING or human == sup.goal or not sup.in_the_way(sup.schedule.state(t).q, human):
            return False
        _start, seg = sup.schedule.segment(t)
        if sup.mode == ArmMode.DWELLING or (sup.mode == ArmMode.MOVING and isinstance(seg, Hold)):
            sup.event(t, "cleared", human, "leaving at once: the worker heads for the goal the arm is at")
            self._leave(sup, t, human, exclude)
            return True
        return False

    def _visit(self, sup: Motions, t: float, human: str | None, react: bool, occupied: set[str] | None = None) -> None:
        cfg = sup.config
        claimed = ({human} if human else set()) | (occupied or set()) if react else set()
        exclude = claimed
        for goal in sorted(claimed, key=lambda g: g != human):  # the estimated goal first
            if self._clear_out(sup, t, goal, exclude):
                return
        if sup.mode == ArmMode.IDLE:
            sup.choose(t, exclude, cfg.preview_s)
        elif sup.mode == ArmMode.MOVING:
            if sup.goal in claimed:
                stop = plan_stop(sup.schedule.state(t), cfg.limits)
                if sup.in_the_way(stop.final.q, sup.goal):
                    # Stopping would leave the arm at the worker's goal: get out of its way at once.
                    sup.event(t, "yielded", sup.goal, "leaving at once: it would stop in the worker's way")
                    self._leave(sup, t, sup.goal, exclude)
                else:
                    sup.event(t, "yielded", sup.goal, "stopping: the worker heads for it")
                    sup.schedule.schedule(t, stop)
                    sup.mode = ArmMode.STOPPING
            elif t >= sup.schedule.end_time():
                sup.mode, sup.dwell_until = ArmMode.DWELLING, t + cfg.dwell_s
                sup.event(t, "reached", sup.goal)
        elif sup.mode == ArmMode.DWELLING:
            if sup.goal in claimed:
                sup.event(t, "yielded", sup.goal, "leaving at once: the worker heads for it")
                self._leave(sup, t, sup.goal, exclude)
            elif t >= sup.dwell_until:
                sup.choose(t, exclude, cfg.preview_s)
        elif sup.mode in (ArmMode.STOPPING, ArmMode.HOLDING) and t >= sup.schedule.end_time() or sup.mode == ArmMode.RETREATING and t >= sup.schedule.end_time():
            sup.choose(t, exclude, cfg.preview_s)


@register
class Assist(Behaviour):
    """Hover above the worker's goal (the one pointed at first); hold while the estimate is unknown."""

    name = "assist"

    def tick(self, sup: Motions, t: float, human: str | None, pointed: str | None,
             occupied: Iterable[str]) -> None:
        if pointed is not None and pointed not in sup.goal_q:
            raise InvalidInputError(f"pointed goal {pointed!r} is not one of {list(sup.goal_q)}")
        self._assist(sup, t, pointed or human, pointed is not None)

    def _assist(self, sup: Motions, t: float, human: str | None, pointed: bool = False) -> None:
        if human is not None and human not in sup.goal_q:
            human = None  # a goal the arm does not work at (RobotConfig.goals): nothing to assist with
        if human is not None and (human != sup.goal or sup.mode == ArmMode.HOLDING):
            sup.move_to(t, human, sup.config.preview_s, kind="chosen")
            if pointed:
                sup.events[-1] = sup.events[-1]._replace(detail="pointed at; " + sup.events[-1].detail)
        elif human is None and sup.mode == ArmMode.MOVING:
            sup.halt(t, ArmMode.HOLDING)
            sup.event(t, "held", sup.goal, "the estimate is unknown or irrational")
        elif sup.mode == ArmMode.MOVING and t >= sup.schedule.end_time():
            sup.mode = ArmMode.DWELLING
            sup.event(t, "reached", sup.goal)


@register
class Ignore(Yield):
    """The goal sequence of ``yield``, blind to the worker: the baseline."""

    name = "ignore"
    react = False


BEHAVIOURS = tuple(_REGISTRY)
"""The registered behaviours' names, in registration order."""
