"""An interactive explorer of the strong bond model (``softbond explore``).

A Panel (HoloViz) page: sliders for the six bond parameters, V̂0 and κ, a
preset chooser, and linked views of the steady friction law with its
extrema and folds, the relaxation after a stop, the bond fractions and age
distribution, and on request the time-dependent model; the numbers a paper
quotes beside them; downloads of the parameters (TOML for ``--params``)
and of the curves (CSV).

Panel and Bokeh (the ``[explore]`` extra) are imported only when the page
is built: :func:`app` for a notebook or ``panel serve``, :func:`serve` for
a local server (what the command runs). The curves and numbers themselves
come from :mod:`softbond.explore._model`, which needs neither.
"""

from __future__ import annotations

from typing import Any

__all__ = ["app", "serve"]

_MISSING = ("softbond explore needs Panel and Bokeh, the [explore] extra: "
            "python -m pip install 'softbond[explore]'")


def _app_module():
    try:
        from . import _app
    except ImportError as exc:
        if exc.name and exc.name.partition(".")[0] in ("panel", "bokeh", "param"):
            from ..errors import SoftbondError

            raise SoftbondError(f"{_MISSING} ({exc})") from None
        raise
    return _app


def app(preset: str = "base") -> Any:
    """The explorer page as a Panel layout, starting from *preset*.

    In a notebook: ``import panel as pn; pn.extension(); softbond.explore.app()``;
    in a script for ``panel serve``: ``softbond.explore.app().servable()``.
    """
    return _app_module().app(preset)


def serve(*, host: str = "127.0.0.1", port: int = 5006, show: bool = True,
          preset: str = "base", start: bool = True, allow_remote: bool = False) -> Any:
    """Serve the explorer on *host*:*port* (one page per browser session).

    Parameters
    ----------
    host : str
        Address to bind; a loopback address unless *allow_remote*, since
        the page runs computations for anyone who can reach it.
    port : int
        TCP port, 0 for a free one.
    show : bool
        Open a browser tab.
    preset : str
        The parameter set the page starts from.
    start : bool
        Run the server's event loop (blocks); False returns the server
        unstarted (tests).
    allow_remote : bool
        Permit a non-loopback *host*.

    Returns
    -------
    bokeh.server.server.Server
    """
    from ._server import serve as _serve

    return _serve(_app_module(), host=host, port=port, show=show, preset=preset, start=start,
                  allow_remote=allow_remote)
