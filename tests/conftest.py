"""Shared fixtures: the paper's three goals and scripted hand/head traces."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import HEAD, arc_goals, free_port, popen, reach, rerun_server  # noqa: F401

from hair.types import Goal


@pytest.fixture
def goals() -> list[Goal]:
    return arc_goals()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)








