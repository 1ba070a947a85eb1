"""A sweep's result: the chunks' arrays as an xarray Dataset, and its netCDF file.

:func:`build_dataset` lays the flat chunks out on the grid with their
coordinates, long names, units, flags and the spec in the attributes;
:func:`write_netcdf` writes it atomically; :func:`open_result` reads it back.
The files of the parts directory are :mod:`.store`'s.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from .._io import atomic_path
from ..errors import SolverError
from .types import (
    _FLAG_VARIABLES,
    _RELAX_OUTPUTS,
    _RESLIDE_OUTPUTS,
    _STEADY_OUTPUTS,
    _VARIABLE_ATTRS,
    EVENT_CODES,
    FILL_VALUE,
    RESLIDE_EVENT_CODES,
    SweepSpec,
    axis_long_name,
)

#: the largest dataset written as netCDF-3 (64-bit offset, CDF-2), bytes: that format
#: holds variables up to 4 GiB, and scipy writes it in a few ms (2 ms for a 9-variable
#: sweep, where h5netcdf's netCDF-4 takes 40 ms, 5 ms a variable, on HDF5 dimension
#: scales); larger datasets are written as netCDF-4 (HDF5, h5netcdf). xarray, netCDF-C
#: (ncdump), MATLAB and R read both.
NETCDF3_MAX_BYTES = 2**31


def flat_arrays(spec: SweepSpec, chunk: Callable[[int], dict[str, np.ndarray]]
                ) -> dict[str, np.ndarray]:
    """Every output variable over the flat grid, from ``chunk(k)`` for each chunk *k*."""
    extra = spec.extra_coords()
    variables = spec.variables()
    flat = {}
    for name, edims in variables.items():
        shape = (spec.n_points, *(len(extra[d]) for d in edims))
        flat[name] = np.zeros(shape, np.int8) if name in _FLAG_VARIABLES else np.empty(shape)
    covered = np.zeros(spec.n_points, dtype=np.int64)
    for k in range(spec.n_chunks):
        a, b = spec.chunk_bounds(k)
        arrays = chunk(k)
        for name in variables:
            flat[name][a:b] = arrays[name]
        covered[a:b] += 1
    if not np.all(covered == 1):  # pragma: no cover - guaranteed by chunk_bounds
        raise SolverError("chunks do not cover the grid exactly once")
    return flat


def build_dataset(spec: SweepSpec, flat: dict[str, np.ndarray],
                  messages: Iterable[tuple[int, str]] = ()):
    """The result as an :class:`xarray.Dataset` from the flat arrays of :func:`flat_arrays`.

    Dimensions: the grid axes in spec order, then ``V_hat`` (steady
    velocities), ``t_hat`` (observation times), ``fraction`` or
    ``hold_time`` (re-slide hold durations) as the variable needs.
    Float variables are NaN where the quantity does not exist;
    ``event`` (``reslide_event`` for the re-slide outputs) says why.
    Attributes: ``units = "1"`` (dimensionless) and ``long_name`` on
    every variable and coordinate (``flag_values``/``flag_meanings`` on
    the int8 ``event``, ``reslide_event`` and ``interior_peak``), the
    spec (TOML and normalised JSON) and its hash, counts of each event
    (``n_completed``, ..., ``n_reslide_completed``, ...) and the first
    solver *messages* (flat index, text).
    """
    import xarray as xr

    data_vars = {}
    for name, edims in spec.variables().items():
        arr = flat[name].reshape((*spec.shape, *flat[name].shape[1:]))
        long = _RELAX_OUTPUTS.get(name) or _RESLIDE_OUTPUTS.get(name) or next(
            ln for (v, ln) in _STEADY_OUTPUTS.values() if v == name)
        attrs = {"long_name": long, "units": "1", **_VARIABLE_ATTRS.get(name, {})}
        if name in _FLAG_VARIABLES:
            codes = _FLAG_VARIABLES[name]
            attrs = {"long_name": long,
                     "flag_values": np.array(list(codes.values()), np.int8),
                     "flag_meanings": " ".join(codes)}
        data_vars[name] = xr.Variable((*spec.dims, *edims), arr, attrs)
    return xr.Dataset(data_vars, _coords(spec), _attrs(spec, flat, list(messages)))


def _coords(spec: SweepSpec) -> dict[str, Any]:
    """Coordinates of the grid axes and of the extra dimensions, with attributes."""
    import xarray as xr

    coords = {}
    for a in spec.axes:
        coords[a.name] = xr.Variable(a.name, np.asarray(a.values),
                                     {"long_name": axis_long_name(a.name), "units": "1",
                                      "spacing": a.spacing})
    long_extra = {"V_hat": "steady sliding velocity V/V*",
                  "t_hat": "time since the stop t/t*",
                  "fraction": "fraction of sigma0(V0)"}
    if spec.reslide is not None:
        long_extra["hold_time"] = ("hold duration kappa t_h = t_h/t* (relaxation time)"
                                   if spec.reslide.relax_units
                                   else "hold duration t_h/tau_w")
    for d, vals in spec.extra_coords().items():
        coords[d] = xr.Variable(d, np.asarray(vals), {"long_name": long_extra[d],
                                                      "units": "1"})
    return coords


def _attrs(spec: SweepSpec, flat: dict[str, np.ndarray],
           messages: list[tuple[int, str]]) -> dict[str, Any]:
    """Global attributes: the spec, its hash, event counts, the first solver errors."""
    attrs = {
        "title": spec.title or "softbond parameter sweep",
        "Conventions": "CF-1.8",
        "source": "softbond sweep (strong bond model of Singh & Juvekar)",
        "softbond_version": _version(),
        "spec_hash": spec.hash,
        "spec_toml": spec.text,
        "spec_json": json.dumps(spec.to_dict(), sort_keys=True),
        "spec_file": spec.source,
        "base_params": json.dumps(spec.base.to_dict()),
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
        "n_points": spec.n_points,
        "n_chunks": spec.n_chunks,
        "chunk_size": spec.chunk_size,
    }
    if "event" in flat:
        for name, code in EVENT_CODES.items():
            attrs[f"n_{name}"] = int(np.count_nonzero(flat["event"] == code))
    if "reslide_event" in flat:
        for name, code in RESLIDE_EVENT_CODES.items():
            attrs[f"n_reslide_{name}"] = int(np.count_nonzero(flat["reslide_event"] == code))
    errs = [f"{i}: {m}" for i, m in sorted(messages)[:5]]
    if errs:
        attrs["solver_errors"] = "\n".join(errs)
    return attrs


def write_netcdf(ds, out: str | os.PathLike[str]) -> None:
    """Write a sweep's dataset to *out* atomically (a temporary file renamed onto it).

    Masked values are written as ``_FillValue`` (``FILL_VALUE``), so the
    file holds no NaN; :func:`open_result` (or ``xarray.open_dataset``)
    reads them back as NaN.
    """
    encoding = {}
    for name, var in {**ds.coords, **ds.data_vars}.items():
        if var.dtype.kind == "f":
            encoding[name] = {"_FillValue": FILL_VALUE if name in ds.data_vars else None}
    # xarray takes its write lock from the active dask scheduler: with a
    # distributed client that is a distributed.Lock, a round trip to the
    # scheduler per variable written (25 ms of a 320-point sweep's 250);
    # this dataset is in memory, so this process's own lock is the one
    with atomic_path(out) as tmp, _local_dask_scheduler():
        ds.to_netcdf(tmp, engine=netcdf_engine(ds), encoding=encoding)


def netcdf_engine(ds) -> str:
    """The xarray engine a sweep's dataset *ds* is written with: ``"scipy"`` (netCDF-3,
    64-bit offset) up to ``NETCDF3_MAX_BYTES``, ``"h5netcdf"`` (netCDF-4) beyond."""
    return "scipy" if ds.nbytes <= NETCDF3_MAX_BYTES else "h5netcdf"


def _local_dask_scheduler():
    """dask's synchronous scheduler for the block (a context manager; none without dask)."""
    try:
        import dask
    except ImportError:  # pragma: no cover - the sweep extra installs dask
        return contextlib.nullcontext()
    return dask.config.set(scheduler="synchronous")


def _version() -> str:
    from .. import __version__

    return __version__


def open_result(path: str | os.PathLike[str]):
    """Open a sweep's netCDF file as an :class:`xarray.Dataset` (loaded into memory).

    Fill values come back as NaN, exactly as :meth:`SweepRun.dataset` had them.
    """
    import xarray as xr

    with xr.open_dataset(path) as ds:  # netCDF-3 or -4 (see netcdf_engine)
        return ds.load()


def is_result_of(out: str | os.PathLike[str], spec: SweepSpec) -> bool:
    """True if *out* is a netCDF file holding *spec*'s result (its header's hash)."""
    if not os.path.isfile(out):
        return False
    try:
        import xarray as xr

        with xr.open_dataset(out, decode_cf=False) as f:  # the header only
            h = f.attrs.get("spec_hash")
    except Exception:
        return False
    if isinstance(h, bytes):
        h = h.decode()
    return h == spec.hash
