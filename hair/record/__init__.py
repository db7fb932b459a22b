"""Every Rerun call of HAIR: the recording of a run (:mod:`hair.record.recorder`), of a replayed or live
trace (:mod:`hair.record.trace`), on one entity tree (:mod:`hair.record.entities`, which ``hair plot``
reads back too), with the column helpers they share (:mod:`hair.record.columns`) and the live
connection (:mod:`hair.record.connect`).

Entity tree (timeline ``sim_time``; constant things are static)::

    world/table, world/goals/<goal>            table and goal objects (shapes, colours)
    world/ur5/<link>/mesh                      the arm's link meshes (the STLs MuJoCo uses), posed per sample
    world/ghost/<link>/mesh                    the ghost arm, translucent
    world/ur5/plan                             the planned tool path of the latest plan
    world/hologram                             the goal hologram
    world/human/body, world/human/head         the worker; head carries the HMD
    world/human/head/hmd                       pinhole camera and the HMD's rendered view
    world/human/gaze                           the gaze ray
    world/human/hand_right/keypoints, /bones   the 21 tracked keypoints (empty while tracking is lost)
    world/human/arm_right                      the worker's arm, shoulder-elbow-wrist (drawn, not simulated)
    estimate/probability/<state>               P(goal..., unknown, irrational): the paper's plot
    estimate/validation/<goal>, estimate/phi   the validation vector and the rationality indicator
    estimate/state, estimate/tracking          the MAP state as text; 1 while the hand is tracked, 0 lost
    estimate/action                            the hand action (open, pre_grasp, grasp, point, stop) as text
    world/human/hand_right/pointing            the index finger's ray while the hand points
    truth/<goal>                               1 while the script heads for that goal
    robot/events, robot/goal                   the robot's event log and current goal

A replayed HMD trace (:func:`record_trace`, ``hair estimate --record``) uses the same names for what a
trace has (goals, head, gaze, hand keypoints, estimate, truth from labelled reaches), plus
``world/human/hand_right/point``, ``world/human/hand_left/point`` and ``estimate/hand``.

Per-sample values are buffered and sent with ``send_columns`` every few simulated seconds and on close
(which a Ctrl-C or a failure still reaches), so recording costs little and an interrupted run keeps
everything up to the interruption.
MuJoCo quaternions are wxyz, Rerun's xyzw: :func:`xyzw_from_wxyz` is the one conversion.
"""

from hair.record.columns import wxyz_from_xyzw, xyzw_from_wxyz
from hair.record.connect import check_reachable, grpc_url
from hair.record.entities import TIMELINE
from hair.record.recorder import POINTING_RAY_M, BodyPoses, RecordConfig, Recorder
from hair.record.trace import LiveTraceRecorder, record_trace

__all__ = ["POINTING_RAY_M", "TIMELINE", "BodyPoses", "LiveTraceRecorder", "RecordConfig", "Recorder", "check_reachable", "grpc_url",
           "record_trace", "wxyz_from_xyzw", "xyzw_from_wxyz"]
