"""Benchmarks of estimator quality: the reach suite, the runner of estimators over it, the report."""
