"""Running a sweep: every run headless into its own folder, on a pool of worker processes or on Ray,
resumable, a failed run or a dead worker reported in the table, and one results table (Parquet, with a
CSV copy).

A run's folder holds what ``hair run`` writes (``summary.json``, ``estimates.csv``, ...) and, last,
``result.json``: its row of the table, written atomically, the mark that the run is done. Rerunning a
spec skips every run whose ``result.json`` says ``ok`` and runs the rest; Ctrl-C stops the runs under
way and still writes the table of everything finished.
"""

from __future__ import annotations

import json
import multiprocessing
import multiprocessing.connection
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hair.errors import HairError, InvalidInputError
from hair.formats.outputs import atomic_open, atomic_write_text
from hair.parallel import quiet_worker, ray_session
from hair.progress import Progress
from hair.sweep.spec import RunSpec, SweepSpec

__all__ = ["BACKENDS", "RESULT", "flatten", "run_one", "run_sweep", "write_table"]

BACKENDS = ("local", "ray")
RESULT = "result.json"
ATTEMPTS = 2  # a run whose worker died is tried this many times before it is reported


def flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The scalar measures of a run's summary, nested keys joined by dots (lists are left out: the
    run's folder has them)."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif value is None or isinstance(value, (bool, int, float, str)):
            out[name] = value
    return out


_SKIP = ("description", "layout", "goals", "recording", "estimator.")


def run_one(run: RunSpec, out: str, record: bool = False) -> dict[str, Any]:
    """One run into ``out/<run.key>``; its row (the identity, the grid point and the flattened summary,
    or the error that stopped it), also written as the folder's ``result.json``."""
    from hair.formats.outputs import prepare_run_dir
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    start = time.perf_counter()
    folder = prepare_run_dir(Path(out) / run.key, "sweep run folder", force=True)
    keys, params = run.split()
    row: dict[str, Any] = {"run": run.key, "scenario": run.scenario, "seed": run.seed, **dict(run.point)}
    try:
        scenario = load_scenario(run.scenario)
        began = time.perf_counter()
        result = run_scenario(scenario, seed=run.seed, preset=str(keys.get("preset", "hair")),
                              params=params, out=folder, record=record, human=keys.get("human"),
                              safety=keys.get("safety"))
        row["run_s"] = round(time.perf_counter() - began, 4)  # what `hair run` spends: build, loop, its files
        summary = {k: v for k, v in flatten(result.summary).items() if not k.startswith(_SKIP)}
        row.update({k: v for k, v in summary.items() if k not in row})
    except Exception as exc:  # noqa: BLE001  (a failed run is a row of the table, not the end of the sweep)
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    row["run_wall_s"] = round(time.perf_counter() - start, 4)
    row["worker_pid"], row["worker_rss_mb"] = os.getpid(), _rss_mb()
    atomic_write_text(folder / RESULT, json.dumps(row, indent=1) + "\n")
    return row


def _rss_mb() -> float | None:
    """The worker's resident memory after the run [MB] (None where /proc is not there): a sweep's table
    shows whether a worker's memory grows from run to run."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return round(pages * os.sysconf("SC_PAGE_SIZE") / 2**20, 1)


def _done(out: Path, run: RunSpec) -> dict[str, Any] | None:
    row = _result(out, run)
    return row if row is not None and row.get("status") == "ok" else None


def run_sweep(spec: SweepSpec, out: str | Path, backend: str = "local", jobs: int = 1, address: str | None = None,
              progress: bool = False) -> list[dict[str, Any]]:
    """Run what of ``spec`` is not done yet in ``out``; write ``out/results.parquet`` and ``results.csv``
    (every run's row, in the spec's order) and return the rows. Ctrl-C writes the table of what finished,
    then is re-raised."""
    if backend not in BACKENDS:
        raise InvalidInputError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"jobs must be an integer >= 1, got {jobs!r}")
    out = Path(out)
    runs = spec.runs()
    rows: dict[str, dict[str, Any]] = {}
    for run in runs:
        done = _done(out, run)
        if done is not None:
            rows[run.key] = done
    todo = [run for run in runs if run.key not in rows]
    bar = _bar(len(runs), len(rows), progress)
    try:
        if todo:
            execute = _ray if backend == "ray" else _local
            execute(todo, str(out), spec.record, jobs, address, lambda row: (rows.__setitem__(row["run"], row), bar(row)))
    finally:
        bar(None)
        ordered = [rows[run.key] for run in runs if run.key in rows]
        if ordered:
            write_table(ordered, out)
    return ordered


def _bar(total: int, done: int, show: bool) -> Callable[[dict[str, Any] | None], None]:
    """Progress of the runs (:class:`hair.progress.Progress`), with the failed ones counted; ``None``
    ends it."""
    bar = Progress(total, "runs", show=show, done=done)
    failed = [0]

    def update(row: dict[str, Any] | None) -> None:
        if row is None:
            return
        failed[0] += row.get("status") != "ok"
        bar.update(extra=f"{failed[0]} failed" if failed[0] else "")

    return update


RECYCLE = 40
"""A worker process is replaced by a fresh one after this many runs, so memory stays flat over long sweeps."""
RAY_RECYCLE = 200
"""A Ray worker process is replaced after this many runs (Ray's ``max_calls``), so its memory stays
bounded over a long sweep (it grew some 0.3 MB a run); a fresh Ray worker imports the simulator and
compiles the numba kernels again (a few seconds), hence more runs than the local pool's."""


class _Worker:
    """A process forked from this one that runs what it is sent, one run at a time, until told to stop."""

    def __init__(self, context, out: str, record: bool) -> None:
        self.conn, child = context.Pipe()
        self.proc = context.Process(target=_serve, args=(child, out, record), daemon=True)
        self.proc.start()
        child.close()
        self.job: tuple[RunSpec, int] | None = None
        self.done = 0

    def send(self, run: RunSpec, attempt: int) -> None:
        self.job = (run, attempt)
        self.conn.send(run)

    def stop(self, wait: float = 5.0) -> None:
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(wait)
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(wait)


def _local(todo: Sequence[RunSpec], out: str, record: bool, jobs: int, address: str | None,
           report: Callable[[dict[str, Any]], None]) -> None:
    """Up to ``jobs`` runs at a time on worker processes forked from this one (the imports are done once,
    here) and kept for :data:`RECYCLE` runs each. A worker that dies (killed, out of memory) takes only its
    run with it: that run is tried again on a fresh worker, and reported as failed after
    :data:`ATTEMPTS` tries; the others are not disturbed."""
    if address is not None:
        raise InvalidInputError("--address is for --backend ray")
    import hair.runner  # noqa: F401  (imported before forking: every worker starts warm)

    context = multiprocessing.get_context("fork" if sys.platform != "darwin" else "spawn")
    queue = [(run, 1) for run in todo]
    workers = [_Worker(context, out, record) for _ in range(min(jobs, len(queue)))]
    try:
        while queue or any(w.job for w in workers):
            for w in workers:
                if w.job is None and queue:
                    w.send(*queue.pop(0))
            busy = [w for w in workers if w.job is not None]
            ready = set(multiprocessing.connection.wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for k, w in enumerate(workers):
                if w.job is not None and (w.conn in ready or w.proc.sentinel in ready) and _reap(w, out, queue, report):
                    w.stop()
                    workers[k] = _Worker(context, out, record)
    except KeyboardInterrupt:
        for w in workers:
            w.proc.terminate()
        for w in workers:
            w.proc.join(5)
        raise
    finally:
        for w in workers:
            if w.proc.is_alive():
                w.stop()


def _reap(w: _Worker, out: str, queue: list, report: Callable[[dict[str, Any]], None]) -> bool:
    """Take a ready worker's run back: its row reported, or the run queued again (or reported failed) if
    the worker died on it. Returns whether the worker is to be replaced (dead, or due for recycling)."""
    run, attempt = w.job
    finished = _finished(w)
    row = _result(Path(out), run) if finished else None
    w.job = None
    if row is not None:
        report(row)
    elif attempt < ATTEMPTS:
        queue.append((run, attempt + 1))
    else:
        report(_died(run, f"its worker process died (exit {w.proc.exitcode}) in {attempt} tries"))
    return not finished or w.done >= RECYCLE


def _finished(worker: _Worker) -> bool:
    """Whether the worker reported its run done (rather than dying on it)."""
    try:
        if worker.conn.poll():
            worker.conn.recv()
            worker.done += 1
            return True
    except (EOFError, OSError):
        pass
    return False


def _serve(conn, out: str, record: bool) -> None:
    """A worker's loop: run each RunSpec received, answer with its key; stop on None."""
    quiet_worker()
    while True:
        try:
            run = conn.recv()
        except EOFError:
            return
        if run is None:
            return
        run_one(run, out, record)
        conn.send(run.key)


def _result(out: Path, run: RunSpec) -> dict[str, Any] | None:
    try:
        row = json.loads((out / run.key / RESULT).read_text())
    except (OSError, ValueError):
        return None
    return row if row.get("run") == run.key else None


def _died(run: RunSpec, why: str) -> dict[str, Any]:
    return {"run": run.key, "scenario": run.scenario, "seed": run.seed, **dict(run.point),
            "status": "failed", "error": why}


def _ray(todo: Sequence[RunSpec], out: str, record: bool, jobs: int, address: str | None,
         report: Callable[[dict[str, Any]], None]) -> None:
    """Ray tasks, one per run, on the cluster at ``address`` (None: a local Ray with ``jobs`` CPUs).
    Ray retries a task whose worker died; a task that still fails is a failed row."""
    with ray_session(address, jobs) as ray:
        remote = ray.remote(num_cpus=1, max_retries=ATTEMPTS - 1, max_calls=RAY_RECYCLE)(run_one)
        refs = {remote.remote(run, out, record): run for run in todo}
        waiting = list(refs)
        try:
            while waiting:
                ready, waiting = ray.wait(waiting, num_returns=1)
                for ref in ready:
                    try:
                        report(ray.get(ref))
                    except ray.exceptions.RayError as exc:
                        report(_died(refs[ref], f"{type(exc).__name__}: {str(exc).splitlines()[0]}"))
        except KeyboardInterrupt:
            for ref in refs:
                ray.cancel(ref, force=True)
            raise


def write_table(rows: Sequence[dict[str, Any]], out: str | Path) -> tuple[Path, Path]:
    """``results.parquet`` and ``results.csv`` in ``out``, both written atomically; the columns are every
    row's keys in first-seen order (a failed run leaves the measures empty)."""
    import csv

    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    parquet, text = out / "results.parquet", out / "results.csv"
    try:
        with atomic_open(parquet, "wb") as fh:
            pq.write_table(table, fh)
        with atomic_open(text, newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=columns)
            writer.writeheader()
            writer.writerows(rows)
    except pa.ArrowInvalid as exc:
        raise HairError(f"cannot write the results table: {exc}") from exc
    return parquet, text
