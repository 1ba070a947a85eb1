"""A local Bokeh/Panel server for the explorer, bound to loopback by default."""

from __future__ import annotations

import ipaddress
from typing import Any

from ..errors import ParameterError

__all__ = ["is_loopback", "run", "serve"]


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def serve(app_module: Any, *, host: str, port: int, show: bool, preset: str, start: bool,
          allow_remote: bool) -> Any:
    """Start (or, with ``start=False``, build) the server; see
    :func:`softbond.explore.serve`."""
    import panel as pn

    from ..inputs.experiments import experiment

    if not isinstance(host, str) or not host:
        raise ParameterError(f"host must be an address or host name; got {host!r}")
    if not is_loopback(host) and not allow_remote:
        raise ParameterError(
            f"host {host!r} is not a loopback address: anyone who can reach it could use the "
            "explorer (and its computing time); pass allow_remote (--allow-remote) to do so")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ParameterError(f"port must be an integer in [0, 65535] (0: a free port); "
                             f"got {port!r}")
    experiment(preset)  # an unknown preset fails here, naming the presets
    origins = "*" if allow_remote else [host, "localhost", "127.0.0.1"]
    server = pn.serve(
        {"explore": lambda: app_module.app(preset)},
        port=port, address=host, websocket_origin=origins, show=False, start=False,
        title="softbond explore", verbose=False, threaded=False)
    if start:
        run(server, show=show)
    return server


def run(server: Any, *, show: bool) -> None:
    """Start *server* and its event loop (blocks until the loop stops); with
    *show*, open the page in a browser tab."""
    server.start()
    if show:
        server.io_loop.add_callback(server.show, "/explore")
    server.io_loop.start()
