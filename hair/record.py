"""Every Rerun call of HAIR: the recording of a run (entity tree, blueprint, batched columns).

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

from __future__ import annotations

import math
import sys
import uuid
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from hair.errors import InvalidInputError
from hair.sim.hand import BONES
from hair.sim.scene import ARM_PREFIX, GHOST_PREFIX, GOAL_PREFIX, HUMAN_PREFIX
from hair.sim.workcell import Workcell
from hair.types import UNKNOWN, Estimate

__all__ = ["TIMELINE", "LiveTraceRecorder", "RecordConfig", "Recorder", "check_reachable", "record_trace", "wxyz_from_xyzw", "xyzw_from_wxyz"]

TIMELINE = "sim_time"
_UNKNOWN_RGB, _IRRATIONAL_RGB = (120, 120, 120), (30, 30, 30)
_BONE_INDEX = np.array(BONES)  # (bones, 2) keypoint indices
_G = mujoco.mjtGeom


def xyzw_from_wxyz(q: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) -> Rerun (x, y, z, w); works on shape (4,) and (n, 4)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def wxyz_from_xyzw(q: np.ndarray) -> np.ndarray:
    """Rerun (x, y, z, w) -> MuJoCo (w, x, y, z)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


@dataclass(frozen=True)
class RecordConfig:
    """What goes into a recording.

    Attributes:
        images_hz: Rate of the HMD's rendered view [Hz]; 0 turns images off.
        image_size: (width, height) of the HMD images [px].
        flush_every_s: How much simulated time is buffered before it is sent [s]; an interrupted run
            still sends its buffer on the way out.
    """

    images_hz: float = 10.0
    image_size: tuple[int, int] = (320, 180)
    flush_every_s: float = 10.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.images_hz) and self.images_hz >= 0):
            raise InvalidInputError(f"images_hz must be >= 0, got {self.images_hz}")
        if not (np.isfinite(self.flush_every_s) and self.flush_every_s > 0):
            raise InvalidInputError(f"flush_every_s must be > 0, got {self.flush_every_s}")


def _rgb(rgba) -> list[int]:
    return [round(255 * float(c)) for c in rgba[:4]]


def _geom_archetype(m: mujoco.MjModel, g: int):
    """A Rerun shape for MuJoCo geom g in its own frame, or None for types without one."""
    t, size, color = int(m.geom_type[g]), m.geom_size[g], [_rgb(m.geom_rgba[g])]
    if t == _G.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color, fill_mode="solid")
    if t in (_G.mjGEOM_SPHERE, _G.mjGEOM_ELLIPSOID):
        half = [size[0]] * 3 if t == _G.mjGEOM_SPHERE else size
        return rr.Ellipsoids3D(half_sizes=[half], colors=color, fill_mode="solid")
    if t == _G.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color, fill_mode="solid")
    if t == _G.mjGEOM_CAPSULE:  # Rerun's capsule runs from its origin along +z
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=color)
    return None


_SHOULDER = np.array([0.0, -0.18, 1.36])  # right shoulder in the body frame (hair.sim.script.SHOULDER)
_ARM_M = 0.72  # shoulder-to-wrist length of a straight arm


_STRIP_TYPE = rr.components.LineStrip3DBatch([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]).as_arrow_array().type
"""The Arrow type of a batch of 3-D line strips, as rerun-sdk builds it."""


def _strips(strips: np.ndarray) -> pa.Array:
    """Line strips of equal length, shape (n, k, 3), as the Arrow array rerun-sdk would build from them,
    in one vectorised step (the SDK's own conversion loops over the strips in Python, which was the
    largest part of a flush: a hand's 20 bones per sample)."""
    n, k = strips.shape[:2]
    flat = pa.array(np.ascontiguousarray(strips, dtype=np.float32).reshape(-1))
    points = pa.FixedSizeListArray.from_arrays(flat, type=_STRIP_TYPE.value_type)
    return pa.ListArray.from_arrays(pa.array(np.arange(n + 1, dtype=np.int32) * k), points, type=_STRIP_TYPE)


def _hand_columns(entity: str, joints: list) -> list[tuple[str, object]]:
    """Column batches of a hand's keypoints and bones, one row per sample (none while ``joints[k]`` is
    None, i.e. the hand is not tracked): [(entity/keypoints, ...), (entity/bones, ...)]."""
    seen = [j is not None for j in joints]
    flat = np.concatenate([j for j in joints if j is not None]) if any(seen) else np.zeros((0, 3))
    bones = flat.reshape(-1, 21, 3)[:, _BONE_INDEX].reshape(-1, 2, 3)  # (tracked * bones, 2, 3)
    return [(f"{entity}/keypoints", rr.Points3D.columns(positions=flat).partition([21 if s else 0 for s in seen])),
            (f"{entity}/bones", rr.LineStrips3D.columns(strips=_strips(bones)).partition([len(BONES) if s else 0 for s in seen]))]


def _arm_strips(body_pos: np.ndarray, body_xyzw: np.ndarray, keypoints: list, left: bool = False) -> np.ndarray:
    """Shoulder, elbow, wrist polylines of the worker's right arm (or ``left``) for the recording (the rig
    itself has no arm): the elbow drops below the shoulder-wrist line so the two halves keep the arm's
    length (or the arm is straight when the hand is further). Shape (n, 3, 3); a lost hand folds the arm
    to the shoulder."""
    x, y, z, w = body_xyzw[:, 0], body_xyzw[:, 1], body_xyzw[:, 2], body_xyzw[:, 3]
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s_ = np.cos(yaw), np.sin(yaw)
    sx, sy, sz = _SHOULDER[0], -_SHOULDER[1] if left else _SHOULDER[1], _SHOULDER[2]
    shoulder = body_pos + np.stack([c * sx - s_ * sy, s_ * sx + c * sy, np.full_like(c, sz)], axis=1)
    wrist = np.array([shoulder[k] if kp is None else kp[0] for k, kp in enumerate(keypoints)])
    d = np.linalg.norm(wrist - shoulder, axis=1)
    drop = np.sqrt(np.maximum((_ARM_M / 2) ** 2 - (d / 2) ** 2, 0.0))
    elbow = 0.5 * (shoulder + wrist) - drop[:, None] * np.array([0.0, 0.0, 1.0])
    return np.stack([shoulder, elbow, wrist], axis=1)


POINTING_RAY_M = 0.5
"""Length of the drawn pointing ray [m]."""

LIVE_FLUSH_TIMEOUT_S = 10.0
"""How long closing a recording waits for a live viewer to take the rest of the stream."""

_GRPC_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


def grpc_url(target: str | int) -> str:
    """A Rerun gRPC proxy URL from a URL or a port, as the ``rerun`` CLI reads ``--connect``: a port
    expands to ``rerun+http://127.0.0.1:<port>/proxy``; a URL needs a rerun scheme and the ``/proxy`` path."""
    text = str(target).strip()
    if text.isdigit():
        port = int(text)
        if not 0 < port < 65536:
            raise InvalidInputError(f"connect port must lie in 1..65535, got {target!r}")
        return f"rerun+http://127.0.0.1:{port}/proxy"
    if not text.startswith(_GRPC_SCHEMES) or not text.rstrip("/").endswith("/proxy"):
        raise InvalidInputError(
            f"connect must be a port or a URL like rerun+http://127.0.0.1:9876/proxy (schemes {list(_GRPC_SCHEMES)}, "
            f"path /proxy), got {target!r}")
    return text


def check_reachable(url: str, timeout_s: float = 2.0) -> None:
    """Refuse a gRPC URL nothing listens at: the SDK would retry for half a minute and print errors, and
    the run would stream into nothing."""
    import socket
    from urllib.parse import urlparse

    parsed = urlparse(url.replace("rerun+", "", 1))
    host, port = parsed.hostname or "127.0.0.1", parsed.port or (443 if parsed.scheme == "https" else 80)
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as exc:
        raise InvalidInputError(f"--connect {url}: no viewer or server listens at {host}:{port} ({exc.strerror or exc}); "
                                "start one first (`rerun`, or `rerun --serve-web`), or record to a file and "
                                "`hair view` it") from None


class Recorder:
    """A recording of one run: a file, a live viewer, a remote viewer or server, or any of them at once.

    Args:
        path: Where to write the ``.rrd`` (None: no file).
        spawn: Stream to a freshly spawned Rerun viewer.
        config: Image rate and batching.
        application_id: Rerun application id.
        connect: Stream to a running viewer or ``rerun --save`` server at this gRPC URL or local port
            (see :func:`grpc_url`), e.g. the viewer on a workstation next to a real cell.
    """

    def __init__(self, path: str | Path | None = None, spawn: bool = False, config: RecordConfig | None = None,
                 application_id: str = "hair", connect: str | int | None = None) -> None:
        url = None if connect is None else grpc_url(connect)
        self.live = url or ("a spawned viewer" if spawn else None)
        self.config = config or RecordConfig()
        self.rec = rr.RecordingStream(application_id, recording_id=str(uuid.uuid4()))
        self.path = None if path is None else Path(path)
        sinks = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if spawn:
            rr.spawn(connect=False)
            sinks.append(rr.GrpcSink())
        if url is not None:
            sinks.append(rr.GrpcSink(url))
        if sinks:
            self.rec.set_sinks(*sinks)
        self._rows: list[tuple] = []  # one compact row per HMD sample, turned into columns at flush
        self._holo: list[tuple[float, np.ndarray]] = []
        self._bodies: np.ndarray | None = None
        self._mocaps: np.ndarray | None = None
        self._last_flush = 0.0
        self._state: str | None = None
        self._action: dict[str, str] = {}  # per hand, the last logged action
        self._pointing: set[str] = set()  # the hands whose pointing ray is drawn
        self._hand: str | None = None  # the active hand of a two-hand estimate
        self._two_hands = False
        self._goal: object = ()
        self._tracked: bool | None = None
        self._labels: tuple[str, ...] = ()
        self._title = ""
        self._links: list[tuple[str, int]] = []
        self._ghost: list[tuple[str, int]] = []

    # -- static ----------------------------------------------------------------------------------
    def scene(self, cell: Workcell, labels: tuple[str, ...], title: str = "") -> None:
        """Log what does not change: table, goals, meshes, camera, series styles; and the blueprint."""
        m, rec = cell.model, self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(m.ngeom):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or ""
            if body == "table" or name.startswith(GOAL_PREFIX):
                entity = f"world/table/{name}" if body == "table" else f"world/goals/{name[len(GOAL_PREFIX):]}"
                rec.log(entity, rr.Transform3D(translation=cell.data.geom_xpos[g],
                                               mat3x3=cell.data.geom_xmat[g].reshape(3, 3)), static=True)
                rec.log(entity, _geom_archetype(m, g), static=True)
            elif body == HUMAN_PREFIX + "body" or body == HUMAN_PREFIX + "head":
                entity = f"world/human/{body[len(HUMAN_PREFIX):]}/{name[len(HUMAN_PREFIX):]}"
                arch = _geom_archetype(m, g)
                if arch is not None:
                    rec.log(entity, rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw_from_wxyz(m.geom_quat[g])), static=True)
                    rec.log(entity, arch, static=True)
        self._links = self._log_meshes(cell, ARM_PREFIX, "world/ur5", alpha=1.0)
        self._ghost = self._log_meshes(cell, GHOST_PREFIX, "world/ghost", alpha=0.3)
        # Static style only: static strips would hide the per-sample ones.
        self._two_hands = cell.left_hand
        for side in ("right", "left") if cell.left_hand else ("right",):
            rec.log(f"world/human/arm_{side}", rr.LineStrips3D.from_fields(colors=[[64, 102, 140]], radii=[0.035]), static=True)
        if self._ghost:
            rec.log("world/hologram", rr.Ellipsoids3D(half_sizes=[[0.045] * 3], colors=[[80, 240, 255, 90]], fill_mode="solid"), static=True)
        cam = cell.id("camera", HUMAN_PREFIX + "hmd")
        w, h = self.config.image_size
        rec.log("world/human/head/hmd", rr.Pinhole(fov_y=float(np.radians(m.cam_fovy[cam])), aspect_ratio=w / h,
                                                   camera_xyz=rr.ViewCoordinates.FLU, image_plane_distance=0.15), static=True)
        self._labels = labels
        goal_colours = {o.name: _rgb(o.rgba) for o in cell.layout.objects}
        for label in labels:
            colour = goal_colours.get(label, _UNKNOWN_RGB if label == UNKNOWN else _IRRATIONAL_RGB)
            rec.log(f"estimate/probability/{label}", rr.SeriesLines(colors=[colour], names=[label], widths=[2.0]), static=True)
            if label in goal_colours:
                rec.log(f"truth/{label}", rr.SeriesLines(colors=[colour], names=[f"truth: {label}"]), static=True)
                rec.log(f"estimate/validation/{label}", rr.SeriesLines(colors=[colour], names=[f"v {label}"]), static=True)
        self._title = title
        rec.send_blueprint(self.blueprint(title, two_hands=cell.left_hand))

    def _log_meshes(self, cell: Workcell, prefix: str, root: str, alpha: float) -> list[tuple[str, int]]:
        """Asset3D per link from the STL files the MuJoCo model loaded; returns (entity, body id)."""
        m, out = cell.model, []
        assets = Path(__file__).resolve().parents[1] / "robots" / "ur5" / "assets"
        for b in range(m.nbody):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or ""
            if not name.startswith(prefix):
                continue
            meshes = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and m.geom_type[g] == _G.mjGEOM_MESH
                      and (prefix == GHOST_PREFIX or m.geom_group[g] == 2)]
            if not meshes:
                continue
            entity = f"{root}/{name[len(prefix):]}"
            for g in meshes:
                mesh = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MESH, int(m.geom_dataid[g]))
                stl = assets / f"{mesh[len(ARM_PREFIX):]}.stl"
                colour = _rgb(m.geom_rgba[g])
                colour[3] = int(255 * alpha)
                self.rec.log(f"{entity}/mesh", rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw_from_wxyz(m.geom_quat[g])), static=True)
                self.rec.log(f"{entity}/mesh", rr.Asset3D(path=stl, albedo_factor=colour), static=True)
            out.append((entity, b))
        return out

    @staticmethod
    def blueprint(title: str = "", survey: bool = False, two_hands: bool = False) -> rrb.Blueprint:
        """The 3-D view, the HMD's view, the probability plot and the event log on one screen; with
        ``survey``, the HMD's survey (cloud, arm fits, depth frames) in a tab beside the workcell; with
        ``two_hands``, the active hand and the left hand's action beside the estimate."""
        texts = [rrb.TextDocumentView(origin="estimate/state", name="goal estimate"),
                 rrb.TextDocumentView(origin="estimate/action", name="hand action")]
        if two_hands:
            texts[1:1] = [rrb.TextDocumentView(origin="estimate/hand", name="hand")]
            texts.append(rrb.TextDocumentView(origin="estimate/left_action", name="left hand action"))
        workcell = rrb.Spatial3DView(origin="world", name=title or "workcell",
                                     contents=["+ $origin/**", "- /world/survey/**"])
        if survey:
            workcell = rrb.Tabs(workcell, rrb.Spatial3DView(
                origin="world", name="survey", contents=["+ /world/survey/**", "+ /world/table/**", "+ /world/goals/**"]))
        return rrb.Blueprint(
            rrb.Horizontal(
                workcell,
                rrb.Vertical(
                    rrb.Spatial2DView(origin="world/human/head/hmd", name="HMD view"),
                    rrb.TimeSeriesView(origin="estimate/probability", name="P(goal)"),
                    rrb.TimeSeriesView(origin="truth", name="ground truth"),
                    rrb.TextLogView(origin="robot/events", name="robot events"),
                    rrb.Horizontal(*texts),
                    row_shares=[3, 3, 1, 2, 1],
                ),
                column_shares=[3, 2],
            ),
            collapse_panels=True,
        )

    # -- per sample ------------------------------------------------------------------------------
    def frame(self, t: float, cell: Workcell, head: np.ndarray, forward: np.ndarray, keypoints: np.ndarray | None,
              estimate: Estimate, truth: str | None, left_keypoints: np.ndarray | None = None) -> None:
        """Buffer one HMD sample: worker, arm, estimate and ground truth (one compact row; the columns are
        built at :meth:`flush`)."""
        d = cell.data
        if self._bodies is None:
            self._bodies = np.array([b for _, b in self._links] + [cell.id("body", HUMAN_PREFIX + p) for p in ("body", "head")], dtype=int)
            self._mocaps = np.array([cell.model.body_mocapid[b] for _, b in self._ghost], dtype=int)
        tracked = keypoints is not None
        ghost = (d.mocap_pos[self._mocaps], d.mocap_quat[self._mocaps]) if self._ghost else (None, None)
        self._rows.append((t, d.xpos[self._bodies], d.xquat[self._bodies], *ghost, head, forward, keypoints,
                           estimate.probs, estimate.validation, estimate.phi, truth, left_keypoints))
        if tracked != self._tracked:
            if self._tracked is not None:
                self.event(t, "hand tracking regained" if tracked else "hand tracking lost", "WARN")
            self._tracked = tracked
        if estimate.state != self._state:
            self._state = estimate.state
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log("estimate/state", rr.TextDocument(estimate.state))
        if estimate.hand is not None and estimate.hand != self._hand:
            self._hand = estimate.hand
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log("estimate/hand", rr.TextDocument(estimate.hand))
        if t - self._last_flush >= self.config.flush_every_s:
            self.flush()
            self._last_flush = t

    def action(self, t: float, label: str, ray: np.ndarray | None = None, hand: str = "right") -> None:
        """A hand's action (``estimate/action``, the left hand's ``estimate/left_action``), logged when it
        changes, and its pointing ray while it points (drawn half a metre along the index finger;
        cleared when the pointing ends)."""
        if label != self._action.get(hand):
            self._action[hand] = label
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log("estimate/action" if hand == "right" else "estimate/left_action", rr.TextDocument(label))
        entity = f"world/human/hand_{hand}/pointing"
        if ray is not None:
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log(entity, rr.LineStrips3D([[ray[0], ray[0] + POINTING_RAY_M * ray[1]]], colors=[[255, 200, 40]],
                                                 radii=[0.004]))
            self._pointing.add(hand)
        elif hand in self._pointing:
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log(entity, rr.Clear(recursive=False))
            self._pointing.discard(hand)

    def robot(self, t: float, goal: str | None, hologram: np.ndarray | None) -> None:
        """Buffer the robot's side of a sample: the hologram and the current goal."""
        self._holo.append((t, np.array([0.0, 0.0, -1.0]) if hologram is None else hologram))
        if goal != self._goal:
            self._goal = goal
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log("robot/goal", rr.TextDocument(goal or "none"))

    def plan(self, t: float, tool_path: np.ndarray) -> None:
        """The tool path of a new plan [m], shape (n, 3)."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("world/ur5/plan", rr.LineStrips3D([tool_path], colors=[[255, 170, 0]], radii=[0.004]))

    def referencing(self, cloud: np.ndarray, model: np.ndarray, guess: np.ndarray, T_cloud_base: np.ndarray,
                    colours: np.ndarray | None = None, max_points: int = 40000) -> None:
        """A referencing (static, under ``world/survey``): the cloud (in its own colours, else grey), the
        arm model (base frame) at the user's guess and where the registration put it."""
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        keep = slice(None) if len(cloud) <= max_points else np.linspace(0, len(cloud) - 1, max_points).astype(int)
        colour = [[160, 160, 160]] if colours is None else colours[keep]
        rec.log("world/survey/cloud", rr.Points3D(cloud[keep], colors=colour, radii=[0.003]), static=True)
        model = model[:: max(1, len(model) // 5000)]
        for name, T, c in (("arm_guess", guess, [255, 140, 0]), ("arm_referenced", T_cloud_base, [40, 220, 90])):
            rec.log(f"world/survey/{name}", rr.Points3D(model @ T[:3, :3].T + T[:3, 3], colors=[c], radii=[0.002]), static=True)

    def survey(self, survey) -> None:
        """The HMD's survey (static, under ``world/survey``): :meth:`referencing`, the depth camera's
        RGB-D frames where it took them, and the detected goal points."""
        rec = self.rec
        rec.send_blueprint(self.blueprint(self._title, survey=True, two_hands=self._two_hands))
        self.referencing(survey.cloud, survey.model, survey.guess, survey.T_world_base, survey.colours)
        for k, f in enumerate(survey.frames):  # the depth camera's frames where it took them
            entity = f"world/survey/depth_camera_{k}"
            rec.log(entity, rr.Transform3D(translation=f.T_world_camera[:3, 3], mat3x3=f.T_world_camera[:3, :3]), static=True)
            i = f.intrinsics
            rec.log(entity, rr.Pinhole(focal_length=[i.fx, i.fy], principal_point=[i.cx, i.cy], width=i.width,
                                       height=i.height, camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=0.1), static=True)
            rec.log(f"{entity}/rgb", rr.Image(f.rgb).compress(jpeg_quality=85), static=True)
            rec.log(f"{entity}/depth", rr.DepthImage(f.depth.astype(np.float32), meter=1.0), static=True)
        rec.log("world/survey/goals", rr.Points3D([g.position for g in survey.goals], labels=[g.id for g in survey.goals],
                                                  colors=[[255, 255, 0]], radii=[0.008]), static=True)
        dt, dr = survey.base_error
        self.event(0.0, f"survey: referenced the arm to {dt * 1000:.1f} mm / {math.degrees(dr):.2f} deg "
                        f"(fitness {survey.referencing.fitness:.2f}); detected {len(survey.goals)} goals")

    def event(self, t: float, text: str, level: str = "INFO") -> None:
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("robot/events", rr.TextLog(text, level=level))

    def image(self, t: float, rgb: np.ndarray) -> None:
        """The HMD's rendered view at time t (JPEG-compressed)."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("world/human/head/hmd", rr.Image(rgb).compress(jpeg_quality=85))

    # -- sending ---------------------------------------------------------------------------------
    def _send(self, entity: str, t, columns) -> None:
        """``t``: an array of times [s] or a ready TimeColumn (shared by the entities of one flush)."""
        index = t if isinstance(t, rr.TimeColumn) else rr.TimeColumn(TIMELINE, duration=t)
        self.rec.send_columns(entity, indexes=[index], columns=columns)

    def flush(self) -> None:
        """Send everything buffered as columns, one call per entity."""
        rows, self._rows = self._rows, []
        if rows:
            t = rr.TimeColumn(TIMELINE, duration=np.array([r[0] for r in rows]))
            pos = np.array([r[1] for r in rows])  # (n, bodies, 3)
            quat = xyzw_from_wxyz(np.array([r[2] for r in rows]))
            names = [e for e, _ in self._links] + ["world/human/body", "world/human/head"]
            for k, entity in enumerate(names):
                self._send(entity, t, rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k]))
            if self._ghost:
                gpos, gquat = np.array([r[3] for r in rows]), xyzw_from_wxyz(np.array([r[4] for r in rows]))
                for k, (entity, _) in enumerate(self._ghost):
                    self._send(entity, t, rr.Transform3D.columns(translation=gpos[:, k], quaternion=gquat[:, k]))
            head = np.array([r[5] for r in rows])
            gaze = np.stack([head, head + 1.5 * np.array([r[6] for r in rows])], axis=1)  # (n, 2, 3)
            self._send("world/human/gaze", t, rr.LineStrips3D.columns(strips=_strips(gaze)).partition([1] * len(rows)))
            seen = [r[7] is not None for r in rows]
            for entity, columns in _hand_columns("world/human/hand_right", [r[7] for r in rows]):
                self._send(entity, t, columns)
            self._send("estimate/tracking", t, rr.Scalars.columns(scalars=np.array(seen, dtype=float)))
            body_pos = pos[:, len(self._links)]
            body_rot = quat[:, len(self._links)]
            arms = _arm_strips(body_pos, body_rot, [r[7] for r in rows])
            self._send("world/human/arm_right", t, rr.LineStrips3D.columns(strips=_strips(arms)).partition([1] * len(rows)))
            if self._two_hands:
                for entity, columns in _hand_columns("world/human/hand_left", [r[12] for r in rows]):
                    self._send(entity, t, columns)
                arms = _arm_strips(body_pos, body_rot, [r[12] for r in rows], left=True)
                self._send("world/human/arm_left", t, rr.LineStrips3D.columns(strips=_strips(arms)).partition([1] * len(rows)))
            probs = np.array([r[8] for r in rows])
            for k, label in enumerate(self._labels):
                self._send(f"estimate/probability/{label}", t, rr.Scalars.columns(scalars=probs[:, k]))
            goals = self._labels[:-2]
            if goals:
                val = np.array([r[9] for r in rows])
                for k, goal in enumerate(goals):
                    self._send(f"estimate/validation/{goal}", t, rr.Scalars.columns(scalars=val[:, k]))
                    self._send(f"truth/{goal}", t, rr.Scalars.columns(scalars=np.array([r[11] == goal for r in rows], dtype=float)))
            self._send("estimate/phi", t, rr.Scalars.columns(scalars=np.array([r[10] for r in rows])))
        holo, self._holo = self._holo, []
        if holo:
            self._send("world/hologram", np.array([h[0] for h in holo]), rr.Transform3D.columns(translation=np.array([h[1] for h in holo])))

    def close(self) -> None:
        """Send what is buffered and close the sinks. A live stream nobody takes (no viewer at the
        address) is given up after ``LIVE_FLUSH_TIMEOUT_S`` with a warning; the file is unaffected."""
        self.flush()
        try:
            self.rec.flush(timeout_sec=LIVE_FLUSH_TIMEOUT_S if self.live else 1e38)
        except Exception as exc:  # noqa: BLE001 - the SDK raises a plain error on timeout
            print(f"hair: warning: the live stream to {self.live} was not taken within {LIVE_FLUSH_TIMEOUT_S:g} s "
                  f"(is a viewer listening?); dropped it ({exc})", file=sys.stderr)
        self.rec.disconnect()


# -- recorded traces -------------------------------------------------------------------------------
_PALETTE = ((46, 160, 44), (214, 39, 40), (31, 119, 180), (255, 127, 14), (148, 103, 189), (140, 86, 75),
            (227, 119, 194), (188, 189, 34), (23, 190, 207))
"""Goal colours of a trace recording (a trace's goals have no colours of their own)."""


def record_trace(path: str | Path, goals, observations, estimates, actions=None, reaches=None, title: str = "",
                 left_actions=None) -> Path:
    """A recording of a replayed HMD trace (``hair estimate --record``): what the HMD saw and what the
    estimator made of it, on the run recordings' timeline (the trace's clock) and entity names, so the
    viewer and ``hair plot`` read it alike.

    Entities: ``world/goals/<goal>`` (points), ``world/human/head`` and ``world/human/gaze`` (the HMD
    position and forward axis), ``world/human/hand_right/point`` and ``.../hand_left/point`` (the hand
    points), ``world/human/hand_right/keypoints`` and ``/bones`` (with the 21 joints; ``hand_left``
    alike), ``estimate/probability/<state>``, ``estimate/state``, ``estimate/hand`` (two-hand
    estimates), ``estimate/action``, ``estimate/left_action`` and ``estimate/tracking``, and
    ``truth/<goal>`` from labelled ``reaches`` (1 during a reach to that goal).
    """
    counts = {"estimates": estimates, "actions": actions, "left actions": left_actions}
    if any(v is not None and len(v) != len(observations) for v in counts.values()):
        raise InvalidInputError(f"record_trace needs one estimate (and action) per observation, got "
                                f"{len(observations)} observations, "
                                + ", ".join(f"{len(v)} {k}" for k, v in counts.items() if v is not None))
    labels = estimates[0].labels if estimates else (*(g.id for g in goals), UNKNOWN, "irrational")
    rec, colours = _trace_stream(path, goals, labels, title)
    if observations:
        _trace_columns(rec, labels, observations, estimates, actions, left_actions, {})
        if reaches:
            t = rr.TimeColumn(TIMELINE, duration=np.array([o.t for o in observations]))
            times = np.array([o.t for o in observations])
            for goal in colours:
                inside = np.zeros(times.size)
                for r in reaches:
                    if r.goal == goal:
                        inside[(times >= r.t_start) & (times <= r.t_end)] = 1.0
                rec.send_columns(f"truth/{goal}", indexes=[t], columns=rr.Scalars.columns(scalars=inside))
    rec.flush(timeout_sec=1e38)
    rec.disconnect()
    return Path(path)


class LiveTraceRecorder:
    """:func:`record_trace` as a live stream arrives: the samples go to the file every ``batch`` samples
    (and on :meth:`close`), so a stream that is killed keeps its recording up to the last batch
    (``hair estimate - --record``). Same entities and blueprint as :func:`record_trace`."""

    def __init__(self, path: str | Path, goals, labels, title: str = "live stream", batch: int = 30) -> None:
        self.path = Path(path)
        self._labels = tuple(labels)
        self._rec, _ = _trace_stream(self.path, goals, self._labels, title)
        self._batch = max(int(batch), 1)
        self._pending: list[tuple] = []
        self._last_text: dict[str, str | None] = {}
        self.samples = 0

    def add(self, observation, estimate, action=None, left_action=None) -> None:
        """One sample: what the HMD saw, the estimate and the hand actions (None: no classifier)."""
        self._pending.append((observation, estimate, action, left_action))
        self.samples += 1
        if len(self._pending) >= self._batch:
            self._send()

    def _send(self) -> None:
        if not self._pending:
            return
        obs, est, act, left = (list(x) for x in zip(*self._pending))
        self._pending = []
        _trace_columns(self._rec, self._labels, obs, est, None if act[0] is None else act,
                       None if left[0] is None else left, self._last_text)
        self._rec.flush(timeout_sec=10.0)

    def close(self) -> Path:
        self._send()
        self._rec.flush(timeout_sec=1e38)
        self._rec.disconnect()
        return self.path


def _trace_stream(path: str | Path, goals, labels, title: str):
    """A recording stream to ``path`` with a trace recording's static part (goals, series styles, the
    blueprint); returns it and the goals' colours."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("hair", recording_id=str(uuid.uuid4()))
    rec.set_sinks(rr.FileSink(str(path)))
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    colours = {g.id: _PALETTE[k % len(_PALETTE)] for k, g in enumerate(goals)}
    for g in goals:
        rec.log(f"world/goals/{g.id}", rr.Points3D([g.position], radii=[0.03], colors=[colours[g.id]], labels=[g.id]),
                static=True)
    for label in labels:
        colour = colours.get(label, _UNKNOWN_RGB if label == UNKNOWN else _IRRATIONAL_RGB)
        rec.log(f"estimate/probability/{label}", rr.SeriesLines(colors=[colour], names=[label], widths=[2.0]), static=True)
        if label in colours:
            rec.log(f"truth/{label}", rr.SeriesLines(colors=[colour], names=[f"truth: {label}"]), static=True)
    rec.log("world/human/hand_right/point", rr.Points3D.from_fields(colors=[[255, 170, 60]], radii=[0.015]), static=True)
    rec.log("world/human/hand_left/point", rr.Points3D.from_fields(colors=[[60, 170, 255]], radii=[0.015]), static=True)
    rec.send_blueprint(rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name=title or "trace"),
            rrb.Vertical(rrb.TimeSeriesView(origin="estimate/probability", name="P(goal)"),
                         rrb.TimeSeriesView(origin="truth", name="labelled reaches"),
                         rrb.Horizontal(rrb.TextDocumentView(origin="estimate/state", name="goal estimate"),
                                        rrb.TextDocumentView(origin="estimate/hand", name="hand"),
                                        rrb.TextDocumentView(origin="estimate/action", name="hand action"),
                                        rrb.TextDocumentView(origin="estimate/left_action", name="left hand action")),
                         row_shares=[3, 1, 1]),
            column_shares=[3, 2]),
        collapse_panels=True))
    return rec, colours


def _trace_columns(rec, labels, observations, estimates, actions, left_actions, last_text: dict) -> None:
    """Send one stretch of a trace recording as columns (``last_text``: the last text per text entity,
    carried from stretch to stretch so that a text is logged only when it changes)."""
    t = rr.TimeColumn(TIMELINE, duration=np.array([o.t for o in observations]))

    def points(entity: str, values: list) -> None:  # one point per sample that has one, none else
        flat = np.array([v for v in values if v is not None], dtype=float).reshape(-1, 3)
        rec.send_columns(entity, indexes=[t], columns=rr.Points3D.columns(positions=flat).partition(
            [0 if v is None else 1 for v in values]))

    points("world/human/head", [o.head for o in observations])
    points("world/human/hand_right/point", [o.hand for o in observations])
    if any(o.left_hand is not None for o in observations):
        points("world/human/hand_left/point", [o.left_hand for o in observations])
    rays = [None if o.head is None else np.stack([o.head, o.head + 1.5 * o.gaze]) for o in observations]
    strips = np.array([r for r in rays if r is not None], dtype=float).reshape(-1, 2, 3)
    rec.send_columns("world/human/gaze", indexes=[t], columns=rr.LineStrips3D.columns(strips=_strips(strips)).partition(
        [0 if r is None else 1 for r in rays]))
    for side, joints in (("right", [o.keypoints for o in observations]),
                         ("left", [o.left_keypoints for o in observations])):
        if any(j is not None for j in joints):
            for entity, columns in _hand_columns(f"world/human/hand_{side}", joints):
                rec.send_columns(entity, indexes=[t], columns=columns)
    rec.send_columns("estimate/tracking", indexes=[t], columns=rr.Scalars.columns(
        scalars=np.array([o.hand is not None for o in observations], dtype=float)))
    if estimates:
        probs = np.array([e.probs for e in estimates])
        for k, label in enumerate(labels):
            rec.send_columns(f"estimate/probability/{label}", indexes=[t], columns=rr.Scalars.columns(scalars=probs[:, k]))
    for entity, texts in (("estimate/state", [e.state for e in estimates]),
                          ("estimate/hand", [e.hand for e in estimates]),
                          ("estimate/action", [] if actions is None else [a.label for a in actions]),
                          ("estimate/left_action", [] if left_actions is None else [a.label for a in left_actions])):
        last = last_text.get(entity)
        for o, text in zip(observations, texts):
            if text is not None and text != last:
                rec.set_time(TIMELINE, duration=o.t)
                rec.log(entity, rr.TextDocument(text))
                last = text
        last_text[entity] = last
