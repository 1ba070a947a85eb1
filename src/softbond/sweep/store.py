"""The sweep's store: finished chunks in ``OUT.parts/``, its manifest and log, the netCDF file.

:class:`PartsStore` knows files only; :class:`softbond.sweep.SweepRun`
adds the running.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import io
import json
import os
import shutil
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_path, atomic_write
from ..errors import ConfigError, SoftbondWarning, SolverError
from . import _verify
from .types import (
    _FLAG_VARIABLES,
    _RELAX_OUTPUTS,
    _RESLIDE_OUTPUTS,
    _STEADY_OUTPUTS,
    _VARIABLE_ATTRS,
    EVENT_CODES,
    FILL_VALUE,
    FORMAT_VERSION,
    RESLIDE_EVENT_CODES,
    SweepSpec,
    axis_long_name,
)

#: least seconds between two rewrites of the manifest while chunks come in, s
_MANIFEST_SECONDS = 1.0


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


class PartsStore:
    """The parts directory ``<out>.parts/`` of a sweep and its assembly into *out*.

    Parameters
    ----------
    spec : SweepSpec
        What is computed.
    out : path
        The netCDF file to assemble.
    fresh : bool
        Discard a parts directory left by an earlier run (of any spec).
    """

    def __init__(self, spec: SweepSpec, out: str | os.PathLike[str], *,
                 fresh: bool = False) -> None:
        self.spec = spec
        self.out = Path(out)
        self.parts = self.out.with_name(self.out.name + ".parts")
        self.fresh = fresh
        self._lock_fh = None
        self._man: dict[str, Any] = {}
        self.computed: list[int] = []  # chunks computed by this run
        self.reused = 0  # chunks found on disk
        self.run_id = ""
        self.messages: list[tuple[int, str]] = []
        # arrays of the chunks this run computed, so that assembly need not read them back
        self._results: dict[int, dict[str, np.ndarray]] = {}
        self._man_written = -np.inf  # time.monotonic() of the last manifest write

    # -- parts directory --------------------------------------------------------
    def _part(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.npz"

    def manifest(self) -> dict[str, Any] | None:
        """The parts directory's manifest (None if there is none).

        Raises
        ------
        ConfigError
            If it is damaged (not UTF-8, not JSON, not of the manifest's
            shape); the next run rebuilds it from the chunk files.
        """
        man, why = _verify.read_manifest(self.parts / "manifest.json")
        if why is not None:
            raise ConfigError(f"{self.parts}/manifest.json is damaged ({why}); running the "
                              "sweep again rebuilds it from the chunk files")
        return man

    def log(self) -> list[dict[str, Any]]:
        """Entries of ``log.jsonl`` (torn or damaged lines are skipped)."""
        return _verify.read_log(self.parts / "log.jsonl")[0]

    def done_chunks(self) -> set[int]:
        """Chunk numbers with a verified file on disk.

        A file counts if its SHA-256 matches the manifest's record or, when
        it does not or the manifest has none (a kill between the two writes,
        a rebuilt manifest), if its contents check out
        (:func:`_verify.chunk_problem`: names, shapes, dtypes, spec hash,
        index range, and each array's zip CRC).
        Damaged files do not count; the next run recomputes them.
        """
        return set(self._verified_chunks()[0])

    def _chunk_files(self) -> dict[int, Path]:
        if not self.parts.is_dir():
            return {}
        files = {}
        for p in self.parts.glob("chunk-*.npz"):
            digits = p.stem.removeprefix("chunk-")
            if digits.isdigit() and 0 <= int(digits) < self.spec.n_chunks:
                files[int(digits)] = p
        return files

    def _verified_chunks(self) -> tuple[dict[int, str], dict[int, str]]:
        """({chunk: sha256} of the good files, {chunk: reason} of the damaged ones)."""
        man, _ = _verify.read_manifest(self.parts / "manifest.json")
        known = (man or {}).get("chunks", {}) if (man or {}).get("spec_hash") == \
            self.spec.hash else {}
        good: dict[int, str] = {}
        bad: dict[int, str] = {}
        for k, path in sorted(self._chunk_files().items()):
            try:
                digest = _verify.sha256_file(path)
            except OSError as exc:
                bad[k] = f"unreadable ({exc.strerror or exc})"
                continue
            if known.get(str(k)) == digest:
                good[k] = digest
                continue
            # no record (a kill between the chunk and the manifest), or a record that
            # does not match (the file or the record damaged): the contents decide,
            # every array read back through its zip CRC
            why = _verify.chunk_problem(path, self.spec, k)
            if why is None:
                good[k] = digest
            else:
                bad[k] = why
        return good, bad

    def is_up_to_date(self) -> bool:
        """True if *out* already holds this spec's complete result."""
        if not self.out.is_file() or self.parts.exists():
            return False
        try:
            import xarray as xr

            with xr.open_dataset(self.out, decode_cf=False) as f:  # the header only
                h = f.attrs.get("spec_hash")
        except Exception:
            return False
        if isinstance(h, bytes):
            h = h.decode()
        return h == self.spec.hash

    def _lock(self) -> None:
        import fcntl

        self.parts.mkdir(exist_ok=True)
        self._lock_fh = open(self.parts / "lock", "a")  # held while running
        try:
            fcntl.flock(self._lock_fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_fh.close()
            self._lock_fh = None
            raise ConfigError(f"another sweep is running into {self.parts}") from None

    def _open_parts(self) -> None:
        """Take the lock, then (only then) discard, verify and repair the parts."""
        self._lock()
        try:
            if self.fresh:  # under the lock: a running sweep's parts are never deleted
                for p in self.parts.iterdir():
                    if p.name != "lock":
                        shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
            for stale in self.parts.glob(".chunk-*"):  # temporaries of a killed run
                with contextlib.suppress(OSError):
                    stale.unlink()
            self._man = self._checked_manifest()
            good, bad = self._verified_chunks()
            for k in bad:
                with contextlib.suppress(OSError):
                    self._part(k).unlink()
            if bad:
                what = ", ".join(f"{k} ({why})" for k, why in list(bad.items())[:5])
                warnings.warn(f"{len(bad)} damaged chunk file(s) in {self.parts} discarded, "
                              f"to be recomputed: {what}", SoftbondWarning, stacklevel=3)
            self._man["chunks"] = {str(k): v for k, v in good.items()}
            self._write_manifest(self._man)
            self._repair_log()
        except BaseException:
            self._release()
            raise

    def _new_manifest(self) -> dict[str, Any]:
        return {"format": FORMAT_VERSION, "spec_hash": self.spec.hash,
                "spec": self.spec.to_dict(), "spec_toml": self.spec.text,
                "n_points": self.spec.n_points, "chunk_size": self.spec.chunk_size,
                "n_chunks": self.spec.n_chunks, "runs": [], "chunks": {}}

    def _checked_manifest(self) -> dict[str, Any]:
        """The manifest, or a new one; a damaged one is rebuilt if the chunks are ours."""
        man, why = _verify.read_manifest(self.parts / "manifest.json")
        if why is not None:
            other = {h for p in self._chunk_files().values()
                     if (h := _verify.chunk_spec_hash(p)) not in (None, self.spec.hash)}
            if other:
                raise ConfigError(
                    f"{self.parts}/manifest.json is damaged ({why}) and the chunk files "
                    f"there belong to another spec (hash {sorted(other)[0][:12]}); rerun "
                    "with --fresh to discard them, or choose another --out")
            warnings.warn(f"{self.parts}/manifest.json was damaged ({why}); rebuilt from "
                          "the chunk files", SoftbondWarning, stacklevel=4)
            man = self._new_manifest()
            man["rebuilt"] = _now()
            return man
        if man is None:
            return self._new_manifest()
        if man.get("spec_hash") != self.spec.hash:
            raise ConfigError(
                f"{self.parts} holds chunks of a different spec (hash "
                f"{str(man.get('spec_hash'))[:12]}, this spec {self.spec.hash[:12]}); "
                "rerun with --fresh to discard them, or choose another --out")
        return man

    def _repair_log(self) -> None:
        """Rewrite ``log.jsonl`` without damaged or torn lines (they would glue on)."""
        path = self.parts / "log.jsonl"
        entries, bad, torn = _verify.read_log(path)
        if not (bad or torn):
            return
        if bad:
            warnings.warn(f"{path}: {bad} damaged line(s) dropped", SoftbondWarning,
                          stacklevel=4)
        with atomic_write(path) as fh:
            fh.writelines(json.dumps(e) + "\n" for e in entries)

    def _release(self) -> None:
        if self._lock_fh is not None:
            self._lock_fh.close()
            self._lock_fh = None

    def _write_manifest(self, man: dict[str, Any]) -> None:
        text = json.dumps(man, indent=1)  # one write (json.dump writes piece by piece)
        with atomic_write(self.parts / "manifest.json") as fh:
            fh.write(text)
        self._man_written = time.monotonic()

    def _record_run(self, **entry: Any) -> None:
        runs = self._man.setdefault("runs", [])
        for r in runs:
            if r.get("run") == self.run_id:
                r.update(entry)
                break
        else:
            runs.append({"run": self.run_id, **entry})
        self._write_manifest(self._man)

    def _save(self, result: dict[str, Any]) -> None:
        """Chunk file (atomic), then its checksum in the manifest, then the log line.

        The manifest (the whole spec and every checksum so far) is rewritten
        at most every ``_MANIFEST_SECONDS`` while chunks come in, and always
        when the run's status is recorded (at its end, also on an
        interruption): a chunk whose checksum a hard kill kept out of the
        manifest is verified by its contents on resume
        (:meth:`done_chunks`), as after a kill between the two writes.
        """
        k = int(result["chunk"])
        if result["spec_hash"] != self.spec.hash:  # pragma: no cover - defensive
            raise SolverError(f"chunk {k} came back for a different spec")
        arrays = {n: result[n] for n in self.spec.variables()}
        buf = io.BytesIO()
        np.savez(buf, start=result["start"], stop=result["stop"],
                 spec_hash=np.array(self.spec.hash), **arrays)
        data = buf.getvalue()
        with atomic_path(self._part(k)) as tmp:
            tmp.write_bytes(data)
        self._man.setdefault("chunks", {})[str(k)] = hashlib.sha256(data).hexdigest()
        if time.monotonic() - self._man_written >= _MANIFEST_SECONDS:
            self._write_manifest(self._man)
        line = json.dumps({"run": self.run_id, "chunk": k, "start": int(result["start"]),
                           "stop": int(result["stop"]), "seconds": result["seconds"],
                           "messages": [list(m) for m in result["messages"]], "t": _now()})
        with open(self.parts / "log.jsonl", "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
        self.computed.append(k)
        self.messages.extend(result["messages"])
        self._results[k] = arrays

    # -- assembly ---------------------------------------------------------------
    def dataset(self):
        """The result as an :class:`xarray.Dataset` from the chunk files (all present).

        Dimensions: the grid axes in spec order, then ``V_hat`` (steady
        velocities), ``t_hat`` (observation times), ``fraction`` or
        ``hold_time`` (re-slide hold durations) as the variable needs.
        Float variables are NaN where the quantity does not exist;
        ``event`` (``reslide_event`` for the re-slide outputs) says why.
        Attributes: ``units = "1"`` (dimensionless) and ``long_name`` on
        every variable and coordinate (``flag_values``/``flag_meanings`` on
        the int8 ``event``, ``reslide_event`` and ``interior_peak``), the
        spec (TOML and normalised JSON) and its hash, and counts of each
        event (``n_completed``, ..., ``n_reslide_completed``, ...).

        Raises
        ------
        SolverError
            If a chunk file is missing or does not belong to this spec.
        """
        import xarray as xr

        spec = self.spec
        flat = self._load_chunks()
        variables = spec.variables()
        data_vars = {}
        for name, edims in variables.items():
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
        return xr.Dataset(data_vars, self._coords(), self._attrs(flat))

    def _load_chunks(self) -> dict[str, np.ndarray]:
        """Every output variable over the flat grid, from the chunk files.

        The chunks this run computed come from memory (the arrays that were
        saved), the others from their files.
        """
        spec = self.spec
        held = set(self._results)
        on_disk = self.done_chunks() if held != set(range(spec.n_chunks)) else set()
        missing = sorted(set(range(spec.n_chunks)) - held - on_disk)
        if missing:
            raise SolverError(f"{len(missing)} chunk(s) not computed yet (first: {missing[0]})")
        extra = spec.extra_coords()
        variables = spec.variables()
        flat = {}
        for name, edims in variables.items():
            shape = (spec.n_points, *(len(extra[d]) for d in edims))
            flat[name] = np.zeros(shape, np.int8) if name in _FLAG_VARIABLES \
                else np.empty(shape)
        covered = np.zeros(spec.n_points, dtype=np.int64)
        for k in range(spec.n_chunks):
            if k in held:
                a, b = spec.chunk_bounds(k)
                for name in variables:
                    flat[name][a:b] = self._results[k][name]
                covered[a:b] += 1
                continue
            path = self._part(k)
            try:
                with np.load(path) as z:
                    if str(z["spec_hash"]) != spec.hash:
                        raise SolverError(f"{path} belongs to another spec; delete it and "
                                          "run again")
                    a, b = int(z["start"]), int(z["stop"])
                    if (a, b) != spec.chunk_bounds(k):
                        raise SolverError(f"{path} covers [{a}, {b}), expected "
                                          f"{spec.chunk_bounds(k)}")
                    for name in variables:
                        flat[name][a:b] = z[name]
                    covered[a:b] += 1
            except (OSError, ValueError, KeyError) as exc:
                raise SolverError(f"{path} is unreadable ({exc}); delete it and run "
                                  "again") from None
        if not np.all(covered == 1):  # pragma: no cover - guaranteed by chunk_bounds
            raise SolverError("chunks do not cover the grid exactly once")
        return flat

    def _coords(self) -> dict[str, Any]:
        """Coordinates of the grid axes and of the extra dimensions, with attributes."""
        import xarray as xr

        spec = self.spec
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

    def _attrs(self, flat: dict[str, np.ndarray]) -> dict[str, Any]:
        """Global attributes: the spec, its hash, event counts, the first solver errors."""
        spec = self.spec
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
            "created": _now(),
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
        errs = [f"{i}: {m}" for i, m in self._all_messages()[:5]]
        if errs:
            attrs["solver_errors"] = "\n".join(errs)
        return attrs

    def _all_messages(self) -> list[tuple[int, str]]:
        out = []
        for e in self.log():
            out.extend(tuple(m) for m in e.get("messages", []))
        return sorted(set(out))

    def assemble(self, *, keep_parts: bool = False):
        """Write the netCDF file atomically from the chunk files; return the Dataset.

        Masked values are written as ``_FillValue`` (``FILL_VALUE``), so the
        file holds no NaN; :func:`open_result` (or ``xarray.open_dataset``)
        reads them back as NaN. The parts directory is removed afterwards
        unless *keep_parts*.
        """
        ds = self.dataset()
        encoding = {}
        for name, var in {**ds.coords, **ds.data_vars}.items():
            if var.dtype.kind == "f":
                encoding[name] = {"_FillValue": FILL_VALUE if name in ds.data_vars else None}
        # xarray takes its write lock from the active dask scheduler: with a
        # distributed client that is a distributed.Lock, a round trip to the
        # scheduler per variable written (25 ms of a 320-point sweep's 250);
        # this dataset is in memory, so this process's own lock is the one
        with atomic_path(self.out) as tmp, _local_dask_scheduler():
            ds.to_netcdf(tmp, engine=netcdf_engine(ds), encoding=encoding)
        self._results.clear()  # the dataset holds them now
        if not keep_parts:
            shutil.rmtree(self.parts, ignore_errors=True)
        return ds


#: the largest dataset written as netCDF-3 (64-bit offset, CDF-2), bytes: that format
#: holds variables up to 4 GiB, and scipy writes it in a few ms (2 ms for a 9-variable
#: sweep, where h5netcdf's netCDF-4 takes 40 ms, 5 ms a variable, on HDF5 dimension
#: scales); larger datasets are written as netCDF-4 (HDF5, h5netcdf). xarray, netCDF-C
#: (ncdump), MATLAB and R read both.
NETCDF3_MAX_BYTES = 2**31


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
