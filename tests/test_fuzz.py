"""Fuzzing the readers and the estimator (issue 19): random bytes, random rows and extreme floats either
work or raise the project's own error, never another exception, never NaN in an estimate.

Two kinds: seeded random loops of 10,000 cases per reader (fast: no search, plain numpy draws), and
hypothesis searches (``HAIR_FUZZ_CASES`` examples each, 300 by default), which shrink a failure to its
smallest case."""

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hair.errors import HairError
from hair.estimation import GoalEstimator
from hair.formats.trace import TRACE_COLUMNS, iter_trace, read_goals, read_reaches, read_trace
from hair.types import Goal, Observation

CASES = settings(max_examples=int(os.environ.get("HAIR_FUZZ_CASES", "300")), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                            HealthCheck.too_slow])
GOALS = [Goal("a", (0.5, 0.2, 0.8)), Goal("b", (0.5, -0.2, 0.8)), Goal("c", (0.3, 0.0, 0.9))]

extreme = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1e155,
                                                                                      999.999, 1000.001]))
cell = st.one_of(extreme.map(repr), st.text(max_size=6), st.just(""))


def _works_or_own_error(fn):
    try:
        return fn()
    except HairError:
        return None


@pytest.mark.slow
@CASES
@given(st.binary(max_size=300))
def test_trace_reader_on_random_bytes(tmp_path_factory, data):
    path = tmp_path_factory.getbasetemp() / "fuzz_trace.csv"
    path.write_bytes(data)
    _works_or_own_error(lambda: read_trace(path))


@pytest.mark.slow
@CASES
@given(st.lists(st.lists(cell, min_size=len(TRACE_COLUMNS) - 2, max_size=len(TRACE_COLUMNS) + 1), max_size=6),
       st.booleans())
def test_trace_rows_with_random_cells_and_the_estimate_stays_finite(rows, skip):
    lines = [",".join(TRACE_COLUMNS) + "\n"] + [",".join(r) + "\n" for r in rows]
    got = _works_or_own_error(lambda: list(iter_trace(lines, "fuzz", on_bad_row=(lambda e: None) if skip else None)))
    if got:
        estimates = GoalEstimator(GOALS, preset="hair").run(got)
        assert all(np.isfinite(e.probs).all() for e in estimates)


@CASES
@given(st.binary(max_size=200), st.sampled_from([".json", ".toml"]))
def test_goals_reader_on_random_bytes(tmp_path_factory, data, suffix):
    path = tmp_path_factory.getbasetemp() / f"fuzz_goals{suffix}"
    path.write_bytes(data)
    _works_or_own_error(lambda: read_goals(path))


@pytest.mark.slow
@CASES
@given(st.lists(st.fixed_dictionaries({"id": st.one_of(st.text(max_size=3), st.integers(), st.none()),
                                       "position": st.lists(extreme, min_size=0, max_size=4)}), max_size=4))
def test_goals_reader_on_random_entries(tmp_path_factory, entries):
    import json

    path = tmp_path_factory.getbasetemp() / "fuzz_entries.json"
    path.write_text(json.dumps({"goals": entries}))
    goals = _works_or_own_error(lambda: read_goals(path))
    for g in goals or ():
        assert all(math.isfinite(x) and abs(x) <= 1000 for x in g.position)


@pytest.mark.slow
@CASES
@given(st.one_of(st.binary(max_size=200), st.lists(st.lists(cell, min_size=2, max_size=4), max_size=5).map(
    lambda rows: ("t_start,t_end,goal\n" + "".join(",".join(r) + "\n" for r in rows)).encode())))
def test_reaches_reader_on_random_input(tmp_path_factory, data):
    path = tmp_path_factory.getbasetemp() / "fuzz_reaches.csv"
    path.write_bytes(data)
    for r in _works_or_own_error(lambda: read_reaches(path)) or ():
        assert math.isfinite(r.t_start) and r.t_start < r.t_end


@pytest.mark.slow
@CASES
@given(st.lists(st.tuples(st.lists(extreme, min_size=3, max_size=3), st.booleans(),
                          st.lists(extreme, min_size=3, max_size=3), st.lists(extreme, min_size=3, max_size=3)),
                min_size=1, max_size=8), st.sampled_from(["hair", "paper"]))
def test_estimator_update_on_extreme_observations(samples, preset):
    est = GoalEstimator(GOALS, preset=preset)
    t = 0.0
    for hand, with_head, head, gaze in samples:
        t += 0.02
        obs = _works_or_own_error(lambda t=t, hand=hand, head=head, gaze=gaze, with_head=with_head: Observation(
            t, hand, head if with_head else None, gaze if with_head else None))
        if obs is None:
            continue
        e = est.update(obs)
        assert np.isfinite(e.probs).all() and abs(sum(e.probs) - 1.0) < 1e-6


LOOP_CASES = 10_000
_FLOATS = ["0", "-0.0", "1e-300", "1e300", "-1e155", "999.999", "1000.001", "nan", "inf", "-inf", "0.5", "-3",
           "1e309", "0x10", "1_0", " 2 ", ""]
_JUNK = list("abc,;\"'\r\n\t\x00\ufeff#é 9.-e")


def _cell(rng: np.random.Generator) -> str:
    if rng.random() < 0.8:
        return _FLOATS[rng.integers(len(_FLOATS))]
    return "".join(rng.choice(_JUNK, size=rng.integers(0, 5)))


def _row(rng: np.random.Generator, n: int, t: float = 0.0) -> str:
    """A row of ``n`` cells: half of them good (time ``t``, then coordinates), the others with one to three
    cells garbled, a cell too many or too few, or a Windows line end."""
    cells = [repr(t)] + [f"{x:.4f}" for x in rng.normal(0.4, 0.4, n - 1)]
    if rng.random() < 0.5:
        for k in rng.integers(0, n, int(rng.integers(1, 4))):
            cells[k] = _cell(rng)
        if rng.random() < 0.1:
            cells = cells[:-1] if rng.random() < 0.5 else [*cells, _cell(rng)]
    return ",".join(cells) + ("\r\n" if rng.random() < 0.1 else "\n")


@pytest.mark.slow
def test_ten_thousand_random_traces_and_their_estimates():
    rng = np.random.default_rng(0)
    header = ",".join(TRACE_COLUMNS) + "\n"
    estimator = GoalEstimator(GOALS, preset="hair")
    read = 0
    for _ in range(LOOP_CASES):
        lines = [header] + [_row(rng, len(TRACE_COLUMNS), 0.02 * k) for k in range(int(rng.integers(1, 6)))]
        if rng.random() < 0.1:  # raw bytes instead
            lines = [bytes(rng.integers(0, 256, int(rng.integers(0, 80)), dtype=np.uint8)).decode("latin-1")]
        skip = (lambda e: None) if rng.random() < 0.5 else None
        got = _works_or_own_error(lambda lines=lines, skip=skip: list(iter_trace(lines, "fuzz", on_bad_row=skip)))
        if got:
            read += 1
            estimator.reset()
            for obs in got:
                assert np.isfinite(estimator.update(obs).probs).all()
    assert read > 100  # the loop reaches the estimator, not only the errors


@pytest.mark.slow
def test_ten_thousand_random_goals_and_reaches_files(tmp_path):
    import json

    rng = np.random.default_rng(1)
    goals_path, reaches_path = tmp_path / "g.json", tmp_path / "r.csv"
    kept = 0
    for _ in range(LOOP_CASES):
        entries = [{"id": _cell(rng), "position": [float(_FLOATS[rng.integers(10)]) for _ in range(int(rng.integers(2, 5)))]}
                   for _ in range(int(rng.integers(0, 4)))]
        text = json.dumps({"goals": entries}) if rng.random() < 0.9 else _row(rng, 5)
        goals_path.write_text(text)
        for g in _works_or_own_error(lambda: read_goals(goals_path)) or ():
            assert all(math.isfinite(x) and abs(x) <= 1000 for x in g.position)
        reaches_path.write_text("t_start,t_end,goal\n" + "".join(_row(rng, 3) for _ in range(int(rng.integers(0, 4)))))
        for r in _works_or_own_error(lambda: read_reaches(reaches_path)) or ():
            kept += 1
            assert math.isfinite(r.t_start) and r.t_start < r.t_end
    assert kept > 0


@pytest.mark.slow
def test_ten_thousand_extreme_observations():
    rng = np.random.default_rng(2)
    values = np.array([0.0, 1e-300, 1e300, -1e155, 999.999, 1000.001, np.nan, np.inf, 0.5, -0.3, 0.8])
    estimators = [GoalEstimator(GOALS, preset=p) for p in ("hair", "paper")]
    updated = 0
    for k in range(LOOP_CASES):
        hand, head, gaze = (rng.choice(values, 3) if rng.random() < 0.3 else rng.normal(0.5, 0.3, 3) for _ in range(3))
        obs = _works_or_own_error(lambda k=k, hand=hand, head=head, gaze=gaze: Observation(
            0.02 * k, hand, head if k % 3 else None, gaze if k % 3 else None))
        if obs is None:
            continue
        for est in estimators:
            e = est.update(obs)
            updated += 1
            assert np.isfinite(e.probs).all() and abs(sum(e.probs) - 1.0) < 1e-6
    assert updated > 1000
