"""Body-space view of the FW (Figure 8) and the mirror symmetry of Table 1."""

from __future__ import annotations

import numpy as np
import pytest

from fws_planner.core import margin
from fws_planner.core.bodyspace import FREE, OBSTACLE, OUT_OF_REACH, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE, INFEASIBLE
from fws_planner.core.tree import build_force_workspace


def mirrored(bm):
    """The raster reflected about x = L/2 (columns reversed when the grid is symmetric)."""
    return bm.category[:, ::-1], bm.label[:, ::-1]


@pytest.fixture(scope="module")
def table1_fw():
    return build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=7)


def test_table1_body_space_fw_is_mirror_symmetric(table1_fw):
    p = table1_fw.model.params
    res = p.L / 120
    bm = body_map(table1_fw, resolution=res, elbow="down")
    # the raster grid spans [-(a+b), a+b]; reflect each x about L/2 and look it up
    xs = bm.x
    X, Y = np.meshgrid(xs, bm.y)
    inside = (X > 0) & (X < p.L)
    Xm = p.L - X
    q = table1_fw.model.ik_body(np.stack([X, Y], -1), "down")
    qm = table1_fw.model.ik_body(np.stack([Xm, Y], -1), "down")
    ok = inside & np.all(np.isfinite(q), -1) & np.all(np.isfinite(qm), -1)
    # the model itself is exactly symmetric ...
    d = margin.evaluate(table1_fw.model, q[ok]).d_star
    dm = margin.evaluate(table1_fw.model, qm[ok]).d_star
    assert np.allclose(d, dm, atol=1e-9 * p.W)
    # ... and the FW's sound labels never contradict across the mirror
    lab = table1_fw.label_at(q[ok])
    labm = table1_fw.label_at(qm[ok])
    assert not np.any((lab == FEASIBLE) & (labm == INFEASIBLE))
    assert not np.any((lab == INFEASIBLE) & (labm == FEASIBLE))
    # the feasible areas of the two halves agree to within the unresolved band
    left = (X < p.L / 2) & (bm.category == FREE)
    right = (X > p.L / 2) & (bm.category == FREE)
    assert abs(int(left.sum()) - int(right.sum())) < 0.1 * max(int(left.sum()), 1)


def test_table1_has_three_obstacles_attributed_as_in_the_paper(table1_fw):
    """A near the left wall (actuator 1), B below the middle (actuator 2), C near the right
    wall (actuator 3): the paper's account of its Figure 9."""
    p = table1_fw.model.params
    bm = body_map(table1_fw, resolution=p.L / 100, elbow="down")
    names = np.array(table1_fw.binding_names() + [None], dtype=object)
    leaf = np.where(bm.leaf >= 0, bm.leaf, -1)
    binding = names[leaf]
    X, Y = np.meshgrid(bm.x, bm.y)
    obst = bm.category == OBSTACLE
    for name, region in (
        ("actuator_1", X < 0.3 * p.L),
        ("actuator_2", (np.abs(X - p.L / 2) < 0.1 * p.L) & (Y < 0)),
        ("actuator_3", X > 0.7 * p.L),
    ):
        cells = obst & region & (binding == name)
        assert cells.sum() > 20, name
    # and the out-of-reach area surrounds the lens
    assert bm.category[0, 0] == OUT_OF_REACH


def test_body_map_offsets_translate_only(table1_fw):
    a = body_map(table1_fw, resolution=0.01)
    b = body_map(table1_fw, resolution=0.01, y_offset=1.5)
    assert np.array_equal(a.category, b.category)
    assert np.allclose(b.y - a.y, 1.5)
