"""``softbond explore``: the interactive explorer in a browser."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading

HELP = "an interactive explorer of the model in the browser (needs the [explore] extra)"
DESCRIPTION = """\
Start a local web page (Panel) with sliders for the six bond parameters, V0_hat and
kappa, and linked views of the steady friction law (extrema and folds), the relaxation
after a stop, bond fractions and ages, and on request the time-dependent model. Binds
127.0.0.1 unless told otherwise.
"""


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1); a non-loopback address also "
                        "needs --allow-remote")
    p.add_argument("--port", type=int, default=5006, help="TCP port (default 5006; 0: a free one)")
    p.add_argument("--allow-remote", action="store_true",
                   help="permit a --host other than loopback: the page is then open to anyone "
                        "who can reach the address")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser tab")
    p.add_argument("--preset", default="base", metavar="NAME",
                   help="parameter set to start from (default base)")


@contextlib.contextmanager
def _signals_kept():
    """Keep the program's SIGINT handler (Ctrl-C: ``softbond: interrupted``, 130):
    Panel's server installs its own, which stops the loop and ends the program with
    status 0, as if it had finished."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.getsignal(signal.SIGINT) if main else None
    try:
        yield
    finally:
        if main and old is not None and signal.getsignal(signal.SIGINT) is not old:
            signal.signal(signal.SIGINT, old)


def _quiet_logs() -> None:
    """The server's log on stderr: one line per refused request (``softbond explore:
    ...``), no access log of each 4xx answer."""
    import logging

    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("softbond explore: %(message)s"))
    ours = logging.getLogger("softbond.explore")
    if not ours.handlers:
        ours.addHandler(handler)
    ours.propagate = False
    ours.setLevel(logging.INFO)
    logging.getLogger("tornado.access").setLevel(logging.ERROR)


def run(args: argparse.Namespace) -> int:
    from ..explore import serve
    from ..explore._server import run as run_server

    _quiet_logs()

    with _signals_kept():
        server = serve(host=args.host, port=args.port, show=False, preset=args.preset,
                       start=False, allow_remote=args.allow_remote)
    host = f"[{args.host}]" if ":" in args.host else args.host
    if args.allow_remote and not args.host.startswith("127."):
        print(f"softbond explore: warning: serving on {args.host}, open to anyone who can "
              "reach it", file=sys.stderr)
    print(f"softbond explore: http://{host}:{server.port}/explore (Ctrl-C to stop)",
          file=sys.stderr, flush=True)
    run_server(server, show=not args.no_browser)
    return 0
