"""The safety layer's configuration: its mode and the terms of ISO/TS 15066's protective separation
distance (:mod:`hair.robot.safety` applies them), with their defaults and where each comes from."""

from __future__ import annotations

from dataclasses import dataclass

from hair.errors import InvalidInputError
from hair.robot.modes import SafetyMode
from hair.types import check_number

__all__ = ["AS_THE_PAPER", "MODES", "RANGES", "SafetyConfig"]

MODES = tuple(SafetyMode)
"""The layer's modes' names (:class:`~hair.robot.modes.SafetyMode`)."""


RANGES: dict[str, tuple[float, float, bool]] = {
    # A time, a speed or a deceleration of 0 would assume no reaction, no latency, no approach or an
    # instant stop: no protection. Each is > 0, and no larger than physical sense (low, high, low excluded).
    "reaction_s": (0.0, 2.0, True), "latency_s": (0.0, 1.0, True), "release_s": (0.0, 60.0, True),
    "hand_speed_m_s": (0.0, 10.0, True), "body_speed_m_s": (0.0, 10.0, True),
    "clamp_hand_speed_m_s": (0.0, 10.0, True), "speed_floor_m_s": (0.0, 10.0, True),
    "decel_m_s2": (0.0, 50.0, True), "stop_acceleration": (0.0, 100.0, True), "stop_jerk": (0.0, 10_000.0, True),
    "min_scale": (0.0, 1.0, True),
    # Lengths and the payload may be 0 (none), never negative, never past a cell's size or an arm's rating.
    "intrusion_m": (0.0, 1.0, False), "tracking_m": (0.0, 1.0, False), "robot_m": (0.0, 1.0, False),
    "resume_margin_m": (0.0, 1.0, False), "clamp_height_m": (0.0, 1.0, False), "elbow_slack_m": (0.0, 1.0, False),
    "payload_kg": (0.0, 50.0, False),
}
"""Each numeric field's range: (low, high, whether low itself is refused); a refusal names the field, the
value and the range."""


@dataclass(frozen=True)
class SafetyConfig:
    """The safety layer's mode and the terms of S_p (ISO/TS 15066, 5.5.4.2.3).

    Attributes:
        mode: ``stop``, ``scale``, ``hybrid`` (``scale`` where the separation allows it, power and force
            limiting inside it: :mod:`hair.robot.pfl`) or ``off`` (measure, never act).
        reaction_s: The robot's safety controller from detection to the start of braking [s] (a safety
            PLC's cycle and the drives'; ssm_safety assumes 0.15 s); T_r adds the HMD's sample period
            and ``latency_s``.
        latency_s: The HMD's tracking latency [s] (45 ms measured for HoloLens-class hand tracking,
            Abdlkarim et al. 2024).
        hand_speed_m_s: v_h of hands and forearms [m/s] (ISO 13855: 2.0).
        body_speed_m_s: v_h of the head and body [m/s] (ISO 13855: 1.6).
        relax_hands: ISO 13855's rule that a worker's approach above 0.5 m computed with 2.0 m/s may
            use 1.6 m/s (but not fall below 0.5 m), for the hands too (False: hands always 2.0 m/s).
        intrusion_m: C: body beyond the tracked points [m] (the fingers' half thickness and skin).
        tracking_m: Z_d: the HMD's position uncertainty [m] (hand keypoints about 1 cm; two sigma).
        robot_m: Z_r: the arm's position uncertainty [m] (servo tracking error and the capsules' fit).
        release_s: How long the margin must hold before a protective stop ends [s].
        resume_margin_m: The margin [m] that must hold for ``release_s`` (hysteresis: no chatter).
        speed_floor_m_s: The least speed towards the worker [m/s] ``scale`` assumes the unscaled arm has
            (it sets the velocity limits to the allowed speed over the arm's own).
        decel_m_s2: The arm's deceleration in a protective stop [m/s^2], the ``a`` of the speed bound
            (10 rad/s^2 at half a metre's lever is 5 m/s^2).
        min_scale: Below this speed scale the arm stops instead (``scale``).
        stop_acceleration: The protective stop's joint deceleration limit [rad/s^2]: a stop brakes
            harder than a move accelerates (a UR5 stops from full speed in some 0.2-0.3 s).
        stop_jerk: The protective stop's jerk limit [rad/s^3].
        payload_kg: m_L, the payload the arm carries [kg] (its effective mass for ``hybrid``).
        clamp_height_m: ``hybrid``: a hand or forearm point lower than this above the arm's mounting
            surface, with the arm's closest point above it, could be clamped against the table
            (quasi-static contact): the arm stops there instead of slowing.
        clamp_hand_speed_m_s: ``hybrid``: how fast a hand or forearm low on the table may have moved over
            the tracking latency, for the clamp test (the arm stops where it could close the gap to such a
            point, which may lie ``latency_s`` times this nearer than seen) [m/s]; why this value:
            docs/safety.md, "Why the layer's values".
        elbow_slack_m: How far the true elbow may lie from the one the layer infers [m]: the forearm's
            spheres grow towards the elbow by up to this. An HMD tracks no elbow; the simulated worker's
            own lies a median 9-15 cm and up to 45 cm from the inferred one, yet the judge, which measures
            the true arms, finds no margin broken by it in the bundled cells (the hands and the forearm
            near the wrist come nearer the arm first), while 0.15 m cost ssm_shared_goal a seed's goals:
            0 by default, for a cell where the arm works at elbow height.
    """

    mode: str = "scale"
    reaction_s: float = 0.10
    latency_s: float = 0.045
    hand_speed_m_s: float = 2.0
    body_speed_m_s: float = 1.6
    relax_hands: bool = True
    intrusion_m: float = 0.02
    tracking_m: float = 0.02
    robot_m: float = 0.01
    release_s: float = 0.5
    resume_margin_m: float = 0.05
    speed_floor_m_s: float = 0.5
    decel_m_s2: float = 4.0
    min_scale: float = 0.1
    stop_acceleration: float = 10.0
    stop_jerk: float = 500.0
    payload_kg: float = 0.0
    clamp_height_m: float = 0.10
    clamp_hand_speed_m_s: float = 1.0
    elbow_slack_m: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise InvalidInputError(f"safety mode must be one of {[str(m) for m in MODES]}, got {self.mode!r}")
        for name, (low, high, open_low) in RANGES.items():
            check_number(getattr(self, name), f"safety {name}", low, high, low_open=open_low)

    @property
    def constant_m(self) -> float:
        """C + Z_d + Z_r [m]."""
        return self.intrusion_m + self.tracking_m + self.robot_m


AS_THE_PAPER = SafetyConfig(mode=SafetyMode.OFF)
"""The paper's interaction tests ran without speed and separation monitoring, and their cell (the arm
0.85 m from the worker, the goals between) is too small for it: the protective distance for a hand at
2 m/s is 0.37 m with the arm at rest and 0.5-0.7 m with it moving, while the worker's resting hand is
0.3 m from the arm at home. Their scenarios keep the layer measuring (``off``: the summary's ``safety``
says what it would have found); ``hair run NAME --safety scale`` runs them under it."""
