"""Running work on several cores or a Ray cluster, one way for every command that does (``hair bench
quality``, ``hair bench safety``, ``hair tune``, ``hair sweep``): forked worker processes that leave
Ctrl-C to the parent, results in order with a progress bar, and a Ray session opened (and closed) with
a clear error for an address nothing listens on."""

from __future__ import annotations

import multiprocessing
import signal
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from hair.errors import InvalidInputError

__all__ = ["can_fork", "fork_map", "probe_ray", "quiet_worker", "ray_session"]


def quiet_worker() -> None:
    """A worker leaves Ctrl-C and SIGTERM to the parent, which ends the pool (a terminal's Ctrl-C and
    ``pkill`` reach every process of the group; without this each worker printed its own traceback)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def can_fork() -> bool:
    """Whether forked workers are available and safe here (not on macOS, whose system libraries are not)."""
    return sys.platform != "darwin" and "fork" in multiprocessing.get_all_start_methods()


def fork_map(fn: Callable[[Any], Any], items: Sequence[Any], jobs: int, maxtasksperchild: int | None = None
             ) -> Iterator[Any]:
    """``fn`` over ``items`` in order, on ``jobs`` forked workers (they inherit the parent's memory, so
    module-level data need not be pickled), or here where there is one job or forking is not safe."""
    if jobs <= 1 or len(items) < 2 or not can_fork():
        yield from map(fn, items)
        return
    with multiprocessing.get_context("fork").Pool(jobs, initializer=quiet_worker,
                                                  maxtasksperchild=maxtasksperchild) as pool:
        yield from pool.imap(fn, items)


def probe_ray(address: str) -> None:
    """Fail at once on a Ray address nothing listens on (Ray itself retries for minutes)."""
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=3):
            pass
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"cannot reach Ray at {address}: {exc}") from None


@contextmanager
def ray_session(address: str | None, cpus: int, log_to_driver: bool = False) -> Iterable[Any]:
    """Ray, connected to the cluster at ``address`` (None: a local Ray with ``cpus`` CPUs), shut down
    after if it was started here; yields the ``ray`` module."""
    try:
        import ray
    except ImportError:
        raise InvalidInputError("--backend ray needs Ray: pip install -e '.[scale]'") from None
    if address is not None and address != "auto":
        probe_ray(address)
    started = not ray.is_initialized()
    if started:
        try:
            ray.init(address=address, num_cpus=None if address else cpus, include_dashboard=False,
                     log_to_driver=log_to_driver, configure_logging=False)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise InvalidInputError(f"cannot reach Ray at {address or 'a local Ray'}: {exc}") from None
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()
