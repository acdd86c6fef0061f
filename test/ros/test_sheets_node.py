"""Maps that agree with plans, over DDS (issue 11, item 3).

The node publishes one OccupancyGrid per sheet of the left limb,
``~/force_workspace/elbow_down`` and ``~/force_workspace/elbow_up`` (transient local: a
late subscriber gets them). Plans to goals drawn at random from the free cells of both
sheets (not hand-picked) are asked for, each goal on its own sheet (an elbow-up goal as
the elbow-up configuration of its body position, in the stance's chart: a body goal in
``world`` is taken on the ``left_elbow`` sheet, elbow down); every point of each plan's
``~/body_path`` lies in a free cell of the map of the sheet its configuration is on, and
the markers colour the path by that sheet. ``~/force_workspace`` is the map of the sheet
the robot is on.
"""

from __future__ import annotations

import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid

from fws_planner.ros import runtime
from fws_planner.ros.harness import START_BODY, START_STANCE, model_of, start_pair
from fws_planner.ros.worker import sheet_of
from msg_adapters.grid import SHEETS, occupancy_from_msg
from msg_adapters.markers import markers_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, body_path_from_msg, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(400)]

#: Goals drawn per sheet.
GOALS = 4
MODEL = model_of(START_STANCE)


def test_every_plan_point_is_in_a_free_cell_of_its_sheets_map(tmp_path, launched):
    pair = launched(start_pair, tmp_path)
    c = pair.client
    got: dict[str, list[OccupancyGrid]] = {s: [] for s in SHEETS}
    for sheet in SHEETS:  # late subscribers: the latched maps come
        c.node.create_subscription(OccupancyGrid, f"{c.planner}/force_workspace/{sheet}",
                                   got[sheet].append, runtime.latched())
    assert c.wait_for(lambda: all(got[s] for s in SHEETS), 30), pair.logs_text()
    maps = {s: occupancy_from_msg(got[s][-1]) for s in SHEETS}
    assert not np.array_equal(maps[SHEETS[0]].data, maps[SHEETS[1]].data)
    current = occupancy_from_msg(c.snapshot("force_workspace"))
    assert any(np.array_equal(current.data, m.data) for m in maps.values())

    rng = np.random.default_rng(7)
    checked, sheets_seen = 0, set()
    for sheet in SHEETS:
        m = maps[sheet]
        free = np.argwhere(m.data == 0)
        for i, j in free[rng.choice(len(free), GOALS, replace=False)]:
            goal = (m.origin[0] + (j + 0.5) * m.resolution,
                    m.origin[1] + (i + 0.5) * m.resolution)
            end = Endpoint("world", *goal)
            if sheet != SHEETS[0]:
                q = MODEL.ik_body(np.array([START_STANCE.to_stance_frame(goal)]), elbow="up")[0]
                end = Endpoint(START_STANCE.chart, float(q[0]), float(q[1]))
            n_markers = len(c.snapshot("markers"))
            resp = c.plan(PlanRequest(Endpoint("world", *START_BODY), end), timeout=60)
            cp = chart_path_from_msg(resp.plan)
            if not cp.points:  # a goal of the other branch or unconnected: refused, fine
                continue
            stamp = resp.plan.poses[0].header.stamp  # this plan's body path has its stamps

            def this_plans(stamp=stamp):
                bp = c.snapshot("body_path")
                return bp is not None and bp.poses and bp.poses[0].header.stamp == stamp
            assert c.wait_for(this_plans, 10)
            bodies, _t = body_path_from_msg(c.snapshot("body_path"))
            on = [sheet_of(p.q) for p in cp.points]
            sheets_seen.update(on)
            for (x, y), s in zip(bodies, on):
                assert maps[s].value_at(x, y) == 0, (goal, (x, y), s, maps[s].value_at(x, y))
            checked += 1
            scene = c.wait_for(lambda k=n_markers: next(
                (sc for sc in map(markers_from_msg, c.snapshot("markers")[k:])
                 if len(sc.path)), None), 10)
            assert scene is not None and tuple(scene.path_sheets) == tuple(on)
    assert checked >= GOALS, pair.logs_text()
    assert sheets_seen == set(SHEETS)  # plans on both sheets were checked
