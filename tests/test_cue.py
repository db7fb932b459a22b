import wave

import numpy as np
import pytest

from hair.robot.cue import spatial_cue, write_cue_wav

HEAD_ROT = np.eye(3)  # forward +x, left +y, up +z


def test_a_source_ahead_sounds_the_same_in_both_ears():
    cue = spatial_cue(np.zeros(3), HEAD_ROT, np.array([1.0, 0, 0]))
    assert cue.gain_left == pytest.approx(cue.gain_right)
    assert cue.itd_s == pytest.approx(0.0) and cue.azimuth == pytest.approx(0.0)


def test_a_source_to_the_left_is_louder_and_earlier_in_the_left_ear():
    cue = spatial_cue(np.zeros(3), HEAD_ROT, np.array([0.0, 0.8, 0]))
    assert cue.gain_left > cue.gain_right
    # Woodworth at 90 degrees: (a / c)(pi / 2 + 1) = 0.656 ms for a = 8.75 cm
    assert cue.itd_s == pytest.approx(0.0875 / 343 * (np.pi / 2 + 1))
    assert cue.azimuth == pytest.approx(np.pi / 2)


def test_the_cue_turns_with_the_head():
    turned = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])  # facing +y
    cue = spatial_cue(np.zeros(3), turned, np.array([0.0, 0.8, 0]))
    assert cue.gain_left == pytest.approx(cue.gain_right)


def test_the_wav_is_stereo_with_the_left_channel_first(tmp_path):
    cue = spatial_cue(np.zeros(3), HEAD_ROT, np.array([0.6, 0.6, 0]))  # 45 degrees to the left
    path = write_cue_wav(tmp_path / "cue.wav", cue)
    with wave.open(str(path)) as fh:
        assert fh.getnchannels() == 2
        frames = np.frombuffer(fh.readframes(fh.getnframes()), dtype="<i2").reshape(-1, 2)
    left, right = np.abs(frames[:, 0]).astype(float), np.abs(frames[:, 1]).astype(float)
    assert left.max() > right.max()
    assert np.argmax(left > 100) < np.argmax(right > 100)  # the left ear hears it first
