"""Gaits: every transfer feasible in both stances, the climb reaches its height, FWs reused."""

from __future__ import annotations

import numpy as np
import pytest

from fws_planner import ClimberParams
from fws_planner.core import margin
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.gait import plan_climb
from fws_planner.planning.planner import verify_path
from fws_planner.planning.stance import LIMBS, Stance

CLIMB = 2.0


@pytest.fixture(scope="module")
def params():
    return ClimberParams.from_name("table3")


@pytest.fixture(scope="module")
def cache():
    return FwCache(capacity=32)


@pytest.fixture(scope="module")
def gait(params, cache):
    return plan_climb(params, CLIMB, depth=7, cache=cache)


def _world(stance, model, q):
    return model.body_position(np.asarray(q)) + np.array([0.0, stance.y_left])


def test_climb_reaches_the_requested_height(gait):
    assert gait.climbed >= CLIMB
    start = gait.segments[0].path.waypoints[0].body
    end = gait.segments[-1].path.waypoints[-1].body
    assert end[1] - start[1] == pytest.approx(gait.climbed)
    assert len(gait.transfers) >= 3  # a 2 m climb needs several pull-ups
    assert len(gait.segments) == len(gait.stances) == len(gait.transfers) + 1


def test_every_transfer_is_feasible_in_both_stances(gait, params):
    for t in gait.transfers:
        a, b = gait.stances[t.from_index], gait.stances[t.to_index]
        ma, mb = a.model(params), b.model(params)
        qa, qb = np.array(t.q_from), np.array(t.q_to)
        assert margin.feasible(ma, qa[None])[0] and margin.feasible(mb, qb[None])[0]
        assert margin.evaluate(ma, qa).d_star > 0 and margin.evaluate(mb, qb).d_star > 0
        # the same body position in both charts, in feasible cells of both FWs
        np.testing.assert_allclose(_world(a, ma, qa), t.body, atol=1e-9)
        np.testing.assert_allclose(_world(b, mb, qb), t.body, atol=1e-9)
        assert gait.fws[t.from_index].label_at(qa[None])[0] == FEASIBLE
        assert gait.fws[t.to_index].label_at(qb[None])[0] == FEASIBLE
        # the motions meet the transfer in both charts
        last = np.array(gait.segments[t.from_index].path.waypoints[-1].q)
        first = np.array(gait.segments[t.to_index].path.waypoints[0].q)
        np.testing.assert_allclose(last, qa)
        np.testing.assert_allclose(np.angle(np.exp(1j * (first - qb))), 0.0, atol=1e-9)


def test_limbs_placed_ahead_and_lifted_consistently(gait):
    for t in gait.transfers:
        a, b = gait.stances[t.from_index], gait.stances[t.to_index]
        before = {a.left: a.y_left, a.right: a.y_right}
        after = {b.left: b.y_left, b.right: b.y_right}
        assert t.placed not in before and t.placed in after
        assert t.lifted in before and t.lifted not in after
        kept = (set(before) & set(after)).pop()
        assert before[kept] == after[kept]  # the other limb does not move
        # the placed limb takes the lifted one's wall (either wall may be stepped)
        assert (t.placed == b.left) == (t.lifted == a.left)
    for s in gait.stances:
        assert s.left != s.right and {s.left, s.right} <= set(LIMBS)
        # every contact is one of the generated footholds, with its coefficient
        for wall, y, mu, hold in (("left", s.y_left, s.mu_left, s.hold_left),
                                  ("right", s.y_right, s.mu_right, s.hold_right)):
            assert gait.holds[hold].wall == wall and gait.holds[hold].y == y
            assert gait.holds[hold].mu == mu == 0.8


def test_every_segment_is_feasible_in_its_stance(gait, params):
    for seg in gait.segments:
        stance = gait.stances[seg.stance]
        model = stance.model(params)
        qs = seg.path.qs
        assert verify_path(model, qs) > 0
        np.testing.assert_allclose(_world(stance, model, qs), seg.path.bodies, atol=1e-9)
        assert (np.abs(np.diff(qs, axis=0)) < 0.5).all()  # continuous in its chart


def test_fws_are_reused_by_translation(gait, params, cache):
    heights = {(s.h, s.pose) for s in gait.stances}
    assert gait.stats["distinct_fws"] == len(heights) <= len(gait.stances)
    # translated stances share their records and transfer edges, not only their FWs
    assert gait.stats["stance_graph"]["edges_translated"] > 0
    assert gait.stats["stance_graph"]["records_computed"] < \
        gait.stats["stance_graph"]["stances_touched"]
    assert Stance("limb1", "limb2", 0.0, 0.4).model(params).key() == \
        Stance("limb2", "limb3", 1.7, 2.1).model(params).key()
    again = plan_climb(params, CLIMB, depth=7, cache=cache)
    assert again.stats["fw_builds"] == 0
    assert again.to_dict() == gait.to_dict()


def test_json_document_has_the_contract_keys(gait):
    doc = gait.to_dict()
    assert set(doc) == {"stances", "segments", "transfers", "climbed", "reached", "holds"}
    assert doc["reached"] is True and "reason" not in doc
    s = doc["stances"][0]
    assert set(s) == {"left", "right", "pose"} and set(s["left"]) == {"limb", "y", "hold", "mu"}
    assert s["left"] == {"limb": "limb1", "y": 0.0, "hold": 0, "mu": 0.8} and s["pose"] in (1, 2)
    assert doc["holds"][0] == {"wall": "left", "y": 0.0, "mu": 0.8}
    seg = doc["segments"][1]
    assert set(seg) == {"stance", "waypoints"} and seg["stance"] == 1
    assert set(seg["waypoints"][0]) == {"q", "body", "torques", "friction_ratio", "d_star"}
    t = doc["transfers"][0]
    assert set(t) == {"from", "to", "body", "q_from", "q_to", "placed", "lifted"}
    assert (t["from"], t["to"]) == (0, 1)


def test_start_body_and_refusals(params, cache):
    g = plan_climb(params, 0.3, depth=7, cache=cache, start_body=(0.5, 0.3))
    assert g.segments[0].path.waypoints[0].body == pytest.approx((0.5, 0.3))
    assert g.climbed >= 0.3
    with pytest.raises(InputError):
        plan_climb(params, 0.3, depth=7, cache=cache, start_body=(0.1, 3.0))
    with pytest.raises(ParameterError):
        plan_climb(params, -1.0, depth=7, cache=cache)
    weak = params.with_overrides({"mu": "0.05"})
    with pytest.raises(PlanningError) as exc:
        plan_climb(weak, 1.0, depth=5)
    assert exc.value.reason in ("start_infeasible", "no_connection")


# --------------------------------------------------------------------------- CLI contract
def test_cli_gait_writes_the_contract_json_and_figure_15(tmp_path):
    import json

    from fws_planner.cli.parser import main

    out, png = tmp_path / "gait.json", tmp_path / "gait.png"
    assert main(["gait", "--params", "table3", "--climb", "0.8", "--depth", "6",
                 "--cache-dir", str(tmp_path / "cache"), "--out", str(out),
                 "--png", str(png)]) == 0
    doc = json.loads(out.read_text())
    assert {"stances", "segments", "transfers", "climbed"} <= set(doc)
    assert doc["climbed"] >= 0.8 and doc["params"]["h"] == 0.4
    assert doc["reached"] is True
    assert doc["stances"][0]["left"] == {"limb": "limb1", "y": 0.0, "hold": 0, "mu": 0.8}
    assert doc["stances"][0]["right"]["y"] == 0.4 and doc["stances"][0]["right"]["mu"] == 0.8
    for t in doc["transfers"]:
        assert set(t) == {"from", "to", "body", "q_from", "q_to", "placed", "lifted"}
    assert [s["stance"] for s in doc["segments"]] == list(range(len(doc["stances"])))
    assert png.stat().st_size > 20_000
    assert list((tmp_path / "cache").glob("*.npz"))


@pytest.mark.parametrize("args, needle", [
    (["--climb", "-1"], "climb"),
    (["--climb", "x"], "climb"),
    ([], "--climb"),
    (["--climb", "1", "--start-body", "0.5"], "--start-body"),
    (["--climb", "1", "--set", "mu=-1"], "mu"),
])
def test_cli_gait_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, needle):
    from fws_planner.cli.parser import main

    assert main(["gait", "--depth", "5", "--out", str(tmp_path / "g.json"), *args]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("fws gait: error: ") and needle in err[0]
