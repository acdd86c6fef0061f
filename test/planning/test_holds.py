"""Holds: validation, hold files, generated footholds, points, and their size limits."""

from __future__ import annotations

import math

import pytest

from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.holds import (
    MAX_HOLDS,
    Hold,
    HoldSet,
    generated_count,
    generated_holds,
    holds_from_points,
    load_holds,
    start_holds,
)


def test_a_hold_set_is_indexed_as_given_and_sorted_per_wall():
    hs = HoldSet([Hold("right", 0.9, 0.5), Hold("left", 0.3, 0.8), Hold("right", 0.4, 0.2)])
    assert hs.indices("right").tolist() == [2, 0] and hs.indices("left").tolist() == [1]
    assert hs.heights("right").tolist() == [0.4, 0.9]
    assert hs.find("right", 0.9) == 0 and hs.find("left", 0.9) is None
    assert hs.to_list()[0] == {"wall": "right", "y": 0.9, "mu": 0.5}
    more, where = hs.with_holds([Hold("left", 0.3, 0.1), Hold("left", 1.0, 0.7)])
    assert where == [1, 3] and len(more) == 4 and more[1].mu == 0.8  # kept, not replaced


@pytest.mark.parametrize("hold, needle", [
    (("middle", 0.1, 0.5), "neither 'left' nor 'right'"),
    (("left", math.nan, 0.5), "hold y = nan is not a finite number"),
    (("left", 0.1, -0.2), "mu = -0.2 is negative"),
    (("left", 0.1, math.inf), "hold mu = inf"),
    (("left", "x", 0.5), "is not a number"),
])
def test_a_bad_hold_is_refused_with_what_is_wrong(hold, needle):
    with pytest.raises(InputError) as exc:
        Hold(*hold)
    assert needle in str(exc.value)


def _file(tmp_path, text: str):
    f = tmp_path / "holds.yaml"
    f.write_text(text)
    return f


GOOD = "holds:\n  - {wall: left, y: 0.0, mu: 0.8}\n  - {wall: right, y: 0.4, mu: 0.3}\n" \
       "  - {wall: left, y: 0.8, mu: 0.5}\n"


def test_a_hold_file_is_read(tmp_path):
    hs = load_holds(_file(tmp_path, GOOD))
    assert [(h.wall, h.y, h.mu) for h in hs] == [("left", 0.0, 0.8), ("right", 0.4, 0.3),
                                                 ("left", 0.8, 0.5)]
    assert start_holds(hs) == (0, 1) and start_holds(hs, (0.0, 0.4)) == (0, 1)


@pytest.mark.parametrize("text, needle", [
    ("holds: 3\n", "expected a mapping with a 'holds:' list"),
    ("[1, 2]\n", "expected a mapping"),
    ("holds: [\n", "not readable YAML"),
    ("holds:\n  - {wall: up, y: 0.0, mu: 0.8}\n", "hold 0: hold wall 'up' is neither"),
    ("holds:\n  - {wall: left, y: -0.1, mu: 0.8}\n", "below the ground"),
    ("holds:\n  - {wall: left, y: .nan, mu: 0.8}\n", "not a finite number"),
    ("holds:\n  - {wall: left, y: 0.1, mu: -1}\n", "negative"),
    ("holds:\n  - {wall: left, y: 0.1, mu: .nan}\n", "mu = nan"),
    ("holds:\n  - {wall: left, y: 0.1}\n", "missing key 'mu'"),
    ("holds:\n  - {wall: left, y: 0.1, mu: 0.5, x: 0}\n", "unknown key 'x'"),
    ("holds:\n  - {wall: left, y: 0.1, mu: 0.5}\n  - {wall: left, y: 0.1, mu: 0.9}\n",
     "holds 0 and 1 are both at y = 0.1 m on the left wall"),
    ("holds:\n  - 7\n", "hold 0: expected a mapping"),
    ("holds:\n  - {wall: left, y: 0.1, y: 0.5, mu: 0.5}\n", "key 'y' given twice"),
    ("holds:\n  - {wall: left, y: 0.1, mu: 0.5}\n" + "#\n" * (1 << 20), "larger than the limit"),
])
def test_a_bad_hold_file_is_one_line_naming_file_hold_and_why(tmp_path, text, needle):
    with pytest.raises(InputError) as exc:
        load_holds(_file(tmp_path, text))
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg and "holds.yaml" in msg


def test_a_missing_file_and_too_many_holds_are_refused(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_holds(tmp_path / "none.yaml")
    many = "holds:\n" + "".join(f"  - {{wall: left, y: {k * 0.01:.2f}, mu: 0.8}}\n"
                                for k in range(MAX_HOLDS + 1))
    with pytest.raises(InputError, match=f"more than the limit of {MAX_HOLDS}"):
        load_holds(_file(tmp_path, many))


def test_the_start_needs_a_hold_on_each_wall_and_one_above():
    with pytest.raises(InputError, match="no hold on the right wall"):
        start_holds(HoldSet([Hold("left", 0.0, 0.8)]))
    with pytest.raises(InputError, match="no hold above the start stance"):
        start_holds(HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8)]))
    hs = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8), Hold("right", 0.9, 0.8)])
    with pytest.raises(InputError, match=r"no hold at y = 0\.5 m on the left wall"):
        start_holds(hs, (0.5, 0.4))


def test_generated_footholds_and_their_limit_checked_before_making_them():
    hs = generated_holds(0.0, 0.4, 1.0, 0.25, 0.8, 0.6)
    assert hs.heights("left").tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert hs.heights("right").tolist() == [0.4, 0.65, 0.9]
    assert {h.mu for h in hs.on("right")} == {0.6}
    assert generated_count(2.0, 0.1, 1.0) >= len(generated_holds(0.0, 0.4, 3.0, 0.1, 0.8, 0.8))
    with pytest.raises(ParameterError, match="more than the limit of 1000"):
        generated_holds(0.0, 0.0, 1e9, 1e-9, 0.8, 0.8)  # refused at once, nothing made
    with pytest.raises(ParameterError, match="foothold_spacing"):
        generated_holds(0.0, 0.0, 1.0, 0.0, 0.8, 0.8)


def test_holds_from_points_need_a_wall():
    hs = holds_from_points([[0.001, 0.2, 0.0], [0.3, 0.5, 0.0]], [0.8, 0.4], 0.3)
    assert [(h.wall, h.y, h.mu) for h in hs] == [("left", 0.2, 0.8), ("right", 0.5, 0.4)]
    for points, mus, needle in (([[0.1, 0.2]], [0.8], "off both walls"),
                                ([[0.0, math.nan]], [0.8], "non-finite"),
                                ([[0.0, 0.1]], [-0.1], "negative"),
                                ([[0.0, 0.1], [0.0, 0.1]], [0.5, 0.5], "both at"),
                                ([[0.0, 0.1]], [0.5, 0.5], "one mu each")):
        with pytest.raises(InputError, match=needle):
            holds_from_points(points, mus, 0.3)
