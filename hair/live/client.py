"""``hair live client``: serves the WebXR headset client (hair/live/webxr) over HTTP, for a browser headset
with WebXR's hand input (the Quest Browser, Edge on HoloLens 2, ...) to open.

The page streams the headset's pose and 25 XRHand joints to ``hair live`` as HMD frames (OpenXR's
convention, which is WebXR's) and draws the answer in the headset's own space (served with
``--answer-frame headset``): the goal hologram, the ghost's tool path, each pointing ray. WebXR runs only in
a secure context: ``localhost`` (a Quest over USB: ``adb reverse tcp:PORT tcp:PORT`` for the page and for
``hair live``'s WebSocket) or HTTPS.
"""

from __future__ import annotations

import functools
import http.server
import sys
from importlib import resources
from pathlib import Path
from typing import ClassVar

from hair.errors import InvalidInputError

__all__ = ["client_folder", "serve_client"]


def client_folder() -> Path:
    """The folder of the WebXR client's files (index.html, hair_client.mjs, scene.mjs)."""
    return Path(str(resources.files("hair.live").joinpath("webxr")))


class _Handler(http.server.SimpleHTTPRequestHandler):
    extensions_map: ClassVar[dict[str, str]] = {**http.server.SimpleHTTPRequestHandler.extensions_map, ".mjs": "text/javascript",
                                                ".js": "text/javascript"}  # module scripts load only with a JavaScript type

    def log_message(self, format: str, *args) -> None:
        print(f"hair live client: {self.address_string()} {format % args}", file=sys.stderr, flush=True)


def serve_client(host: str = "127.0.0.1", port: int = 8000, server: str = "ws://127.0.0.1:8765",
                 ready=None) -> None:
    """Serve the client at ``host``:``port`` until Ctrl-C; ``server`` is the ``hair live`` WebSocket the
    page connects to by default (its ``?server=`` query). ``ready`` gets the bound HTTP server."""
    handler = functools.partial(_Handler, directory=str(client_folder()))
    try:
        httpd = http.server.ThreadingHTTPServer((host, port), handler)
    except OSError as exc:
        raise InvalidInputError(f"--listen {host}:{port}: cannot listen there ({exc.strerror or exc})") from None
    with httpd:
        bound = httpd.server_address[1]
        print(f"hair live client: open http://{'localhost' if host in ('127.0.0.1', '0.0.0.0') else host}:{bound}/"
              f"?server={server} in the headset's browser (WebXR needs localhost or HTTPS: on a Quest over USB, "
              f"adb reverse tcp:{bound} tcp:{bound} and the same for hair live's port); serve hair live with "
              f"--frame openxr --answer-frame headset; Ctrl-C ends", file=sys.stderr, flush=True)
        if ready is not None:
            ready(httpd)
        try:
            httpd.serve_forever()
        except KeyboardInterrupt:
            pass
