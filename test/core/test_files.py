"""atomic_write: a file is replaced whole or not at all."""

from __future__ import annotations

import os

import pytest

from fws_planner.core.files import atomic_write, write_json
from fws_planner.exceptions import InputError


def test_an_error_inside_the_block_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "doc.txt"
    out.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(out) as fh:
        fh.write("half of the new")
        raise RuntimeError("interrupted")
    assert out.read_text() == "old"
    assert os.listdir(tmp_path) == ["doc.txt"]


def test_a_failed_write_is_one_input_error_and_leaves_nothing(tmp_path, monkeypatch):
    def full_disk(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    with pytest.raises(InputError, match="No space left on device"):
        write_json(tmp_path / "x.json", {"a": 1})
    assert os.listdir(tmp_path) == []


def test_a_directory_is_refused(tmp_path):
    with pytest.raises(InputError, match="is a directory"), atomic_write(tmp_path, "wb"):
        pass


def test_binary_mode_and_bad_mode(tmp_path):
    with atomic_write(tmp_path / "b.bin", "wb") as fh:
        fh.write(b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    with pytest.raises(ValueError, match="mode"), atomic_write(tmp_path / "c", "a"):
        pass
