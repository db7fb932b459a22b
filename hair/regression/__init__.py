"""Regression testing: a scenario's declared expectations (:class:`Expect`), golden runs
(:mod:`~hair.regression.golden`, their diff plot :mod:`~hair.regression.golden_plot`), and what runs them:
the pytest plugin (``pytest --hair DIR``) and the docs' figure stamps (:mod:`~hair.regression.stamps`).

The declarations and comparisons are imported here; the two modules that run scenarios
(``pytest_plugin``, ``stamps``) sit above the runner and are imported by name."""

from hair.regression.expect import Expect, check_expectations
from hair.regression.golden import Tolerances, compare, golden_of, read_golden, write_golden

__all__ = ["Expect", "Tolerances", "check_expectations", "compare", "golden_of", "read_golden", "write_golden"]
