"""Where a live recording goes: a Rerun gRPC URL from a port or URL, checked to be listening."""

from __future__ import annotations

from hair.errors import InvalidInputError

LIVE_FLUSH_TIMEOUT_S = 10.0
"""How long closing a recording waits for a live viewer to take the rest of the stream."""


_GRPC_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


def grpc_url(target: str | int) -> str:
    """A Rerun gRPC proxy URL from a URL or a port, as the ``rerun`` CLI reads ``--connect``: a port
    expands to ``rerun+http://127.0.0.1:<port>/proxy``; a URL needs a rerun scheme and the ``/proxy`` path."""
    text = str(target).strip()
    if text.isdigit():
        port = int(text)
        if not 0 < port < 65536:
            raise InvalidInputError(f"connect port must lie in 1..65535, got {target!r}")
        return f"rerun+http://127.0.0.1:{port}/proxy"
    if not text.startswith(_GRPC_SCHEMES) or not text.rstrip("/").endswith("/proxy"):
        raise InvalidInputError(
            f"connect must be a port or a URL like rerun+http://127.0.0.1:9876/proxy (schemes {list(_GRPC_SCHEMES)}, "
            f"path /proxy), got {target!r}")
    return text


def check_reachable(url: str, timeout_s: float = 2.0) -> None:
    """Refuse a gRPC URL nothing listens at: the SDK would retry for half a minute and print errors, and
    the run would stream into nothing."""
    import socket
    from urllib.parse import urlparse

    parsed = urlparse(url.replace("rerun+", "", 1))
    host, port = parsed.hostname or "127.0.0.1", parsed.port or (443 if parsed.scheme == "https" else 80)
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as exc:
        raise InvalidInputError(f"--connect {url}: no viewer or server listens at {host}:{port} ({exc.strerror or exc}); "
                                "start one first (`rerun`, or `rerun --serve-web`), or record to a file and "
                                "`hair view` it") from None
