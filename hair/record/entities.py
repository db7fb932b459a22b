"""The entity tree of every HAIR recording, in one place: the paths the run recorder, the trace
recorders and ``hair plot`` (which reads them back) share.

    world/goals/<goal>                   goal points (trace recordings)
    world/human/head, .../head/hmd       the HMD position; its camera (runs)
    world/human/gaze                     the HMD's forward axis as a ray
    world/human/hand_<side>/point        the hand point; .../keypoints, .../bones: the 21 joints
    world/human/hand_<side>/pointing     the pointing ray while the hand points (runs)
    world/human/arm_<side>               shoulder-elbow-wrist line (runs)
    world/hologram, world/ghost          the robot's goal hologram and ghost arm (runs)
    estimate/probability/<state>         P(state) over time
    estimate/validation/<goal>, /phi     the validation vector v and the rationality indicator φ (runs)
    estimate/state, /hand, /action, /left_action, /tracking
    truth/<goal>                         1 during a scripted or labelled reach to that goal
    robot/events, robot/goal             the supervisor's log and its current goal (runs)
    safety/d, /S_p, /margin, /scale      the safety layer's separation, protective distance, their
                                         difference and its speed scale (runs with an arm)
    world/safety/closest                 the closest pair of worker and arm points as a line
"""

from __future__ import annotations

__all__ = [
    "GAZE",
    "GHOST",
    "HAND",
    "HEAD",
    "HMD",
    "HOLOGRAM",
    "PHI",
    "PROBABILITY",
    "ROBOT_EVENTS",
    "ROBOT_GOAL",
    "SAFETY",
    "SAFETY_PAIR",
    "STATE",
    "TIMELINE",
    "TRACKING",
    "TRUTH",
    "VALIDATION",
    "action",
    "arm",
    "goal",
    "hand",
    "hand_point",
    "under",
]

TIMELINE = "sim_time"
"""The timeline every recording is on: the run's (or the trace's) clock [s]."""

HEAD = "world/human/head"
HMD = "world/human/head/hmd"
GAZE = "world/human/gaze"
HOLOGRAM = "world/hologram"
GHOST = "world/ghost"
PROBABILITY = "estimate/probability"
VALIDATION = "estimate/validation"
PHI = "estimate/phi"
STATE = "estimate/state"
HAND = "estimate/hand"
TRACKING = "estimate/tracking"
TRUTH = "truth"
ROBOT_EVENTS = "robot/events"
ROBOT_GOAL = "robot/goal"
SAFETY = "safety"
SAFETY_PAIR = "world/safety/closest"
SAFETY_SERIES = ("d", "S_p", "margin", "scale")


def goal(goal_id: str) -> str:
    return f"world/goals/{goal_id}"


def hand(side: str) -> str:
    """The hand's subtree, ``side`` "right" or "left"."""
    return f"world/human/hand_{side}"


def hand_point(side: str) -> str:
    return f"{hand(side)}/point"


def action(side: str) -> str:
    """The text entity of a hand's action: ``estimate/action`` for the right (or only) hand,
    ``estimate/<side>_action`` for the other (the estimate table's column names alike)."""
    return "estimate/action" if side == "right" else f"estimate/{side}_action"


def arm(side: str) -> str:
    return f"world/human/arm_{side}"


def under(parent: str, name: str) -> str:
    """The entity ``name`` under ``parent``, e.g. ``under(PROBABILITY, "cube")``."""
    return f"{parent}/{name}"
