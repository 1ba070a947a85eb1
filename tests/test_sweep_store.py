"""softbond.sweep's resume state is verified, not trusted (issue 13, item 3).

Each test runs a sweep to completion keeping its parts, damages them as a
crash or a hand edit would, runs again, and checks that the result is the
uninterrupted one, that exactly the damaged chunks were computed again and
that every failure is a warning or a ConfigError, never a foreign exception.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("xarray")

from softbond import sweep as sw
from softbond.errors import ConfigError, SoftbondWarning

SPEC = """
[sweep]
chunk_size = 3
[grid]
u_w = [0.5, 1.0, 2.0, 4.0]
t_wsw = [1.5, 2.0, 3.0]
[quantities.steady]
V_hat = [0.5, 5.0]
"""


def _spec():
    return sw.parse_spec(SPEC, "s.toml")


@pytest.fixture
def finished(tmp_path):
    """(reference dataset, output path): a complete run whose parts are kept."""
    out = tmp_path / "o.nc"
    ds = sw.run_sweep(_spec(), out, keep_parts=True)
    out.unlink()
    return ds, out


def _rerun(out: Path):
    run = sw.SweepRun(_spec(), out)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in run.iter_run():
            pass
        ds = run.assemble(keep_parts=True)
    return ds, run, [str(w.message) for w in caught if issubclass(w.category, SoftbondWarning)]


def _same(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in a.data_vars:
        assert np.array_equal(a[name].values, b[name].values, equal_nan=True), name


def _chunk(out: Path, k: int) -> Path:
    return out.with_name(out.name + ".parts") / f"chunk-{k:06d}.npz"


@pytest.mark.parametrize("damage", ["zero-length", "truncated", "flipped byte", "garbage",
                                    "another chunk's file"])
def test_damaged_chunk_is_recomputed_and_only_it(finished, damage):
    ref, out = finished
    p = _chunk(out, 1)
    data = p.read_bytes()
    if damage == "zero-length":
        p.write_bytes(b"")
    elif damage == "truncated":
        p.write_bytes(data[: len(data) // 2])
    elif damage == "flipped byte":  # inside an array's data: the checksum, then the zip CRC
        b = bytearray(data)
        b[len(b) // 2] ^= 0x01
        p.write_bytes(bytes(b))
    elif damage == "garbage":
        p.write_bytes(b"\xff\xfe not a zip file")
    else:
        p.write_bytes(_chunk(out, 2).read_bytes())
    ds, run, warned = _rerun(out)
    assert run.computed == [1]
    assert run.reused == _spec().n_chunks - 1
    assert any("damaged chunk" in w for w in warned)
    _same(ds, ref)


@pytest.mark.parametrize("content", [
    b"\xff\xfe\x00 not utf-8", b"", b"{", b"[1, 2, 3]", b'"text"', b'{"spec_hash": 3}',
    b'{"spec_hash": "HASH", "runs": "many"}', b'{"spec_hash": "HASH", "runs": [1]}',
    b'{"spec_hash": "HASH", "chunks": [1]}', b'{"spec_hash": "HASH", "chunks": {"x": 1}}'])
def test_damaged_manifest_is_rebuilt_from_the_chunks(finished, content):
    ref, out = finished
    man = out.with_name(out.name + ".parts") / "manifest.json"
    man.write_bytes(content.replace(b"HASH", _spec().hash.encode()))
    with pytest.raises(ConfigError, match="damaged"):
        sw.SweepRun(_spec(), out).manifest()
    ds, run, warned = _rerun(out)
    assert run.computed == []  # every chunk checked out by its contents
    assert any("manifest.json was damaged" in w for w in warned)
    _same(ds, ref)
    assert json.loads(man.read_text())["spec_hash"] == _spec().hash


def test_damaged_manifest_and_a_flipped_chunk_is_caught_by_the_zip_crc(finished):
    ref, out = finished
    (out.with_name(out.name + ".parts") / "manifest.json").write_bytes(b"\xff")
    p = _chunk(out, 3)
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0x10
    p.write_bytes(bytes(b))
    ds, run, _ = _rerun(out)
    assert run.computed == [3]
    _same(ds, ref)


def test_damaged_manifest_with_chunks_of_another_spec_is_refused(finished):
    _, out = finished
    (out.with_name(out.name + ".parts") / "manifest.json").write_bytes(b"[]")
    other = sw.parse_spec(SPEC.replace("5.0]", "6.0]"), "other.toml")
    with pytest.raises(ConfigError, match=r"another spec.*--fresh"):
        next(sw.SweepRun(other, out).iter_run(), None)


@pytest.mark.parametrize("lines", [
    [b"\xff\xfe\n"], [b"[1, 2]\n"], [b'{"run": "r", "chunk": "one"}\n'],
    [b'{"run": "r", "chunk": 1, "messages": [[1]]}\n'], [b'{"run": "r", "chunk": 1, '],
    [b"null\n", b"42\n"]])
def test_damaged_log_lines_are_dropped(finished, lines):
    ref, out = finished
    log = out.with_name(out.name + ".parts") / "log.jsonl"
    good = log.read_bytes()
    log.write_bytes(good[: len(good) // 2].rpartition(b"\n")[0] + b"\n" + b"".join(lines))
    ds, run, _ = _rerun(out)
    assert run.computed == []
    _same(ds, ref)
    for line in log.read_text(encoding="utf-8").splitlines():
        assert isinstance(json.loads(line)["chunk"], int)


def test_wrong_checksums_in_the_manifest_do_not_discard_good_chunks(finished):
    """A record that does not match: the file's contents (and zip CRCs) decide."""
    ref, out = finished
    man_path = out.with_name(out.name + ".parts") / "manifest.json"
    man = json.loads(man_path.read_text())
    man["chunks"] = {k: "0" * 64 for k in man["chunks"]}
    man_path.write_text(json.dumps(man))
    ds, run, _ = _rerun(out)
    assert run.computed == []
    _same(ds, ref)


def test_chunk_saved_without_its_checksum_is_kept(finished):
    """A kill between the chunk file and the manifest update: the file is verified."""
    ref, out = finished
    man_path = out.with_name(out.name + ".parts") / "manifest.json"
    man = json.loads(man_path.read_text())
    del man["chunks"]["2"]
    man_path.write_text(json.dumps(man))
    ds, run, warned = _rerun(out)
    assert run.computed == [] and not warned
    _same(ds, ref)


def test_fresh_takes_the_lock_before_deleting(finished):
    """`--fresh` against a running sweep: refused, and that sweep's parts untouched."""
    _, out = finished
    running = sw.SweepRun(_spec(), out)
    running.store.open()  # holds the lock, as a sweep in progress does
    try:
        before = sorted(p.name for p in running.parts.iterdir())
        with pytest.raises(ConfigError, match="another sweep is running"):
            next(sw.SweepRun(_spec(), out, fresh=True).iter_run(), None)
        assert sorted(p.name for p in running.parts.iterdir()) == before
    finally:
        running.store.release()
    fresh = sw.SweepRun(_spec(), out, fresh=True)
    for _ in fresh.iter_run():
        pass
    assert fresh.reused == 0 and len(fresh.computed) == _spec().n_chunks


def test_grid_point_outside_the_models_range_is_that_points_event(tmp_path):
    """u_w = 1e-300: bonds at rest never rupture, relax() refuses (ParameterError); and
    gamma_hat = 1e300 makes the steady stress overflow a double. Events, not the end."""
    spec = sw.parse_spec("""
[fixed]
V0 = 1.0
[grid]
u_w = [1e-300, 1.0]
gamma_hat = [0.1895, 1e300]
[quantities.steady]
V_hat = [1.0]
[quantities.relaxation]
times = [1.0]
""", "r.toml")
    ds = sw.run_sweep(spec, tmp_path / "r.nc")
    ev = sw.EVENT_CODES
    assert ds.event.values[0].tolist() == [ev["out_of_range"]] * 2
    assert ds.event.values[1].tolist() == [ev["completed"], ev["solver_error"]]
    assert np.all(np.isnan(ds.sigma_c.values[ds.event.values != 0]))
    assert np.isfinite(ds.sigma_c.values[1, 0, 0])
    assert np.isnan(ds.steady_sigma_hat.values[1, 1, 0])
    assert np.isfinite(ds.steady_sigma_hat.values[1, 0, 0])
    assert ds.attrs["n_out_of_range"] == 2
    assert "outside the model's range" in ds.attrs["solver_errors"]


@pytest.mark.parametrize("stop_after", [2, None])
def test_manifest_holds_every_saved_chunks_checksum_when_the_run_ends(tmp_path, stop_after):
    """The manifest is rewritten at most once a second while chunks come in, so the
    checksums of the last ones are only in it if the end of the run (complete or
    interrupted) writes it: each recorded checksum is the SHA-256 of the file's bytes."""
    import hashlib

    spec = _spec()
    run = sw.SweepRun(spec, tmp_path / "m.nc")
    it = run.iter_run()
    for i, _ in enumerate(it, 1):
        if i == stop_after:
            it.close()
            break
    man = json.loads((run.parts / "manifest.json").read_text())
    files = sorted(run.parts.glob("chunk-*.npz"))
    assert len(files) == (stop_after or spec.n_chunks)
    assert man["runs"][-1]["status"] == ("interrupted" if stop_after else "complete")
    assert man["chunks"] == {str(int(p.stem[6:])): hashlib.sha256(p.read_bytes()).hexdigest()
                             for p in files}


# -- issue 27, items 1-3: a sweep deletes only what it made, holds its lock to the end,
# -- and leaves no temporary file ---------------------------------------------------
def _run_to_end(out: Path, **kw):
    return sw.run_sweep(_spec(), out, **kw)


def test_a_spec_inside_the_parts_directory_is_refused_before_any_work(tmp_path, capsys):
    # `softbond sweep run.nc.parts/spec.toml --out run.nc` exited 0 and removed
    # run.nc.parts/ with the spec in it
    from softbond.cli import main

    parts = tmp_path / "run.nc.parts"
    parts.mkdir()
    (parts / "spec.toml").write_text(SPEC)
    status = main(["sweep", str(parts / "spec.toml"), "--out", str(tmp_path / "run.nc"),
                   "--workers", "0", "--quiet"])
    err = capsys.readouterr().err
    assert status == 2 and "inside" in err and "parts directory" in err, err
    assert sorted(p.name for p in parts.iterdir()) == ["spec.toml"]
    assert not (tmp_path / "run.nc").exists()
    spec = sw.load_spec(parts / "spec.toml")  # the library refuses it too
    with pytest.raises(ConfigError, match="inside"):
        sw.SweepRun(spec, tmp_path / "run.nc")


@pytest.mark.parametrize("fresh", [False, True])
def test_a_symlinked_parts_directory_is_refused_and_its_target_untouched(tmp_path, fresh):
    # with --fresh, OUT.parts -> a user's folder: its files were deleted, the parts
    # written there and never removed
    user = tmp_path / "user"
    user.mkdir()
    (user / "thesis.tex").write_text("irreplaceable")
    (user / "chunk-000000.npz").write_bytes(b"the user's own file of that name")
    (tmp_path / "o.nc.parts").symlink_to(user)
    with pytest.raises(ConfigError, match="symbolic link"):
        for _ in sw.SweepRun(_spec(), tmp_path / "o.nc", fresh=fresh).iter_run():
            pass
    assert sorted(p.name for p in user.iterdir()) == ["chunk-000000.npz", "thesis.tex"]
    assert (user / "chunk-000000.npz").read_bytes() == b"the user's own file of that name"


def test_a_link_among_the_parts_is_refused(finished):
    _, out = finished
    victim = out.parent / "victim.txt"
    victim.write_text("not a chunk")
    chunk = _chunk(out, 1)
    chunk.unlink()
    chunk.symlink_to(victim)
    with pytest.raises(ConfigError, match="symbolic link"):
        next(sw.SweepRun(_spec(), out).iter_run(), None)
    assert victim.read_text() == "not a chunk"


def test_files_the_sweep_did_not_make_are_kept_with_their_directory(tmp_path):
    out = tmp_path / "o.nc"
    parts = tmp_path / "o.nc.parts"
    parts.mkdir()
    (parts / "notes.txt").write_text("mine")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _run_to_end(out)
    assert out.is_file()
    assert sorted(p.name for p in parts.iterdir()) == ["notes.txt"]  # only its own went
    assert any("did not make" in str(w.message) for w in caught)
    # --fresh discards an earlier run's chunks and keeps the rest
    _run_to_end(out, fresh=True, keep_parts=True)
    (parts / "chunk-999999.npz").write_bytes(b"a user's file")
    with pytest.warns(SoftbondWarning, match="did not make"):
        _run_to_end(out, fresh=True)
    assert sorted(p.name for p in parts.iterdir()) == ["chunk-999999.npz", "notes.txt"]


def test_the_lock_is_held_until_the_parts_are_removed(finished):
    # iter_run's `finally` dropped the lock, then assemble() removed the parts unlocked:
    # a second run started then failed on a chunk, or found chunks not computed
    ref, out = finished
    first = sw.SweepRun(_spec(), out)
    for _ in first.iter_run():
        pass
    with pytest.raises(ConfigError, match="another sweep is running"):
        next(sw.SweepRun(_spec(), out, fresh=True).iter_run(), None)
    second = sw.SweepRun(_spec(), out)
    with pytest.raises(ConfigError, match="another sweep is running"):
        second.assemble()
    _same(first.assemble(), ref)
    assert not first.parts.exists() and not first.store.locked
    # and then the next run is free to start
    _same(sw.run_sweep(_spec(), out, fresh=True), ref)


KILLED_WRITE = """
import os, signal, sys
import xarray as xr
from softbond import sweep as sw

real = xr.Dataset.to_netcdf

def killed(self, path, *args, **kwargs):
    real(self, path, *args, **kwargs)   # the temporary file is complete ...
    os.kill(os.getpid(), signal.SIGKILL)  # ... and the process dies before the rename

xr.Dataset.to_netcdf = killed
sw.run_sweep(sw.parse_spec(sys.argv[2], "s.toml"), sys.argv[1])
"""


def test_a_kill_during_the_final_write_leaves_nothing_after_the_resume(tmp_path):
    # a 32 MB .OUT.*.tmp.nc survived a successful resume
    import os
    import subprocess
    import sys

    out = tmp_path / "o.nc"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run([sys.executable, "-c", KILLED_WRITE, str(out), SPEC], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == -9, r.stderr
    left = sorted(p.name for p in tmp_path.iterdir())
    assert "o.nc.parts" in left and any(n.startswith(".o.nc.") for n in left), left
    ds = sw.run_sweep(_spec(), out)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.nc"]
    _same(sw.open_result(out), ds)


def test_a_kill_while_the_parts_are_removed_is_finished_by_the_next_run(finished):
    # the netCDF file is whole (it is renamed into place): the next run computes
    # nothing and removes what is left of the parts
    ref, out = finished
    sw.run_sweep(_spec(), out, keep_parts=True)
    parts = out.with_name(out.name + ".parts")
    for k in (0, 2):  # a kill came in the middle of the removal
        _chunk(out, k).unlink()
    (parts / "manifest.json").unlink()
    before = out.stat().st_mtime_ns
    _same(sw.run_sweep(_spec(), out), ref)
    assert out.stat().st_mtime_ns == before and not parts.exists()


def test_a_refused_run_leaves_the_parts_directory_as_it_was(finished):
    # found by the whole-command fuzzer: refused for a manifest of another spec, the
    # run left the lock file it had just created
    _, out = finished
    parts = out.with_name(out.name + ".parts")
    (parts / "lock").unlink()
    man = json.loads((parts / "manifest.json").read_text())
    man["spec_hash"] = "f" * 64
    (parts / "manifest.json").write_text(json.dumps(man))
    before = sorted(p.name for p in parts.iterdir())
    with pytest.raises(ConfigError, match="different spec"):
        next(sw.SweepRun(_spec(), out).iter_run(), None)
    assert sorted(p.name for p in parts.iterdir()) == before and "lock" not in before
