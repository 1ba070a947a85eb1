"""softbond._io: output files written to a temporary file and renamed."""

from __future__ import annotations

import os
import stat
import threading

import pytest

from softbond._io import atomic_path, atomic_write


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def _listing(directory):
    return sorted(p.name for p in directory.iterdir())


@pytest.mark.parametrize("exc", [KeyboardInterrupt, ValueError])
def test_interrupted_write_keeps_the_old_file(tmp_path, exc):
    target = tmp_path / "out.csv"
    target.write_bytes(b"old contents\n")
    with pytest.raises(exc), atomic_write(target) as fh:
        fh.write("new, half-written")
        assert len(_listing(tmp_path)) == 2  # the temporary file beside it
        raise exc
    assert target.read_bytes() == b"old contents\n"
    assert _listing(tmp_path) == ["out.csv"]


def test_interrupted_first_write_leaves_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt), atomic_path(tmp_path / "fig.png") as tmp:
        assert tmp.name.startswith(".fig.png.") and tmp.suffix == ".png"
        tmp.write_bytes(b"\x89PNG")
        raise KeyboardInterrupt
    assert _listing(tmp_path) == []


def test_new_file_mode_follows_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        with atomic_write(tmp_path / "new.csv") as fh:
            fh.write("x\n")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "new.csv") == 0o640  # 0o666 & ~0o027, not mkstemp's 0o600


def test_replaced_file_keeps_its_mode(tmp_path):
    target = tmp_path / "shared.csv"
    target.write_text("old\n")
    os.chmod(target, 0o664)
    old = os.umask(0o077)  # the replaced file's mode wins over the umask
    try:
        with atomic_write(target) as fh:
            fh.write("new\n")
    finally:
        os.umask(old)
    assert target.read_text() == "new\n"
    assert _mode(target) == 0o664


def test_symlink_is_followed_not_replaced(tmp_path):
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    with atomic_write(link) as fh:
        fh.write("new\n")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == "new\n"
    assert _listing(tmp_path) == ["data", "link.csv"] and _listing(real.parent) == ["real.csv"]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_named_pipe_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    with atomic_write(fifo) as fh:
        fh.write("through the pipe\n")
    reader.join(10)
    assert got == ["through the pipe\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # still the pipe
    assert _listing(tmp_path) == ["pipe"]


def test_unwritable_place_names_the_target(tmp_path):
    target = tmp_path / "missing-dir" / "out.csv"
    with pytest.raises(OSError) as info, atomic_write(target) as fh:
        fh.write("never")
    assert info.value.filename == str(target)  # not the temporary file's name
    assert "cannot write" in str(info.value)
