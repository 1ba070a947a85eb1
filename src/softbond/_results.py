"""Shared behaviour of frozen result objects: table, CSV, JSON, a short
``repr``, an HTML view for notebooks and ``.plot()``.

:class:`ResultRepr` gives every result a ``__repr__`` of at most
:data:`MAX_REPR_LINES` lines (what it is and its key numbers; arrays as
shape and range, never their values) and a ``_repr_html_`` table with the
same content; :class:`TableResult` adds the table conversions and
``plot(ax=None, ...)``, which calls the plotting layer (imported lazily).
"""

from __future__ import annotations

import csv
import dataclasses
import html
import importlib
import io
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._io import atomic_write

__all__ = ["MAX_REPR_LINES", "BoolArray", "FloatArray", "IntArray", "ResultRepr", "TableResult",
           "format_csv", "format_value", "jsonable"]

#: The array types of results' fields (columns, and matrices such as a covariance).
FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: The most lines a result's ``repr`` has.
MAX_REPR_LINES = 15


def jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, dataclasses with ``to_dict`` and
    non-finite floats into something :mod:`json` writes portably."""
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return jsonable(value.to_dict())
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        if math.isfinite(v):
            return v
        return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def format_csv(columns: Mapping[str, Any]) -> str:
    """Columns (equal-length 1-D arrays) as CSV text with a header; floats
    written with 17 significant digits so they read back exactly."""
    names = list(columns)
    arrays = [np.atleast_1d(np.asarray(columns[n])) for n in names]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(names)
    for row in zip(*arrays, strict=True):
        writer.writerow([_fmt(v) for v in row])
    return buf.getvalue()


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer,)):
        return str(int(v))
    return str(v)


def format_value(v: Any, *, width: int = 96) -> str:
    """A short text for one value in a ``repr``: numbers with 6 significant
    digits, arrays as shape and range, long texts cut at *width* characters."""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if isinstance(v, np.ndarray):
        return _format_array(v)
    if isinstance(v, ResultRepr):  # a nested result: its title line
        text = repr(v).splitlines()[0]
    elif isinstance(v, str):
        text = v
    elif isinstance(v, (list, tuple)) and any(isinstance(x, ResultRepr) for x in v):
        kinds = sorted({type(x).__name__ for x in v})
        text = f"{len(v)} × {', '.join(kinds)}"
    elif isinstance(v, (list, tuple)) and len(v) > 6:
        text = f"{type(v).__name__} of {len(v)}"
    else:
        text = repr(v) if isinstance(v, (list, tuple, type(None))) else _short_object(v)
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 1] + "…"


def _format_array(a: np.ndarray) -> str:
    if a.ndim == 0:
        return format_value(a.item())
    if a.size == 0:
        return f"array{a.shape} (empty)"
    if a.ndim == 1 and a.size <= 4:
        body = ", ".join(format_value(x) for x in a.tolist())
        return f"[{body}]"
    if np.issubdtype(a.dtype, np.number) and not np.issubdtype(a.dtype, np.complexfloating):
        finite = a[np.isfinite(a)] if np.issubdtype(a.dtype, np.floating) else a
        span = (f"{format_value(finite.min())} … {format_value(finite.max())}"
                if finite.size else "no finite values")
        return f"{a.size} values, {span}" if a.ndim == 1 else f"array{a.shape}, {span}"
    return f"array{a.shape} of {a.dtype}"


def _short_object(v: Any) -> str:
    if isinstance(v, np.generic):
        return format_value(v.item())
    r = repr(v)
    return r if "\n" not in r else type(v).__name__


class ResultRepr:
    """Mixin: a short ``repr`` and an HTML table for notebooks.

    The lines are :meth:`_repr_items` — by default the public dataclass
    fields shown in ``repr`` — after a title from :meth:`_repr_title`.
    Subclasses override either to show their key numbers. A dataclass
    subclass keeps this ``__repr__`` (the decorator does not replace a
    ``__repr__`` the class body already has, which :meth:`__init_subclass__`
    provides).
    """

    __slots__ = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "__repr__" not in cls.__dict__:
            cls.__repr__ = ResultRepr.__repr__  # type: ignore[method-assign]

    def _repr_title(self) -> str:
        return ""

    def _repr_items(self) -> list[tuple[str, Any]]:
        if not dataclasses.is_dataclass(self):
            return []
        return [(f.name, getattr(self, f.name)) for f in dataclasses.fields(self)
                if f.repr and not f.name.startswith("_")]

    def _repr_lines(self) -> tuple[str, list[tuple[str, str]]]:
        title = type(self).__name__
        extra = self._repr_title()
        if extra:
            title = f"{title}: {extra}"
        items = [(k, format_value(v)) for k, v in self._repr_items()]
        room = MAX_REPR_LINES - 1
        if len(items) > room:
            hidden = len(items) - room + 1
            items = [*items[: room - 1], ("…", f"{hidden} more")]
        return title, items

    def __repr__(self) -> str:
        title, items = self._repr_lines()
        if not items:
            return f"<{title}>"
        w = max(len(k) for k, _ in items)
        return "\n".join([f"<{title}>", *(f"  {k:<{w}} : {v}" for k, v in items)])

    def _repr_html_(self) -> str:
        title, items = self._repr_lines()
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                       f"<td style='text-align:left'>{html.escape(v)}</td></tr>"
                       for k, v in items)
        return (f"<div class='softbond-result'><strong>{html.escape(title)}</strong>"
                f"<table>{rows}</table></div>")


class Plottable:
    """Mixin: ``plot(ax=None, **kwargs)`` through a function of
    :mod:`softbond.plotting` named by the class attribute ``_plot_function``."""

    __slots__ = ()
    _plot_function: str = ""

    def plot(self, ax=None, **kwargs: Any):
        """Plot this result; returns the matplotlib Figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or sequence of Axes, optional
            Where to draw (a new figure if omitted).
        **kwargs
            Passed to the plotting function (see :mod:`softbond.plotting`).
        """
        if not self._plot_function:
            from .errors import SoftbondError

            raise SoftbondError(f"{type(self).__name__} has no plot")
        plotting = importlib.import_module("softbond.plotting")
        return getattr(plotting, self._plot_function)(self, ax=ax, **kwargs)


def require_pandas():
    """Import pandas, or raise :class:`~softbond.errors.OptionalDependencyError`
    naming the extra that installs it."""
    try:
        import pandas as pd
    except ImportError as exc:
        from .errors import OptionalDependencyError

        raise OptionalDependencyError(
            "this needs pandas, which is optional: pip install 'softbond[pandas]'") from exc
    return pd


class TableResult(ResultRepr, Plottable):
    """Mixin for frozen results that are tables of columns plus metadata.

    Subclasses implement :meth:`columns` (ordered name → 1-D array) and
    :meth:`metadata` (JSON-able dict).
    """

    __slots__ = ()
    #: column -> attribute whose value multiplies it before the SI conversion,
    #: for columns in another scale than the relaxation's (a Simulation's
    #: t_hat is in tau_w = kappa t*, its x_hat in V* tau_w = kappa sigma*/K_b)
    _si_rescale: tuple[tuple[str, str], ...] = ()

    def columns(self) -> dict[str, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def metadata(self) -> dict[str, Any]:
        return {}

    def to_dict(self) -> dict[str, Any]:
        """Columns and metadata as one plain dict."""
        return {"metadata": jsonable(self.metadata()),
                "columns": {k: jsonable(np.asarray(v)) for k, v in self.columns().items()}}

    def si_columns(self, system=None) -> dict[str, np.ndarray]:
        """:meth:`columns` followed by their SI twins (``t_s``, ``sigma_Pa``,
        ``V_m_per_s``, ...), from *system* or the result's own ``system``.

        Parameters
        ----------
        system : softbond.PhysicalSystem, optional
            The physical scales; required unless the result carries them.
        """
        system = system if system is not None else getattr(self, "system", None)
        if system is None:
            from .errors import ParameterError

            raise ParameterError("units='SI' needs the physical scales: pass system= "
                                 "(a softbond.PhysicalSystem, e.g. sb.experiment("
                                 "'gelatin-5pct').system)")
        cols = self.columns()
        scaled = {k: np.asarray(cols[k]) * getattr(self, a)
                  for k, a in self._si_rescale if k in cols}
        out = system.with_si_columns({**cols, **scaled})
        out.update({k: np.asarray(cols[k]) for k in scaled})  # the dimensionless ones as they were
        return out

    def to_dataframe(self, units: str = "dimensionless", *, system=None):
        """The columns as a :class:`pandas.DataFrame` (metadata in ``.attrs``).

        Parameters
        ----------
        units : {"dimensionless", "SI"}
            ``"SI"`` appends the SI twin of each dimensionless column (see
            :meth:`si_columns`); it needs the physical scales.
        system : softbond.PhysicalSystem, optional
            The scales for ``units="SI"``.

        Raises
        ------
        OptionalDependencyError
            If pandas is not installed (``pip install 'softbond[pandas]'``).
        """
        if units not in ("dimensionless", "SI"):
            from .errors import ParameterError

            raise ParameterError(f"units must be 'dimensionless' or 'SI'; got {units!r}")
        pd = require_pandas()
        cols = self.si_columns(system) if units == "SI" else self.columns()
        df = pd.DataFrame({k: np.asarray(v) for k, v in cols.items()})
        df.attrs.update(jsonable(self.metadata()))
        return df

    def to_csv(self, path: str | os.PathLike[str] | None = None) -> str:
        """CSV text of the columns; written atomically to *path* if given."""
        text = format_csv(self.columns())
        if path is not None:
            with atomic_write(path) as fh:
                fh.write(text)
        return text

    def to_json(self, path: str | os.PathLike[str] | None = None) -> str:
        """JSON text of :meth:`to_dict`; written atomically to *path* if given."""
        text = json.dumps(self.to_dict(), indent=1)
        if path is not None:
            with atomic_write(path) as fh:
                fh.write(text)
        return text
