"""Parameter sets, overrides and refusals."""

from __future__ import annotations

import math

import pytest

from fws_planner.core.params import ClimberParams, parse_set_args
from fws_planner.exceptions import ParameterError


@pytest.mark.parametrize(
    ("name", "W", "tau2", "h", "mu"),
    [("table1", 37.81, 5.74, 0.0, 0.8), ("table2", 300.0, 200.0, 0.2, 0.5),
     ("table3", 300.0, 300.0, 0.4, 0.8)],
)
def test_named_sets_match_the_design_note(name, W, tau2, h, mu):
    p = ClimberParams.from_name(name)
    assert (p.W, p.tau_max[1], p.h, p.mu_left, p.mu_right) == (W, tau2, h, mu, mu)
    assert p.tau_min == tuple(-t for t in p.tau_max)


def test_torque_override_takes_one_or_three_numbers():
    p = ClimberParams.from_name("table1")
    assert p.with_overrides({"tau_max": "7"}).tau_max == (7.0, 7.0, 7.0)
    assert p.with_overrides({"tau_max": "6,7,8"}).tau_max == (6.0, 7.0, 8.0)
    with pytest.raises(ParameterError, match="tau_max"):
        p.with_overrides({"tau_max": "1,2"})


@pytest.mark.parametrize(
    ("key", "value", "words"),
    [("W", "0", "positive"), ("W", "-3", "positive"), ("a", "-0.1", "positive"),
     ("L", "0", "positive"), ("mu_left", "-0.1", "negative"), ("tau_min", "9", "tau_min > "),
     ("W", "nan", "finite"), ("b", "inf", "finite"), ("colour", "red", "unknown key"),
     ("h", "abc", "not a number")],
)
def test_meaningless_values_are_refused_with_key_and_value(key, value, words):
    with pytest.raises(ParameterError) as err:
        ClimberParams.from_name("table1").with_overrides({key: value})
    msg = str(err.value)
    assert key in msg and words in msg


def test_unknown_set_and_missing_file():
    with pytest.raises(ParameterError, match="no such file"):
        ClimberParams.resolve("table9")


def test_parameter_file_roundtrip(tmp_path):
    p = ClimberParams.from_name("table2").with_overrides({"h": "0.3"})
    f = tmp_path / "p.yaml"
    import yaml

    f.write_text(yaml.safe_dump(p.to_dict()))
    q = ClimberParams.from_file(f)
    assert q == p and q.key() == p.key()


def test_key_changes_with_any_value():
    p = ClimberParams.from_name("table1")
    assert p.key() != p.with_overrides({"mu_right": "0.81"}).key()


def test_set_args_need_equals():
    with pytest.raises(ParameterError):
        parse_set_args(["W10"])


def test_default_load_is_the_weight():
    p = ClimberParams.from_name("table1")
    assert p.force == (0.0, -37.81, 0.0)
    assert math.isclose(p.with_overrides({"load": "1,-2,0.5"}).force[2], 0.5)


# ----------------------------------------------------------------- files: no silent coercion
TABLE1 = """W: 37.81
a: 0.152
b: 0.152
L: 0.304
tau_max: [5.74, 5.74, 5.74]
tau_min: [-5.74, -5.74, -5.74]
"""


@pytest.mark.parametrize(("text", "key", "words"), [
    (TABLE1 + "W: 40\n", "W", "given twice"),
    (TABLE1.replace("W: 37.81", "W: true"), "W", "a boolean"),
    (TABLE1.replace("a: 0.152", "a: false"), "a", "a boolean"),
    (TABLE1.replace("tau_max: [5.74, 5.74, 5.74]", "tau_max: null"), "tau_max", "three"),
    (TABLE1.replace("tau_max: [5.74, 5.74, 5.74]", "tau_max: 5.74"), "tau_max", "three"),
    (TABLE1.replace("tau_min: [-5.74, -5.74, -5.74]", "tau_min: [-5.74, -5.74]"), "tau_min",
     "three"),
    (TABLE1.replace("W: 37.81", "W: 1e308"), "W", "limit"),
    (TABLE1.replace("L: 0.304", "L: 1.0e+300"), "L", "limit"),
    (TABLE1 + "load: [0, true, 0]\n", "load", "a boolean"),
])
def test_a_parameter_file_is_taken_as_written_or_refused(tmp_path, capsys, text, key, words):
    from fws_planner.cli import main

    f = tmp_path / "robot.yaml"
    f.write_text(text)
    with pytest.raises(ParameterError) as err:
        ClimberParams.from_file(f)
    assert err.value.key == key and words in str(err.value)
    rc = main(["map", "--params", str(f), "--depth", "2"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and key in lines[0] and words in lines[0]


def test_the_shipped_files_and_their_round_trip_still_load(tmp_path):
    import json

    for name in ("table1", "table2", "table3"):
        p = ClimberParams.from_name(name)
        f = tmp_path / f"{name}.json"
        f.write_text(json.dumps(p.to_dict()))
        assert ClimberParams.from_file(f) == p


def test_a_huge_parameter_file_is_refused_before_parsing(tmp_path):
    from fws_planner.core.params import MAX_FILE_BYTES

    f = tmp_path / "big.yaml"
    f.write_text("W: 1\n" + "# x\n" * (MAX_FILE_BYTES // 4 + 1))
    with pytest.raises(ParameterError, match="larger than the limit"):
        ClimberParams.from_file(f)


def test_overrides_refuse_booleans_and_huge_values_too():
    p = ClimberParams.from_name("table1")
    with pytest.raises(ParameterError, match="limit"):
        p.with_overrides({"W": "1e308"})
    with pytest.raises(ParameterError, match="boolean"):
        p.with_overrides({"mu": True})
