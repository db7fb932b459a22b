"""The worker's model: how real people reach (:mod:`~hair.human.model`), where their eyes look
(:mod:`~hair.human.eyes`), and the headset conventions that carry both (:mod:`~hair.human.headset`)."""

from hair.human.eyes import EYES, EyeModel
from hair.human.headset import Headset, forward_axis, hand_joints, level_frame
from hair.human.model import HUMANS, IDEAL, MEASURED, HumanModel, resolve_human

__all__ = ["EYES", "HUMANS", "IDEAL", "MEASURED", "EyeModel", "Headset", "HumanModel", "forward_axis",
           "hand_joints", "level_frame", "resolve_human"]
