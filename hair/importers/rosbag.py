"""ROS 1 and ROS 2 bags (how HMD-and-robot labs record; the paper's set-up streams the HMD through ROS)
as :class:`Motion`, read with the pure-Python ``rosbags`` package.

A source names where one body part's pose comes from:
- ``/topic``: a ``geometry_msgs/PoseStamped``, ``PoseWithCovarianceStamped`` or ``TransformStamped`` topic;
- ``/topic[i]``: pose ``i`` of a ``geometry_msgs/PoseArray`` topic;
- ``tf:FRAME``: the transforms to child frame ``FRAME`` on ``/tf`` (and ``/tf_static``), taken as given
  in their parent frame (the recording's world frame; no chain is resolved).

Times are the headers' stamps (the bag's receive time where a stamp is zero). The head's samples set the
timeline (the right hand's without a head); the other parts are interpolated onto it and count as lost
where their nearest messages are more than ``max_gap_s`` apart. The HMD's forward axis is ``forward`` in
the head's frame, by default +x (ROS REP 103: x forward).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hair.errors import TraceFormatError
from hair.importers.motion import Motion

__all__ = ["read_rosbag"]

_SOURCE = re.compile(r"^(tf:(?P<frame>.+)|(?P<topic>/[^\[\]]*)(\[(?P<index>\d+)\])?)$")


def _pose(msg, index: int | None):
    """(position, quaternion x y z w) of one message, or None for a type that holds no pose."""
    if index is not None:
        poses = getattr(msg, "poses", None)
        if poses is None or index >= len(poses):
            return None
        p = poses[index]
        return p.position, p.orientation
    for attr in ("pose", "transform"):
        inner = getattr(msg, attr, None)
        if inner is None:
            continue
        inner = getattr(inner, "pose", inner)  # PoseWithCovariance
        if hasattr(inner, "position"):
            return inner.position, inner.orientation
        if hasattr(inner, "translation"):
            return inner.translation, inner.rotation
    return None


def _stamp(msg, fallback_ns: int) -> float:
    stamp = getattr(getattr(msg, "header", None), "stamp", None)
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec if stamp is not None else 0
    return (ns or fallback_ns) * 1e-9


def _series(path: Path, source: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, positions (n, 3) and quaternions (n, 4, x y z w) of one source."""
    from rosbags.highlevel import AnyReader

    match = _SOURCE.match(source)
    if not match:
        raise TraceFormatError(f"source {source!r} must be /topic, /topic[i] or tf:FRAME")
    frame, topic = match["frame"], match["topic"]
    index = int(match["index"]) if match["index"] is not None else None
    rows = []
    try:
        with AnyReader([path]) as reader:
            wanted = [c for c in reader.connections if (c.topic in ("/tf", "/tf_static") if frame else c.topic == topic)]
            if not wanted:
                raise TraceFormatError(f"{path}: no topic {'/tf' if frame else topic!r} for {source!r}; topics: "
                                       f"{sorted({c.topic for c in reader.connections})}")
            for conn, ns, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, conn.msgtype)
                for item in (msg.transforms if frame else [msg]):
                    if frame and item.child_frame_id != frame:
                        continue
                    pose = _pose(item, index)
                    if pose is None:
                        raise TraceFormatError(f"{path}: {source!r}: {conn.msgtype} holds no pose"
                                               + (f" {index}" if index is not None else ""))
                    p, q = pose
                    rows.append((_stamp(item, ns), p.x, p.y, p.z, q.x, q.y, q.z, q.w))
    except TraceFormatError:
        raise
    except Exception as exc:  # rosbags' own errors for unreadable or truncated bags
        raise TraceFormatError(f"{path}: cannot read the bag: {exc}") from exc
    if len(rows) < 2:
        raise TraceFormatError(f"{path}: {source!r} has {len(rows)} pose(s); at least two are needed")
    a = np.array(sorted(rows))
    keep = np.concatenate([[True], np.diff(a[:, 0]) > 0])
    return a[keep, 0], a[keep, 1:4], a[keep, 4:8]


def _onto(t: np.ndarray, ts: np.ndarray, p: np.ndarray, max_gap_s: float) -> np.ndarray:
    """``p`` (sampled at ``ts``) linearly interpolated at ``t``; NaN outside or across gaps > max_gap_s."""
    hi = np.clip(np.searchsorted(ts, t), 1, ts.size - 1)
    lo = hi - 1
    w = np.clip((t - ts[lo]) / (ts[hi] - ts[lo]), 0, 1)[:, None]
    out = p[lo] * (1 - w) + p[hi] * w
    bad = (t < ts[0] - 1e-9) | (t > ts[-1] + 1e-9) | (ts[hi] - ts[lo] > max_gap_s)
    out[bad] = np.nan
    return out


def read_rosbag(path: str | Path, head: str | None, hands: dict[str, str], forward: Sequence[float] = (1.0, 0.0, 0.0),
                max_gap_s: float = 0.1) -> Motion:
    """A bag (ROS 1 ``.bag`` file or ROS 2 folder) as a :class:`Motion` (the bag's units and frame: ROS
    uses metres, and z up by REP 103).

    Args:
        head: The head's source (None: no head); hands: hand name ("right", "left") to source.

    Raises:
        TraceFormatError: Not a bag, a missing topic or frame, a message without a pose.
    """
    from scipy.spatial.transform import Rotation

    path = Path(path)
    if not path.exists():
        raise TraceFormatError(f"{path}: no such bag")
    if not hands:
        raise TraceFormatError(f"{path}: name at least one hand source (--right or --left)")
    axis = np.asarray(forward, dtype=float)
    series = {name: _series(path, src) for name, src in ([("head", head)] if head else []) + list(hands.items())}
    t = series["head" if head else next(iter(hands))][0]
    head_p = fwd = None
    if head:
        ts, p, q = series["head"]
        head_p = _onto(t, ts, p, max_gap_s)
        fwd = Rotation.from_quat(q).apply(axis / np.linalg.norm(axis))
    points = {h: _onto(t, *series[h][:2], max_gap_s) for h in hands}
    return Motion(str(path), t - t[0], head_p, fwd, points, "metres (ROS's unit, REP 103)")
