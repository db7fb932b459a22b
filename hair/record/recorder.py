"""The recording of a run: the workcell's meshes, the worker, the estimate and the robot, batched into
columns (see :mod:`hair.record`)."""

from __future__ import annotations

import math
import sys
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np
import rerun as rr

from hair.errors import InvalidInputError
from hair.paths import data_dir
from hair.record import entities as E
from hair.record.blueprint import blueprint
from hair.record.columns import (
    _IRRATIONAL_RGB,
    _UNKNOWN_RGB,
    _hand_columns,
    _strips,
    xyzw_from_wxyz,
)
from hair.record.connect import LIVE_FLUSH_TIMEOUT_S, grpc_url
from hair.record.entities import TIMELINE
from hair.record.shapes import arm_strips, geom_archetype, rgb
from hair.sim.scene import ARM_PREFIX, GHOST_PREFIX, GOAL_PREFIX, HUMAN_PREFIX
from hair.sim.workcell import Workcell
from hair.types import HANDS, UNKNOWN, Estimate

_G = mujoco.mjtGeom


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


POINTING_RAY_M = 0.5
"""Length of the drawn pointing ray [m]."""


class BodyPoses(NamedTuple):
    """The poses of one sample the recorder draws: positions (n, 3) [m] and wxyz quaternions (n, 4) of the
    arm's links, the worker's body and head, in :attr:`Recorder.pose_entities` order; and of the ghost's
    links (None without a ghost)."""

    pos: np.ndarray
    quat: np.ndarray
    ghost_pos: np.ndarray | None = None
    ghost_quat: np.ndarray | None = None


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
        self._safety: list[tuple] = []  # t, d, S_p, margin, scale, worker point, arm point
        self._bodies: np.ndarray | None = None
        self._mocaps: np.ndarray | None = None
        self._last_flush = 0.0
        self._state: str | None = None
        self._action: dict[str, str] = {}  # per hand, the last logged action
        self._pointing: set[str] = set()  # the hands whose pointing ray is drawn
        self._hand: str | None = None  # the active hand of a two-hand estimate
        self._hands: tuple[str, ...] = HANDS[:1]
        self._goal: object = ()
        self._tracked: bool | None = None
        self._labels: tuple[str, ...] = ()
        self._title = ""
        self._with_safety = False
        self._links: list[tuple[str, int]] = []
        self._ghost: list[tuple[str, int]] = []

    # -- static ----------------------------------------------------------------------------------
    def scene(self, cell: Workcell, labels: tuple[str, ...], title: str = "", safety: bool = False) -> None:
        """Log what does not change: table, goals, meshes, camera, series styles; and the blueprint (with
        ``safety``, the safety layer's plots)."""
        m, rec = cell.model, self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(m.ngeom):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or ""
            if body == "table" or name.startswith(GOAL_PREFIX):
                entity = f"world/table/{name}" if body == "table" else E.goal(name[len(GOAL_PREFIX):])
                rec.log(entity, rr.Transform3D(translation=cell.data.geom_xpos[g],
                                               mat3x3=cell.data.geom_xmat[g].reshape(3, 3)), static=True)
                rec.log(entity, geom_archetype(m, g), static=True)
            elif body == HUMAN_PREFIX + "body" or body == HUMAN_PREFIX + "head":
                entity = f"world/human/{body[len(HUMAN_PREFIX):]}/{name[len(HUMAN_PREFIX):]}"
                arch = geom_archetype(m, g)
                if arch is not None:
                    rec.log(entity, rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw_from_wxyz(m.geom_quat[g])), static=True)
                    rec.log(entity, arch, static=True)
        self._links = self._log_meshes(cell, ARM_PREFIX, "world/ur5", alpha=1.0)
        self._ghost = self._log_meshes(cell, GHOST_PREFIX, E.GHOST, alpha=0.3)
        # Static style only: static strips would hide the per-sample ones.
        self._hands = HANDS if cell.left_hand else HANDS[:1]
        for side in self._hands:
            rec.log(E.arm(side), rr.LineStrips3D.from_fields(colors=[[64, 102, 140]], radii=[0.035]), static=True)
        if self._ghost:
            rec.log(E.HOLOGRAM, rr.Ellipsoids3D(half_sizes=[[0.045] * 3], colors=[[80, 240, 255, 90]], fill_mode="solid"), static=True)
        cam = cell.id("camera", HUMAN_PREFIX + "hmd")
        w, h = self.config.image_size
        rec.log(E.HMD, rr.Pinhole(fov_y=float(np.radians(m.cam_fovy[cam])), aspect_ratio=w / h,
                                                   camera_xyz=rr.ViewCoordinates.FLU, image_plane_distance=0.15), static=True)
        self._labels = labels
        goal_colours = {o.name: rgb(o.rgba) for o in cell.layout.objects}
        for label in labels:
            colour = goal_colours.get(label, _UNKNOWN_RGB if label == UNKNOWN else _IRRATIONAL_RGB)
            rec.log(E.under(E.PROBABILITY, label), rr.SeriesLines(colors=[colour], names=[label], widths=[2.0]), static=True)
            if label in goal_colours:
                rec.log(E.under(E.TRUTH, label), rr.SeriesLines(colors=[colour], names=[f"truth: {label}"]), static=True)
                rec.log(E.under(E.VALIDATION, label), rr.SeriesLines(colors=[colour], names=[f"v {label}"]), static=True)
        self._title = title
        self._with_safety = safety
        if safety:
            styles = {"d": ([60, 160, 255], "d"), "S_p": ([255, 150, 40], "S_p"), "margin": ([220, 50, 50], "d - S_p"),
                      "scale": ([120, 200, 90], "speed scale")}
            for name, (colour, label) in styles.items():
                rec.log(E.under(E.SAFETY, name), rr.SeriesLines(colors=[colour], names=[label], widths=[2.0]), static=True)
            rec.log(E.SAFETY_PAIR, rr.LineStrips3D.from_fields(colors=[[230, 40, 40]], radii=[0.004]), static=True)
        rec.send_blueprint(blueprint(title, two_hands=cell.left_hand, safety=safety))

    def _log_meshes(self, cell: Workcell, prefix: str, root: str, alpha: float) -> list[tuple[str, int]]:
        """Asset3D per link from the STL files the MuJoCo model loaded; returns (entity, body id)."""
        m, out = cell.model, []
        assets = data_dir("robots") / "ur5" / "assets"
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
                colour = rgb(m.geom_rgba[g])
                colour[3] = int(255 * alpha)
                self.rec.log(f"{entity}/mesh", rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw_from_wxyz(m.geom_quat[g])), static=True)
                self.rec.log(f"{entity}/mesh", rr.Asset3D(path=stl, albedo_factor=colour), static=True)
            out.append((entity, b))
        return out

    # -- per sample ------------------------------------------------------------------------------
    @property
    def pose_entities(self) -> tuple[list[str], list[str]]:
        """The entities whose poses :meth:`frame` takes, in :class:`BodyPoses` order: the arm's links, then
        the worker's body and head; and the ghost's links. (:meth:`scene` sets them from the cell.)"""
        return [e for e, _ in self._links] + ["world/human/body", E.HEAD], [e for e, _ in self._ghost]

    def poses(self, cell: Workcell) -> BodyPoses:
        """The poses :meth:`frame` draws, read from a simulated cell. A real cell makes its own
        :class:`BodyPoses` (e.g. the arm's links from its joint angles), in :attr:`pose_entities` order."""
        d = cell.data
        if self._bodies is None:
            self._bodies = np.array([b for _, b in self._links] + [cell.id("body", HUMAN_PREFIX + p) for p in ("body", "head")], dtype=int)
            self._mocaps = np.array([cell.model.body_mocapid[b] for _, b in self._ghost], dtype=int)
        if not self._ghost:
            return BodyPoses(d.xpos[self._bodies], d.xquat[self._bodies])
        return BodyPoses(d.xpos[self._bodies], d.xquat[self._bodies], d.mocap_pos[self._mocaps], d.mocap_quat[self._mocaps])

    def frame(self, t: float, poses: BodyPoses, head: np.ndarray, forward: np.ndarray,
              keypoints: Mapping[str, np.ndarray | None], estimate: Estimate, truth: str | None) -> None:
        """Buffer one HMD sample: the bodies' poses (:meth:`poses`), the HMD, the hands' 21 joints by hand
        (None while a hand is not tracked), the estimate and the ground truth (one compact row; the
        columns are built at :meth:`flush`)."""
        tracked = keypoints.get("right") is not None
        ghost = (np.array(poses.ghost_pos), np.array(poses.ghost_quat)) if self._ghost else (None, None)
        self._rows.append((t, np.array(poses.pos), np.array(poses.quat), *ghost, head, forward, keypoints,
                           estimate.probs, estimate.validation, estimate.phi, truth))
        if tracked != self._tracked:
            if self._tracked is not None:
                self.event(t, "hand tracking regained" if tracked else "hand tracking lost", "WARN")
            self._tracked = tracked
        if estimate.state != self._state:
            self._state = estimate.state
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log(E.STATE, rr.TextDocument(estimate.state))
        if estimate.hand is not None and estimate.hand != self._hand:
            self._hand = estimate.hand
            self.rec.set_time(TIMELINE, duration=t)
            self.rec.log(E.HAND, rr.TextDocument(estimate.hand))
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
            self.rec.log(E.action(hand), rr.TextDocument(label))
        entity = f"{E.hand(hand)}/pointing"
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
            self.rec.log(E.ROBOT_GOAL, rr.TextDocument(goal or "none"))

    def safety(self, t: float, separation, scale: float) -> None:
        """Buffer the safety layer's view of a sample (a :class:`hair.robot.safety.Separation`)."""
        self._safety.append((t, separation.d, separation.protective, separation.margin, scale,
                             separation.human_point, separation.arm_point))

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
        rec.send_blueprint(blueprint(self._title, survey=True, two_hands=len(self._hands) > 1, safety=self._with_safety))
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
        self.rec.log(E.ROBOT_EVENTS, rr.TextLog(text, level=level))

    def image(self, t: float, rgb: np.ndarray) -> None:
        """The HMD's rendered view at time t (JPEG-compressed)."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(E.HMD, rr.Image(rgb).compress(jpeg_quality=85))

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
            self._flush_bodies(rows, t)
            self._flush_estimates(rows, t)
        safety, self._safety = self._safety, []
        if safety:
            ts = np.array([r[0] for r in safety])
            for k, name in enumerate(E.SAFETY_SERIES):
                self._send(E.under(E.SAFETY, name), ts, rr.Scalars.columns(scalars=np.array([r[1 + k] for r in safety])))
            pairs = np.array([[r[5], r[6]] for r in safety])  # (n, 2, 3)
            self._send(E.SAFETY_PAIR, ts, rr.LineStrips3D.columns(strips=_strips(pairs)).partition([1] * len(safety)))
        holo, self._holo = self._holo, []
        if holo:
            self._send(E.HOLOGRAM, np.array([h[0] for h in holo]), rr.Transform3D.columns(translation=np.array([h[1] for h in holo])))

    def _flush_bodies(self, rows: list, t: rr.TimeColumn) -> None:
        """The buffered frames' poses: the arm's links, the ghost, the worker's body, head, gaze, hands."""
        pos = np.array([r[1] for r in rows])  # (n, bodies, 3)
        quat = xyzw_from_wxyz(np.array([r[2] for r in rows]))
        names = [e for e, _ in self._links] + ["world/human/body", E.HEAD]
        for k, entity in enumerate(names):
            self._send(entity, t, rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k]))
        if self._ghost:
            gpos, gquat = np.array([r[3] for r in rows]), xyzw_from_wxyz(np.array([r[4] for r in rows]))
            for k, (entity, _) in enumerate(self._ghost):
                self._send(entity, t, rr.Transform3D.columns(translation=gpos[:, k], quaternion=gquat[:, k]))
        head = np.array([r[5] for r in rows])
        gaze = np.stack([head, head + 1.5 * np.array([r[6] for r in rows])], axis=1)  # (n, 2, 3)
        self._send(E.GAZE, t, rr.LineStrips3D.columns(strips=_strips(gaze)).partition([1] * len(rows)))
        seen = [r[7].get("right") is not None for r in rows]
        self._send(E.TRACKING, t, rr.Scalars.columns(scalars=np.array(seen, dtype=float)))
        body_pos = pos[:, len(self._links)]
        body_rot = quat[:, len(self._links)]
        for hand in self._hands:
            joints = [r[7].get(hand) for r in rows]
            for entity, columns in _hand_columns(E.hand(hand), joints):
                self._send(entity, t, columns)
            arms = arm_strips(body_pos, body_rot, joints, left=hand == "left")
            self._send(E.arm(hand), t, rr.LineStrips3D.columns(strips=_strips(arms)).partition([1] * len(rows)))

    def _flush_estimates(self, rows: list, t: rr.TimeColumn) -> None:
        """The buffered frames' estimates: probabilities, validation, the truth, φ."""
        probs = np.array([r[8] for r in rows])
        for k, label in enumerate(self._labels):
            self._send(E.under(E.PROBABILITY, label), t, rr.Scalars.columns(scalars=probs[:, k]))
        goals = self._labels[:-2]
        if goals:
            val = np.array([r[9] for r in rows])
            for k, goal in enumerate(goals):
                self._send(E.under(E.VALIDATION, goal), t, rr.Scalars.columns(scalars=val[:, k]))
                self._send(E.under(E.TRUTH, goal), t, rr.Scalars.columns(scalars=np.array([r[11] == goal for r in rows], dtype=float)))
        self._send(E.PHI, t, rr.Scalars.columns(scalars=np.array([r[10] for r in rows])))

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
