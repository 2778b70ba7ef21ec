"""Atomic writes: all or nothing, one-line errors on unwritable places."""

from __future__ import annotations

import pytest

from landforge.core.errors import InputFileError
from landforge.io.atomic import atomic_open, atomic_write


def test_writes_and_replaces(tmp_path):
    target = tmp_path / "a.bin"
    atomic_write(target, lambda fh: fh.write(b"one"))
    atomic_write(target, lambda fh: fh.write(b"two"))
    assert target.read_bytes() == b"two"
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


def test_failing_writer_leaves_nothing(tmp_path):
    def boom(fh):
        fh.write(b"partial")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        atomic_write(tmp_path / "a.bin", boom)
    assert list(tmp_path.iterdir()) == []


def test_failing_writer_keeps_old_file(tmp_path):
    target = tmp_path / "a.bin"
    target.write_bytes(b"old")
    with pytest.raises(ValueError), atomic_open(target) as fh:
        fh.write(b"new")
        raise ValueError
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.bin"]


def test_temporary_is_hidden_in_same_folder(tmp_path):
    with atomic_open(tmp_path / "h.png") as fh:
        names = [p.name for p in tmp_path.iterdir()]
        assert len(names) == 1
        assert names[0].startswith(".h.png.tmp-")
        assert fh.name.startswith(str(tmp_path))


def test_parent_is_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputFileError) as err:
        atomic_write(blocker / "out.png", lambda fh: fh.write(b"x"))
    msg = str(err.value)
    assert "\n" not in msg
    assert str(blocker / "out.png") in msg


def test_missing_folder(tmp_path):
    with pytest.raises(InputFileError, match="not writable"):
        atomic_write(tmp_path / "nope" / "out.png", lambda fh: fh.write(b"x"))


def test_target_is_a_folder(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(InputFileError, match="is a folder"):
        atomic_write(tmp_path / "d", lambda fh: fh.write(b"x"))


def test_file_mode_follows_umask(tmp_path):
    import os

    target = atomic_write(tmp_path / "a.bin", lambda fh: fh.write(b"x"))
    old = os.umask(0o022)
    os.umask(old)
    assert target.stat().st_mode & 0o777 == 0o666 & ~old
