"""The goal hologram's spatial-sound cue: how a source at the arm's target sounds to the HMD's wearer.

Per-ear gains from a cardioid-like head shadow with 1/distance loudness, and the interaural time
difference of Woodworth's spherical-head model, ITD = (a / c)(θ + sin θ), θ the azimuth from straight
ahead (positive to the left). :func:`write_cue_wav` renders a short stereo beep with both applied.
"""

from __future__ import annotations

import math
import wave
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.formats.outputs import atomic_open

__all__ = ["HEAD_RADIUS_M", "SPEED_OF_SOUND", "SoundCue", "spatial_cue", "write_cue_wav"]

HEAD_RADIUS_M = 0.0875
SPEED_OF_SOUND = 343.0


class SoundCue(NamedTuple):
    """azimuth [rad] (left positive), elevation [rad], distance [m], per-ear gains, ITD [s] (positive:
    the left ear hears it first)."""

    azimuth: float
    elevation: float
    distance: float
    gain_left: float
    gain_right: float
    itd_s: float


def spatial_cue(head_pos: np.ndarray, head_rot: np.ndarray, source: np.ndarray) -> SoundCue:
    """The cue of a source at ``source`` for an HMD at ``head_pos`` with axes ``head_rot`` (columns:
    forward, left, up), all in the world frame."""
    rel = np.asarray(head_rot, float).T @ (np.asarray(source, float) - np.asarray(head_pos, float))
    distance = float(np.linalg.norm(rel))
    if distance < 1e-9:
        return SoundCue(0.0, 0.0, 0.0, 1.0, 1.0, 0.0)
    azimuth = math.atan2(rel[1], rel[0])
    elevation = math.asin(max(-1.0, min(1.0, rel[2] / distance)))
    lateral = math.sin(azimuth) * math.cos(elevation)  # -1 right .. +1 left
    loud = min(1.0, 1.0 / max(distance, 1e-3))
    gain_left = loud * (0.5 + 0.5 * lateral) ** 0.5
    gain_right = loud * (0.5 - 0.5 * lateral) ** 0.5
    theta = math.asin(lateral)  # lateral angle for the spherical head
    itd = HEAD_RADIUS_M / SPEED_OF_SOUND * (theta + math.sin(theta))
    return SoundCue(azimuth, elevation, distance, gain_left, gain_right, itd)


def write_cue_wav(path: str | Path, cue: SoundCue, duration_s: float = 0.3, freq_hz: float = 880.0,
                  rate: int = 44100) -> Path:
    """A stereo 16-bit WAV of a Hann-windowed beep with the cue's gains and ITD."""
    n = int(duration_s * rate)
    t = np.arange(n) / rate
    beep = np.sin(2 * np.pi * freq_hz * t) * np.hanning(n)
    delay = round(abs(cue.itd_s) * rate)
    late = np.concatenate([np.zeros(delay), beep])[:n]
    left, right = (beep, late) if cue.itd_s >= 0 else (late, beep)
    stereo = np.stack([left * cue.gain_left, right * cue.gain_right], axis=1)
    pcm = (np.clip(stereo, -1, 1) * 32767 * 0.8).astype("<i2")
    path = Path(path)
    with atomic_open(path, "wb") as raw, wave.open(raw, "wb") as fh:
        fh.setnchannels(2)
        fh.setsampwidth(2)
        fh.setframerate(rate)
        fh.writeframes(pcm.tobytes())
    return path
