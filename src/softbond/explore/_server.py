"""A local Bokeh/Panel server for the explorer, bound to loopback by default.

Who may talk to it: the page's websocket is accepted from the origins of
the host it serves, with its port, and only those: ``localhost`` and
``127.0.0.1`` (and the bound name) for a loopback bind; any host name with
the server's port when a remote bind is allowed. The ``Host`` header of
every request is held to the same names (a page of another site that a
DNS rebinding points at the port is refused). A malformed request (a
websocket upgrade without Bokeh's subprotocol, a session id that is not
one) is refused with 400 and one line in the log, logger
``softbond.explore``, without a traceback.
"""

from __future__ import annotations

import functools
import ipaddress
import logging
from typing import Any
from urllib.parse import urlparse

from ..errors import ParameterError

__all__ = ["allowed_hosts", "is_loopback", "run", "serve"]

log = logging.getLogger("softbond.explore")


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _netloc(name: str, port: int) -> str:
    return f"[{name}]:{port}" if ":" in name else f"{name}:{port}"


def allowed_hosts(host: str, port: int, allow_remote: bool) -> frozenset[str] | None:
    """The ``HOST:PORT`` names (lower case) a request may carry as its Host and
    Origin; None (any name, *port* only) for a remote bind that was allowed."""
    if not is_loopback(host):
        return None if allow_remote else frozenset({_netloc(host.lower(), port)})
    names = {"localhost", "127.0.0.1", host.lower()}
    if host == "::1":
        names.add("::1")
    return frozenset(_netloc(n, port) for n in names)


def _host_ok(netloc: str, allowed: frozenset[str] | None, port: int) -> bool:
    netloc = netloc.lower()
    if allowed is None:
        return netloc.rpartition(":")[2] == str(port)
    return netloc in allowed


def _origin_ok(origin: str, allowed: frozenset[str] | None, port: int) -> bool:
    try:
        parsed = urlparse(origin)
        netloc = parsed.netloc
        if parsed.scheme not in ("http", "https") or not netloc:
            return False
        if parsed.port is None:  # no port: the scheme's, never the server's
            netloc = f"{netloc}:{443 if parsed.scheme == 'https' else 80}"
    except ValueError:  # a port out of range, brackets unbalanced
        return False
    return _host_ok(netloc, allowed, port)


def _client_fault(exc: BaseException | None) -> bool:
    """True for the errors a malformed request raises in Bokeh's handlers."""
    from bokeh.protocol.exceptions import ProtocolError

    return isinstance(exc, (ProtocolError, ValueError, UnicodeError, KeyError))


@functools.cache
def _guarded(handler: type, allowed: frozenset[str] | None, port: int) -> type:
    """*handler* (a tornado RequestHandler class) held to the allowed hosts and
    origins, answering 400 with one log line to a malformed request."""
    from tornado.web import HTTPError

    class Guarded(handler):  # type: ignore[misc, valid-type]
        def prepare(self):
            if not _host_ok(self.request.host, allowed, port):
                log.warning("refused %s %s from %s: Host %r is not this server's",
                            self.request.method, self.request.path, self.request.remote_ip,
                            self.request.host)
                raise HTTPError(403)
            return super().prepare()

        def check_origin(self, origin: str) -> bool:
            if _origin_ok(origin, allowed, port):
                return True
            log.warning("refused a websocket from %s: origin %r is not this server's",
                        self.request.remote_ip, origin)
            return False

        def log_exception(self, typ, value, tb) -> None:
            if isinstance(value, HTTPError) and value.status_code < 500:
                return  # said where it was raised
            if _client_fault(value):
                log.warning("refused %s %s from %s: %s", self.request.method,
                            self.request.path, self.request.remote_ip, value or typ.__name__)
                return
            super().log_exception(typ, value, tb)

        def send_error(self, status_code: int = 500, **kwargs: Any) -> None:
            exc = kwargs.get("exc_info", (None, None, None))[1]
            if status_code == 500 and _client_fault(exc):
                status_code = 400
            super().send_error(status_code, **kwargs)

    Guarded.__name__ = Guarded.__qualname__ = f"Guarded{handler.__name__}"
    return Guarded


def _guard(server: Any, allowed: frozenset[str] | None) -> None:
    """Hold every handler of *server*'s tornado application to the allowed hosts."""
    from tornado.web import RequestHandler

    app = server._tornado
    port = server.port
    # Bokeh's own origin check, for its handlers that consult it
    app._websocket_origins = set(allowed) if allowed is not None else {f"*:{port}"}
    for rule in app.wildcard_router.rules:
        if isinstance(rule.target, type) and issubclass(rule.target, RequestHandler):
            rule.target = _guarded(rule.target, allowed, port)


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
    _check_bindable(host, port)
    server = _panel_server(pn, app_module, host, port, preset)
    # the port is bound now (a free one if 0 was asked): the origins name it
    _guard(server, allowed_hosts(host, server.port, allow_remote))
    if start:
        run(server, show=show)
    return server


def _check_bindable(host: str, port: int) -> None:
    """Refuse an address this machine cannot serve on (not one of its own, a port in
    use), with the reason; tornado's own attempt leaks its socket when it fails."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                   flags=socket.AI_PASSIVE)
    except (OSError, UnicodeError) as exc:
        raise ParameterError(f"host {host!r}: not an address or a known host name "
                             f"({exc})") from None
    for family, kind, proto, _, addr in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind(addr)
        except OSError as exc:
            raise ParameterError(f"cannot serve on {host} port {port}: "
                                 f"{exc.strerror or exc}") from None


def _panel_server(pn: Any, app_module: Any, host: str, port: int, preset: str) -> Any:
    return pn.serve(
        {"explore": lambda: app_module.app(preset)},
        port=port, address=host, websocket_origin=[f"localhost:{port or 80}"], show=False,
        start=False,
        title="softbond explore", verbose=False, threaded=False)


def run(server: Any, *, show: bool) -> None:
    """Start *server* and its event loop (blocks until the loop stops, or until
    an interrupt, which stops the server and propagates); with *show*, open the
    page in a browser tab."""
    server.start()
    if show:
        server.io_loop.add_callback(server.show, "/explore")
    try:
        server.io_loop.start()
    finally:
        server.stop()
