"""Real recordings in, HAIR sessions out: Vicon CSV exports, BVH motion capture and ROS bags.

Each reader turns its format into a :class:`~hair.importers.motion.Motion` (times, the head's position
and forward axis, each hand's point, NaN where tracking was lost; metres, z up); :mod:`hair.importers.session`
resamples it as an HMD would deliver it, finds the goals and labels the reaches, and writes the session
folder that ``hair bench quality --sessions``, ``hair estimate`` and ``hair label`` read. See
docs/real_motion.md.
"""

from hair.importers.motion import Motion
from hair.importers.session import SessionOptions, import_sessions

__all__ = ["Motion", "SessionOptions", "import_sessions"]
