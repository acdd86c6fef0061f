"""Figures are saved whole: a failed save leaves the old PNG and no temporary file."""

from __future__ import annotations

import os

import matplotlib.pyplot as plt
import pytest

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import InputError
from fws_planner.viz.figure_file import save_figure
from fws_planner.viz.maps import save_map_figure


def test_a_map_figure_is_a_png_with_nothing_else_left(tmp_path):
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=3)
    out = save_map_figure(fw, tmp_path / "deep" / "map.png")
    assert os.listdir(tmp_path / "deep") == ["map.png"]
    assert (tmp_path / "deep" / "map.png").read_bytes()[:4] == b"\x89PNG"
    assert str(out).endswith("map.png")


def test_a_save_that_fails_keeps_the_old_figure(tmp_path, monkeypatch):
    out = tmp_path / "f.png"
    out.write_bytes(b"old")
    fig = plt.figure(figsize=(1, 1))
    try:
        def broken(*args, **kwargs):
            raise OSError(28, "No space left on device")

        monkeypatch.setattr(fig, "savefig", broken)
        with pytest.raises(InputError, match="No space left"):
            save_figure(fig, out, dpi=50)
        assert not plt.fignum_exists(fig.number)  # closed even when the save failed
    finally:
        plt.close(fig)
    assert out.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["f.png"]


def test_a_directory_is_refused(tmp_path):
    fig = plt.figure(figsize=(1, 1))
    try:
        with pytest.raises(InputError, match="is a directory"):
            save_figure(fig, tmp_path, dpi=50)
    finally:
        plt.close(fig)
