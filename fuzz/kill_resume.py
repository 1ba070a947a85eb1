"""Kill sweeps at random moments, damage their parts, resume; compare with an uninterrupted run.

Issue 13 asks for "20 sweeps killed with SIGKILL at random moments and
resumed, plus truncated, zero-length and corrupted chunks, manifests and
logs: every final dataset identical to an uninterrupted run, nothing valid
recomputed, no traceback"; issue 27 adds the final write to the moments
and "nothing left behind after the resume". This script does that through the installed
console script (``softbond sweep ... --workers 2``, the command and its
LocalCluster killed together, as a batch system kills a job):

1. an uninterrupted reference run, in this process (``run_sweep``), keeping
   its chunk files;
2. rounds of: start the command, SIGKILL its process group after a random
   delay, then damage the parts at random (a chunk truncated, emptied,
   overwritten by another, a byte flipped; the manifest truncated, made
   invalid UTF-8 or of the wrong JSON shape; the log torn or given bad
   lines), until the given number of kills; then a run to the end. About
   one kill in four waits for the final netCDF file's temporary
   (``.o.nc.*.tmp.nc``) to appear and strikes during that write or the
   removal of the parts after it (issue 27).

Checks, by routes independent of the code under test: a chunk file is
*valid* if its arrays equal the reference run's chunk (read with numpy);
a valid chunk is *recomputed* if its file was replaced (a new inode) by the
next run; the final netCDF file must equal the reference dataset exactly
(NaN where NaN); no run may print a traceback; and once a sweep has
completed, its directory holds the spec, the reference files and ``o.nc``
only (no ``o.nc.parts/``, no temporary file).

Usage::

    python fuzz/kill_resume.py [--kills 20] [--seed 1] [--workdir DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SPEC = """
preset = "base"
[sweep]
title = "kill and resume"
chunk_size = 4

[grid]
V0 = {{ log = [0.5, 8.0, {nv}] }}
t_wsw = {{ linear = [1.5, 3.0, 10] }}

[quantities.relaxation]
times = {times}
fractions = [0.5, 0.2]
"""

#: observation times of the spec: enough that the final write takes a few ms
TIMES = [round(0.1 * 1.02 ** i, 6) for i in range(300)]

CHUNK_DAMAGE = ("truncated", "zero-length", "flipped byte", "another chunk", "garbage")
MANIFEST_DAMAGE = ("truncated", "not UTF-8", "wrong shape", "bad checksums")
LOG_DAMAGE = ("torn line", "not UTF-8", "wrong shape")


def _script() -> str:
    exe = Path(sys.executable).parent / "softbond"
    return str(exe) if exe.exists() else shutil.which("softbond") or "softbond"


def _chunks(parts: Path) -> dict[int, Path]:
    out = {}
    for p in parts.glob("chunk-*.npz"):
        digits = p.stem.removeprefix("chunk-")
        if digits.isdigit():
            out[int(digits)] = p
    return out


def _arrays(path: Path) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception:
        return None


def _identity(path: Path) -> tuple[int, int]:
    """A file's inode and modification time: both change when it is written again."""
    st = path.stat()
    return st.st_ino, st.st_mtime_ns


def _is_valid(path: Path, reference: dict[str, np.ndarray]) -> bool:
    a = _arrays(path)
    return a is not None and a.keys() == reference.keys() and all(
        np.array_equal(a[k], reference[k], equal_nan=a[k].dtype.kind == "f") for k in a)


def _damage(parts: Path, rng: random.Random, tally: dict[str, int]) -> None:
    chunks = _chunks(parts)
    if chunks and rng.random() < 0.8:
        k = rng.choice(sorted(chunks))
        p = chunks[k]
        kind = rng.choice(CHUNK_DAMAGE)
        data = p.read_bytes()
        if kind == "truncated":
            p.write_bytes(data[: rng.randrange(1, max(2, len(data)))])
        elif kind == "zero-length":
            p.write_bytes(b"")
        elif kind == "flipped byte":
            b = bytearray(data)
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            p.write_bytes(bytes(b))
        elif kind == "another chunk" and len(chunks) > 1:
            other = rng.choice([j for j in chunks if j != k])
            p.write_bytes(chunks[other].read_bytes())
        else:
            kind = "garbage"
            p.write_bytes(rng.randbytes(rng.randrange(1, 400)))
        tally[f"chunk {kind}"] = tally.get(f"chunk {kind}", 0) + 1
    man = parts / "manifest.json"
    if man.exists() and rng.random() < 0.4:
        kind = rng.choice(MANIFEST_DAMAGE)
        text = man.read_bytes()
        if kind == "truncated":
            man.write_bytes(text[: rng.randrange(len(text))])
        elif kind == "not UTF-8":
            man.write_bytes(b"\xff\xfe" + text)
        elif kind == "wrong shape":
            man.write_bytes(rng.choice([b"[]", b"42", b'{"spec_hash": 1}', b'{"runs": 3}']))
        else:
            d = json.loads(text)
            d["chunks"] = {k: "0" * 64 for k in d.get("chunks", {})}
            man.write_text(json.dumps(d))
        tally[f"manifest {kind}"] = tally.get(f"manifest {kind}", 0) + 1
    log = parts / "log.jsonl"
    if log.exists() and rng.random() < 0.4:
        kind = rng.choice(LOG_DAMAGE)
        with open(log, "ab") as fh:
            fh.write({"torn line": b'{"run": "x", "chu', "not UTF-8": b"\xff\xfe\xfd\n",
                      "wrong shape": b'[1, 2]\n{"run": 1, "chunk": "a"}\n'}[kind])
        tally[f"log {kind}"] = tally.get(f"log {kind}", 0) + 1


def _final_write_started(cwd: Path) -> bool:
    """True once the netCDF file's temporary (``.o.nc.*.tmp.nc``) exists."""
    return any(n.startswith(".o.nc.") and n.endswith(".tmp.nc") for n in os.listdir(cwd))


def _run(args: list[str], cwd: Path, parts: Path, kill_at: tuple[int, float] | None
         ) -> tuple[int, str]:
    """Run the command; with *kill_at* = (n, s), SIGKILL its group s seconds after the
    parts directory holds n chunk files (n = 0: s seconds after the start; n = -1: s
    seconds after the final write has started)."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(args, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
        try:
            if kill_at is None:
                proc.wait(1800)
            else:
                n, extra = kill_at
                deadline = time.monotonic() + 900
                if n < 0:  # spin: the write takes a few ms
                    while not _final_write_started(cwd) and proc.poll() is None \
                            and time.monotonic() < deadline:
                        pass
                while n > 0 and len(_chunks(parts)) < n and proc.poll() is None \
                        and time.monotonic() < deadline:
                    time.sleep(0.02)
                if extra > 0:
                    proc.wait(extra)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(60)
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # the LocalCluster's workers too
            except ProcessLookupError:
                pass
            proc.wait(60)
        err.seek(0)
        return proc.returncode, err.read()


def _one_sweep(args, work, parts, ref_chunks, kills, delay, rng, figures) -> bool:
    """Run, kill, damage and resume one sweep until it completes (False: it failed)."""
    while True:
        before = {k: _identity(p) for k, p in _chunks(parts).items()
                  if _is_valid(p, ref_chunks[k])}
        kill_at = None
        final = False
        if figures["kills"] < kills:
            u = rng.random()
            if u < 0.25:  # during the final write, or the removal of the parts after it
                final = True
                kill_at = (-1, rng.choice([0.0, 0.0, rng.uniform(0.0, 0.05)]))
            else:
                n = 0 if u < 0.4 else len(_chunks(parts)) + rng.randint(1, 6)
                kill_at = (n, rng.uniform(*delay) + (0 if n else rng.uniform(0.5, 6.0)))
        status, err = _run(args, work, parts, kill_at)
        figures["runs"] += 1
        if "Traceback" in err:
            figures["tracebacks"] += 1
            print(err, file=sys.stderr)
        after = _chunks(parts)
        figures["valid_recomputed"] += sum(1 for k, ident in before.items()
                                           if k in after and _identity(after[k]) != ident)
        if status == -signal.SIGKILL:
            figures["kills"] += 1
            figures["chunks_at_kills"].append(len(after))
            if final:
                figures["final_write_kills"] += 1
                figures["temporaries_at_kills"] += sum(
                    1 for n in os.listdir(work) if n.startswith(".o.nc."))
            if parts.is_dir():
                _damage(parts, rng, figures["damage"])
        elif status == 0:
            left = sorted(set(os.listdir(work)) - {"spec.toml", "reference.nc",
                                                   "reference.nc.parts", "o.nc"})
            figures["left_behind"].extend(left)
            return True
        else:
            figures["unexpected_status"].append((status, err[-500:]))
            if len(figures["unexpected_status"]) > 3:
                return False


def run_campaign(kills: int = 20, seed: int = 1, workdir: Path | None = None, nv: int = 24,
                 delay: tuple[float, float] = (0.0, 0.15)) -> dict:
    """Kill, damage and resume a sweep *kills* times; returns the figures (see module doc).

    A kill comes *delay* (uniform, s) after a random number of further chunks is
    on disk (0 to 6 more than at the start; one kill in five during the start-up,
    before any chunk), so that the moments cover the whole sweep on a machine
    of any load.
    """
    from softbond import sweep as sw

    rng = random.Random(seed)
    work = Path(workdir or tempfile.mkdtemp(prefix="kill-resume-"))
    work.mkdir(parents=True, exist_ok=True)
    spec_path = work / "spec.toml"
    spec_path.write_text(SPEC.format(nv=nv, times=TIMES))
    spec = sw.load_spec(spec_path)
    ref_out = work / "reference.nc"
    reference = sw.run_sweep(spec, ref_out, keep_parts=True)
    ref_chunks = {k: _arrays(p) for k, p in _chunks(work / "reference.nc.parts").items()}
    out = work / "o.nc"
    parts = work / "o.nc.parts"
    args = [_script(), "sweep", str(spec_path), "--out", str(out), "--workers", "2",
            "--no-progress"]
    figures = {"kills": 0, "final_write_kills": 0, "temporaries_at_kills": 0, "sweeps": 0,
               "runs": 0, "tracebacks": 0, "valid_recomputed": 0, "chunks_at_kills": [],
               "damage": {}, "unexpected_status": [], "left_behind": [], "identical": True}
    while figures["kills"] < kills:  # sweeps, each from nothing, killed until it completes
        figures["sweeps"] += 1
        shutil.rmtree(parts, ignore_errors=True)
        out.unlink(missing_ok=True)
        if not _one_sweep(args, work, parts, ref_chunks, kills, delay, rng, figures):
            break
        ds = sw.open_result(out) if out.exists() else None
        figures["identical"] &= ds is not None and \
            set(ds.data_vars) == set(reference.data_vars) and \
            all(np.array_equal(ds[v].values, reference[v].values, equal_nan=True)
                for v in ds.data_vars)
    figures["n_chunks"] = spec.n_chunks
    return figures


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workdir", type=Path, default=None)
    a = ap.parse_args()
    t0 = time.monotonic()
    f = run_campaign(a.kills, a.seed, a.workdir)
    f["seconds"] = round(time.monotonic() - t0, 1)
    print(json.dumps(f, indent=1))
    ok = (f["identical"] and f["tracebacks"] == 0 and f["valid_recomputed"] == 0
          and not f["unexpected_status"] and f["kills"] == a.kills and not f["left_behind"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
