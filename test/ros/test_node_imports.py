"""Starting the node loads no figures, no scale-out, no baseline and no reference solver.

The node imports ``fws_planner.ros.node`` at start; a fresh interpreter shows what that
pulls in. matplotlib (figures), dask / distributed (scale-out), ompl (the benchmark
baseline) and clarabel (the reference LP of core.margin) are for other jobs.
"""

from __future__ import annotations

import ast
import subprocess
import sys

CHECK = ("import sys, fws_planner.ros.node as n; print(sorted(m for m in sys.modules if "
         "m.split('.')[0] in {'matplotlib','clarabel','dask','distributed','ompl'}))")


def test_importing_the_node_loads_no_heavy_module():
    out = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True,
                         timeout=120, check=True)
    loaded = ast.literal_eval(out.stdout.strip())  # the sorted names of those modules
    assert loaded == [], loaded
