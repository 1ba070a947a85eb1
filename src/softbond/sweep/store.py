"""The sweep's parts directory ``OUT.parts/``: its lock, manifest, log and chunk files.

:class:`PartsStore` knows files only: it takes and holds the lock, keeps
the manifest (the spec, the SHA-256 of every chunk file it wrote, the runs)
and the log, verifies what an earlier run left (:mod:`._verify`), saves and
loads chunks, and removes, at the end, exactly the files it made. Building
the dataset and writing the netCDF file are :mod:`.assembly`'s; running the
chunks is :class:`~softbond.sweep.SweepRun`'s, which *has* a store.

What the store may delete, and never anything else:

- the files of its naming scheme in its own parts directory (never a
  symbolic link: ``OUT.parts`` that is one, or a link among its files, is
  refused before any work): ``manifest.json``, ``log.jsonl``, ``lock``, the
  chunk files the manifest records (or that were written or verified as
  this spec's by this run), and the temporaries of killed writers
  (``.chunk-*``, and those :func:`softbond._io.remove_stale_temporaries`
  recognises, the final netCDF file's ``.OUT.*.tmp.nc`` included);
- with ``fresh``, an earlier spec's chunk files as its manifest records
  them or as they name themselves (a readable chunk file carries its spec
  hash).

The directory itself is removed only when that leaves it empty; a file
the sweep did not make keeps it, with a warning. An input inside the parts
directory (the spec, a plot to write) is refused before any work.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import hashlib
import io
import json
import os
import re
import secrets
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write, remove_stale_temporaries
from ..errors import ConfigError, SoftbondWarning, SolverError
from . import _verify
from .types import FORMAT_VERSION, SweepSpec

#: least seconds between two rewrites of the manifest while chunks come in, s
_MANIFEST_SECONDS = 1.0

#: the names of a sweep's own files in its parts directory
_CHUNK_NAME = re.compile(r"^chunk-(\d{6})\.npz$")
_TEMP_NAME = re.compile(r"^\.chunk-\d{6}\.npz\.[0-9a-f]{8}\.tmp$")
_FIXED_NAMES = ("manifest.json", "log.jsonl", "lock")


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds")


def parts_dir(out: str | os.PathLike[str]) -> Path:
    """The parts directory of the sweep writing *out*: ``OUT.parts`` beside it."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


def check_outside_parts(out: str | os.PathLike[str],
                        paths: dict[str, str | os.PathLike[str] | None]) -> None:
    """Refuse, before any work, a file of the command inside the parts directory.

    Parameters
    ----------
    out : path
        The sweep's netCDF file.
    paths : mapping
        What each path is called in messages (``"SPEC.toml"``, ``"--plot"``)
        -> the path (None: not given).

    Raises
    ------
    ConfigError
        Naming the file: the parts directory is the sweep's own, and what is
        in it goes when the sweep is done.
    """
    parts = os.path.realpath(parts_dir(out))
    for what, path in paths.items():
        if path is None or not os.fspath(path).strip():
            continue
        real = os.path.realpath(path)
        if real == parts or real.startswith(parts + os.sep):
            raise ConfigError(
                f"{what} {os.fspath(path)!r} is inside {parts_dir(out)}, the sweep's own parts "
                "directory (kept only until the netCDF file is written); move it elsewhere")


class PartsStore:
    """The parts directory ``<out>.parts/`` of a sweep.

    Parameters
    ----------
    spec : SweepSpec
        What is computed.
    out : path
        The netCDF file the sweep writes (beside it: ``<out>.parts/``).
    fresh : bool
        On :meth:`open`, discard the chunks an earlier run left (of any spec).

    Raises
    ------
    ConfigError
        If ``<out>.parts`` is a symbolic link or not a directory, or the spec
        file lies inside it.
    """

    def __init__(self, spec: SweepSpec, out: str | os.PathLike[str], *,
                 fresh: bool = False) -> None:
        self.spec = spec
        self.out = Path(out)
        self.parts = parts_dir(self.out)
        self.fresh = fresh
        self._lock_fd: int | None = None
        self._man: dict[str, Any] = {}
        self._ours: set[int] = set()  # chunk files written or verified by this run
        self._man_written = -np.inf  # time.monotonic() of the last manifest write
        self._check_parts_path()
        if spec.source and os.path.exists(spec.source):
            check_outside_parts(self.out, {"the spec file": spec.source})

    def _check_parts_path(self) -> None:
        if self.parts.is_symlink():
            raise ConfigError(
                f"{self.parts} is a symbolic link (to {os.readlink(self.parts)!r}); a sweep "
                "keeps its parts in a directory of its own and never follows a link out of "
                "it: remove the link, or choose another --out")
        if self.parts.exists() and not self.parts.is_dir():
            raise ConfigError(f"{self.parts} exists and is not a directory (a sweep keeps its "
                              "parts there): move it, or choose another --out")

    # -- paths ------------------------------------------------------------------
    def part(self, chunk: int) -> Path:
        """The file of chunk *chunk*."""
        return self.parts / f"chunk-{chunk:06d}.npz"

    def _chunk_files(self) -> dict[int, Path]:
        if not self.parts.is_dir():
            return {}
        files = {}
        for p in self.parts.iterdir():
            m = _CHUNK_NAME.match(p.name)
            if m and int(m.group(1)) < self.spec.n_chunks:
                files[int(m.group(1))] = p
        return files

    # -- reading ----------------------------------------------------------------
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

    def messages(self) -> list[tuple[int, str]]:
        """Every solver message of the log, (flat index, text), sorted, once each."""
        out = []
        for e in self.log():
            out.extend(tuple(m) for m in e.get("messages", []))
        return sorted(set(out))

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

    def _verified_chunks(self) -> tuple[dict[int, str], dict[int, str]]:
        """({chunk: sha256} of the good files, {chunk: reason} of the damaged ones)."""
        man, _ = _verify.read_manifest(self.parts / "manifest.json")
        known = (man or {}).get("chunks", {}) if (man or {}).get("spec_hash") == \
            self.spec.hash else {}
        good: dict[int, str] = {}
        bad: dict[int, str] = {}
        for k, path in sorted(self._chunk_files().items()):
            if path.is_symlink() or not path.is_file():
                bad[k] = "not a regular file"
                continue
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

    def load_chunk(self, k: int) -> dict[str, np.ndarray]:
        """The output arrays of chunk *k* from its file.

        Raises
        ------
        SolverError
            If the file is missing, unreadable or not this spec's chunk *k*.
        """
        spec = self.spec
        path = self.part(k)
        try:
            with np.load(path, allow_pickle=False) as z:
                if str(z["spec_hash"]) != spec.hash:
                    raise SolverError(f"{path} belongs to another spec; delete it and run again")
                a, b = int(z["start"]), int(z["stop"])
                if (a, b) != spec.chunk_bounds(k):
                    raise SolverError(f"{path} covers [{a}, {b}), expected "
                                      f"{spec.chunk_bounds(k)}")
                return {name: z[name] for name in spec.variables()}
        except (OSError, ValueError, KeyError) as exc:
            raise SolverError(f"{path} is unreadable ({exc}); delete it and run again") \
                from None

    # -- the lock -----------------------------------------------------------------
    @property
    def locked(self) -> bool:
        """True while this store holds the parts directory's lock."""
        return self._lock_fd is not None

    def _lock(self) -> None:
        import fcntl

        self._check_parts_path()
        self._made = [p for p in (self.parts, self.parts / "lock") if not os.path.lexists(p)]
        self.parts.mkdir(exist_ok=True)
        try:
            fd = os.open(self.parts / "lock", os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise ConfigError(f"{self.parts}/lock is a symbolic link; a sweep never "
                                  "follows a link out of its parts directory: remove it") \
                    from None
            raise
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            self._made = []  # the running sweep's, not ours
            raise ConfigError(f"another sweep is running into {self.parts}") from None
        self._lock_fd = fd

    def _unmake(self) -> None:
        """After a refusal: remove the lock file and directory :meth:`_lock` created
        (a directory only if that leaves nothing behind)."""
        for p in reversed(getattr(self, "_made", [])):
            with contextlib.suppress(OSError):
                p.rmdir() if p == self.parts else p.unlink()
        self._made = []

    def release(self) -> None:
        """Give the lock up (a no-op if not held)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def open(self) -> None:
        """Take the lock, then (only then) discard, verify and repair the parts.

        Held until :meth:`remove` (the sweep's end, after its last file is in
        place) or :meth:`release` (an interruption, a failure).
        """
        self._lock()
        try:
            self._refuse_links()
            if self.fresh:  # under the lock: a running sweep's parts are never deleted
                self._discard_earlier()
            self._remove_temporaries()
            self._man = self._checked_manifest()
            good, bad = self._verified_chunks()
            for k in bad:
                with contextlib.suppress(OSError):
                    self.part(k).unlink()
            if bad:
                what = ", ".join(f"{k} ({why})" for k, why in list(bad.items())[:5])
                warnings.warn(f"{len(bad)} damaged chunk file(s) in {self.parts} discarded, "
                              f"to be recomputed: {what}", SoftbondWarning, stacklevel=3)
            self._man["chunks"] = {str(k): v for k, v in good.items()}
            self._ours = set(good)
            self.write_manifest()
            self._repair_log()
        except BaseException:
            if self._man_written == -np.inf:
                self._unmake()  # refused before anything was written: as it was
            self.release()
            raise

    def _refuse_links(self) -> None:
        """Refuse symbolic links among the files of the sweep's own names."""
        for p in self.parts.iterdir():
            if p.is_symlink() and (p.name in _FIXED_NAMES or _CHUNK_NAME.match(p.name)):
                raise ConfigError(
                    f"{p} is a symbolic link (to {os.readlink(p)!r}); a sweep never follows "
                    "a link out of its parts directory: remove it, or rerun elsewhere")

    def _discard_earlier(self) -> None:
        """``fresh``: remove the chunk files an earlier run made, its manifest and log."""
        man, _ = _verify.read_manifest(self.parts / "manifest.json")
        recorded = {int(k) for k in (man or {}).get("chunks", {})}
        for p in list(self.parts.iterdir()):
            m = _CHUNK_NAME.match(p.name)
            if m is None or p.is_symlink() or not p.is_file():
                continue
            if int(m.group(1)) in recorded or _verify.chunk_spec_hash(p) is not None:
                with contextlib.suppress(OSError):
                    p.unlink()
        for name in ("manifest.json", "log.jsonl"):
            with contextlib.suppress(FileNotFoundError):
                (self.parts / name).unlink()

    def _remove_temporaries(self) -> None:
        """The temporaries of killed writers: chunk files, manifest, log, the netCDF file."""
        for p in self.parts.iterdir():
            if _TEMP_NAME.match(p.name) and not p.is_symlink():
                with contextlib.suppress(OSError):
                    p.unlink()
        for name in ("manifest.json", "log.jsonl"):
            remove_stale_temporaries(self.parts / name)
        remove_stale_temporaries(self.out)

    # -- the manifest and the log ---------------------------------------------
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
                          "the chunk files", SoftbondWarning, stacklevel=5)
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
                          stacklevel=5)
        with atomic_write(path) as fh:
            fh.writelines(json.dumps(e) + "\n" for e in entries)

    def write_manifest(self) -> None:
        """Rewrite the manifest (atomically) from the store's record."""
        text = json.dumps(self._man, indent=1)  # one write (json.dump writes piecewise)
        with atomic_write(self.parts / "manifest.json") as fh:
            fh.write(text)
        self._man_written = time.monotonic()

    def record_run(self, run_id: str, **entry: Any) -> None:
        """Add or update run *run_id*'s entry in the manifest, and write it."""
        runs = self._man.setdefault("runs", [])
        for r in runs:
            if r.get("run") == run_id:
                r.update(entry)
                break
        else:
            runs.append({"run": run_id, **entry})
        self.write_manifest()

    # -- saving -------------------------------------------------------------------
    def save(self, result: dict[str, Any], run_id: str) -> dict[str, np.ndarray]:
        """Chunk file (atomic), then its checksum in the manifest, then the log line.

        The manifest (the whole spec and every checksum so far) is rewritten
        at most every ``_MANIFEST_SECONDS`` while chunks come in, and always
        when the run's status is recorded (at its end, also on an
        interruption): a chunk whose checksum a hard kill kept out of the
        manifest is verified by its contents on resume
        (:meth:`done_chunks`), as after a kill between the two writes.

        Returns
        -------
        dict
            The chunk's output arrays, by variable.
        """
        k = int(result["chunk"])
        if result["spec_hash"] != self.spec.hash:  # pragma: no cover - defensive
            raise SolverError(f"chunk {k} came back for a different spec")
        arrays = {n: result[n] for n in self.spec.variables()}
        buf = io.BytesIO()
        np.savez(buf, start=result["start"], stop=result["stop"],
                 spec_hash=np.array(self.spec.hash), **arrays)
        data = buf.getvalue()
        self._write_chunk(k, data)
        self._ours.add(k)
        self._man.setdefault("chunks", {})[str(k)] = hashlib.sha256(data).hexdigest()
        if time.monotonic() - self._man_written >= _MANIFEST_SECONDS:
            self.write_manifest()
        line = json.dumps({"run": run_id, "chunk": k, "start": int(result["start"]),
                           "stop": int(result["stop"]), "seconds": result["seconds"],
                           "messages": [list(m) for m in result["messages"]], "t": _now()})
        fd = os.open(self.parts / "log.jsonl", os.O_WRONLY | os.O_APPEND | os.O_CREAT
                     | os.O_NOFOLLOW, 0o666)
        with open(fd, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
        return arrays

    def _write_chunk(self, k: int, data: bytes) -> None:
        """Write chunk *k*'s bytes to a temporary file in the parts directory and
        rename it onto the chunk's name (which replaces a link, never follows it)."""
        target = self.part(k)
        tmp = self.parts / f".{target.name}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
            with open(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise

    # -- the end --------------------------------------------------------------------
    def remove(self) -> None:
        """Remove the files the store made, then the directory if that empties it, then
        give up the lock: the last step of a sweep, after its netCDF file is in place.

        A file it did not make keeps the directory, with a warning naming it.
        """
        try:
            recorded = {int(k) for k in self._man.get("chunks", {})}
            for k in sorted(recorded | self._ours):
                p = self.part(k)
                if p.is_file() and not p.is_symlink():
                    with contextlib.suppress(FileNotFoundError):
                        p.unlink()
            self._remove_temporaries()
            for name in ("manifest.json", "log.jsonl", "lock"):
                with contextlib.suppress(FileNotFoundError):
                    (self.parts / name).unlink()
            try:
                self.parts.rmdir()
            except FileNotFoundError:
                pass
            except OSError:
                left = sorted(p.name for p in self.parts.iterdir())
                warnings.warn(f"{self.parts} is kept: it holds {len(left)} file(s) the sweep "
                              f"did not make ({', '.join(left[:3])})", SoftbondWarning,
                              stacklevel=3)
        finally:
            self.release()
