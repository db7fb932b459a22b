"""Episodes of the environment recorded to Rerun through the same recorder as ``hair run``, so a policy's
episode is inspected like a scenario run."""

from __future__ import annotations

from pathlib import Path

from hair.formats.outputs import check_output_file
from hair.loop import ClosedLoop, Sensed
from hair.record import Recorder
from hair.runner import record_sample

__all__ = ["EpisodeRecorder"]


class EpisodeRecorder:
    """Episode 0 into ``path``, episode i >= 1 into ``STEM_i.rrd`` beside it."""

    def __init__(self, path: str | Path) -> None:
        self.path = check_output_file(path, "record", (".rrd",))
        self._recorder: Recorder | None = None
        self.paths: list[Path] = []

    def start(self, loop: ClosedLoop, episode: int) -> None:
        self.close()
        path = self.path if episode == 0 else self.path.with_name(f"{self.path.stem}_{episode}.rrd")
        self._recorder = Recorder(path)
        self._recorder.scene(loop.cell, loop.estimator.labels, title=f"{loop.scenario.name} (episode {episode})",
                             safety=loop.coworker is not None)
        self.paths.append(path)

    def sample(self, loop: ClosedLoop, sensed: Sensed, robot) -> None:
        if self._recorder is not None:
            record_sample(self._recorder, loop, sensed, robot)

    def close(self) -> None:
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None
