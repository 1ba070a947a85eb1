"""Resume state verified, not trusted: checks of chunk files, the manifest and the log.

A sweep killed at any moment, or a parts directory edited by hand, leaves
files that may be zero-length, truncated, corrupted, of the wrong shape or
not UTF-8. These functions say what is wrong (a short reason) instead of
letting numpy, json or the codec raise; :class:`~softbond.sweep.store.PartsStore`
then recomputes a damaged chunk and rebuilds a damaged manifest or log.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from .types import _FLAG_VARIABLES, SweepSpec


def sha256_file(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def chunk_problem(path: Path, spec: SweepSpec, chunk: int) -> str | None:
    """Why chunk file *path* is not chunk *chunk* of *spec* (None if it is).

    Reads every array (so the zip CRC of each is checked) and compares the
    names, shapes and dtypes with what the spec makes, the spec hash and
    the flat index range stored in the file.
    """
    try:
        if path.stat().st_size == 0:
            return "zero-length"
        variables = spec.variables()
        extra = spec.extra_coords()
        start, stop = spec.chunk_bounds(chunk)
        with np.load(path, allow_pickle=False) as z:
            if set(z.files) != {"start", "stop", "spec_hash", *variables}:
                return "wrong contents"
            if str(z["spec_hash"]) != spec.hash:
                return "computed for another spec"
            if (int(z["start"]), int(z["stop"])) != (start, stop):
                return "wrong index range"
            for name, edims in variables.items():
                a = z[name]
                shape = (stop - start, *(len(extra[d]) for d in edims))
                dtype = np.int8 if name in _FLAG_VARIABLES else np.float64
                if a.shape != shape or a.dtype != dtype:
                    return f"variable {name} has the wrong shape or type"
    except Exception as exc:  # any failure to read is damage: zip, npy header, CRC, codec
        return f"unreadable ({type(exc).__name__})"
    return None


def chunk_spec_hash(path: Path) -> str | None:
    """The spec hash stored in a chunk file (None if unreadable)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return str(z["spec_hash"])
    except Exception:
        return None


def manifest_problem(man: Any) -> str | None:
    """Why a decoded manifest does not have the manifest's shape (None if it does)."""
    if not isinstance(man, dict):
        return f"a JSON {type(man).__name__}, not an object"
    if not isinstance(man.get("spec_hash"), str):
        return "no spec_hash"
    runs = man.get("runs", [])
    if not isinstance(runs, list) or not all(isinstance(r, dict) for r in runs):
        return "'runs' is not a list of objects"
    chunks = man.get("chunks", {})
    if not isinstance(chunks, dict) or not all(
            isinstance(k, str) and k.isdigit() and isinstance(v, str)
            for k, v in chunks.items()):
        return "'chunks' is not an object of checksums"
    return None


def read_manifest(path: Path) -> tuple[dict[str, Any] | None, str | None]:
    """(manifest, None), (None, None) if there is none, or (None, why it is damaged)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return None, None
    except OSError as exc:
        return None, f"unreadable ({exc.strerror or exc})"
    try:
        man = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return None, "not UTF-8"
    except ValueError as exc:
        return None, f"not JSON ({exc})"
    why = manifest_problem(man)
    return (None, why) if why else (man, None)


def log_entry_ok(entry: Any) -> bool:
    """True if a decoded log line has the shape :meth:`PartsStore._save` writes."""
    if not isinstance(entry, dict) or not isinstance(entry.get("run"), str):
        return False
    chunk = entry.get("chunk")
    if isinstance(chunk, bool) or not isinstance(chunk, int):
        return False
    messages = entry.get("messages", [])
    return isinstance(messages, list) and all(
        isinstance(m, list) and len(m) == 2 and isinstance(m[0], int)
        and not isinstance(m[0], bool) and isinstance(m[1], str) for m in messages)


def read_log(path: Path) -> tuple[list[dict[str, Any]], int, bool]:
    """Entries of ``log.jsonl``: (valid entries, damaged lines, torn last line).

    A line is damaged if it is not UTF-8, not JSON, or not of the log's
    shape; an unterminated last line (a write cut short by a kill) is
    *torn*, not damaged.
    """
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        return [], 0, False
    except OSError:
        return [], 1, False
    lines = raw.split(b"\n")
    torn = lines[-1] != b""
    if torn:
        lines = lines[:-1]
    entries, bad = [], 0
    for line in lines:
        if not line.strip():
            continue
        try:
            entry = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            bad += 1
            continue
        if log_entry_ok(entry):
            entries.append(entry)
        else:
            bad += 1
    return entries, bad, torn
