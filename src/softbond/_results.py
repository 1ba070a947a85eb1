"""Shared conversions for frozen result objects: table, CSV, JSON."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._io import atomic_write

__all__ = ["TableResult", "format_csv", "jsonable"]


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


class TableResult:
    """Mixin for frozen results that are tables of columns plus metadata.

    Subclasses implement :meth:`columns` (ordered name → 1-D array) and
    :meth:`metadata` (JSON-able dict).
    """

    def columns(self) -> dict[str, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def metadata(self) -> dict[str, Any]:
        return {}

    def to_dict(self) -> dict[str, Any]:
        """Columns and metadata as one plain dict."""
        return {"metadata": jsonable(self.metadata()),
                "columns": {k: jsonable(np.asarray(v)) for k, v in self.columns().items()}}

    def to_dataframe(self):
        """The columns as a :class:`pandas.DataFrame` (metadata in ``.attrs``)."""
        import pandas as pd

        df = pd.DataFrame({k: np.asarray(v) for k, v in self.columns().items()})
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
