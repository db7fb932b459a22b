"""A pytest plugin (registered through the package's ``pytest11`` entry point): ``pytest --hair DIR``
collects every scenario file's expectations (``Scenario.expect``, :mod:`hair.regression.expect`; the files of a
folder named ``scenarios``), one test per seed and preset, and every golden run (``*.golden.json``, written by ``hair run SCENARIO --check X.golden.json
--update``) under DIR as a test, runs its scenario headless with the seed and preset it was made with,
and fails with the differences beyond tolerance, as ``hair run --check`` prints them. A user's own
scenario files work as well as the bundled ones (the golden run keeps the name or path it was run as).
``pytest-xdist`` (``-n 2``) spreads them over processes. Without ``--hair`` the plugin collects nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

SUFFIX = ".golden.json"


def pytest_addoption(parser) -> None:
    group = parser.getgroup("hair", "HAIR golden runs")
    group.addoption("--hair", action="store_true", default=False,
                    help=f"collect HAIR golden runs (*{SUFFIX}) as tests: each scenario run and checked against it")
    group.addoption("--hair-seeds", metavar="SEEDS", default=None,
                    help="with --hair: check every scenario's expectations at these seeds (e.g. 0-4 or 0,3,7) "
                         "instead of the seeds each declares")


def pytest_collect_file(file_path: Path, parent):
    if not parent.config.getoption("hair"):
        return None
    if file_path.name.endswith(SUFFIX):
        return GoldenFile.from_parent(parent, path=file_path)
    if file_path.suffix == ".py" and file_path.parent.name == "scenarios" and not file_path.name.startswith("_"):
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


def pytest_collection_modifyitems(session, config, items) -> None:
    """The scenario runs longest first, in the places they hold among the other tests: with ``-n 2`` the
    last test to start is then a short one, and no worker idles while the other ends a long run."""
    places = [k for k, item in enumerate(items) if isinstance(item, _RunItem)]
    runs = sorted((items[k] for k in places), key=lambda item: -item.cost)
    for k, item in zip(places, runs):
        items[k] = item


def run_cost(scenario) -> float:
    """A run's cost in seconds of worker time, roughly: the script's length, three times over with an arm
    (its servos, the safety layer and the judge), and the survey's own walk."""
    from hair.sim.layout import load_layout

    duration = scenario.motion(load_layout(scenario.layout)).duration
    return duration * (3.0 if scenario.robot is not None else 1.0) + (15.0 if scenario.survey is not None else 0.0)


class ScenarioFile(pytest.File):
    """A scenario file: its expectations (``Scenario.expect``), one test per seed and preset."""

    def collect(self):
        from hair.scenario import load_scenario

        scenario = load_scenario(str(self.path))
        if scenario.expect is None:
            return
        wanted = self.config.getoption("hair_seeds")
        if wanted is not None:
            from hair.bench.reaches import parse_seeds

            seeds = parse_seeds(wanted)
        else:
            seeds = scenario.expect.seeds
        cost = run_cost(scenario)
        for preset in scenario.expect.presets:
            for seed in seeds:
                yield ExpectedRun.from_parent(self, name=f"{scenario.name}[{preset}, seed {seed}]", scenario=scenario,
                                              preset=preset, seed=seed, cost=cost)


class GoldenRunFailed(Exception):
    """A run that is not what it should be: the readable lines."""


class _RunItem(pytest.Item):
    """A scenario run checked by a test: its failure is the readable lines, not a traceback."""

    what = "run"
    cost = 0.0  # rough seconds of work: the longest are run first (pytest_collection_modifyitems)

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, GoldenRunFailed):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, None, f"{self.what} {self.name}"


class ExpectedRun(_RunItem):
    what = "expectations of"

    def __init__(self, *, scenario, preset: str, seed: int, cost: float = 0.0, **kwargs) -> None:
        super().__init__(**kwargs)
        self.scenario, self.preset, self.seed, self.cost = scenario, preset, seed, cost

    def runtest(self) -> None:
        from hair.regression.expect import check_expectations
        from hair.runner import run_scenario

        summary = run_scenario(self.scenario, seed=self.seed, preset=self.preset, record=False).summary
        failed = check_expectations(self.scenario.expect, summary)
        if failed:
            raise GoldenRunFailed("\n".join([f"{len(failed)} expectation(s) not met:", *failed]))


class GoldenFile(pytest.File):
    def collect(self):
        from hair.regression.golden import read_golden

        golden = read_golden(self.path)
        yield GoldenRun.from_parent(self, name=f"{golden['scenario']}[seed {golden.get('seed', 0)}]", golden=golden)


class GoldenRun(_RunItem):
    what = "golden run"

    def __init__(self, *, golden: dict, **kwargs) -> None:
        super().__init__(**kwargs)
        self.golden = golden
        t = golden.get("t") or [0.0]  # the run's own length, three times over with an arm
        self.cost = float(t[-1] - t[0]) * (3.0 if "events" in golden else 1.0)

    def runtest(self) -> None:
        from hair.regression.golden import compare, golden_of, resolve_source
        from hair.runner import run_scenario
        from hair.scenario import load_scenario

        g = self.golden
        source = g.get("source", g["scenario"])
        where = resolve_source(source, self.path)
        result = run_scenario(load_scenario(where), seed=g.get("seed", 0), preset=g.get("preset", "hair"),
                              params=g.get("params") or None, record=False)
        diffs, notes = compare(g, golden_of(result, source=source))
        if diffs:
            raise GoldenRunFailed("\n".join([f"{len(diffs)} difference(s) beyond tolerance:", *diffs,
                                             *(f"note: {n}" for n in notes)]))
