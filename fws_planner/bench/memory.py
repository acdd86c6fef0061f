"""Benchmark 4, memory: the size of an FW with its search graph, measured in a fresh
subprocess (tracemalloc: retained and peak; RSS growth; the process's peak RSS)."""

from __future__ import annotations

import gc
import json
import subprocess
import sys
from typing import Any

from fws_planner.bench.config import model_of
from fws_planner.bench.results import MemoryRow
from fws_planner.core.tree import build_force_workspace


def memory_probe(table: str, depth: int) -> dict[str, Any]:
    """Build the FW of ``table`` at ``depth`` and its search graph under tracemalloc.

    Meant to run in a fresh interpreter (see :func:`bench_memory`), so that nothing else
    is allocated around it.

    Parameters
    ----------
    table : str
        Parameter set.
    depth : int
        Tree depth.

    Returns
    -------
    dict
        The fields of :class:`MemoryRow` (sizes in MB = 2^20 bytes).
    """
    import resource
    import tracemalloc

    import psutil

    from fws_planner.planning import graph

    model = model_of(table)
    graph.search_graph(build_force_workspace(model, depth=2))  # warm lazy imports
    gc.collect()
    proc = psutil.Process()
    rss0 = proc.memory_info().rss
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    fw = build_force_workspace(model, depth=depth)
    g = graph.search_graph(fw)
    fw.locate(fw.centres[:1])  # the point locator, built on first use, is part of it
    gc.collect()
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss1 = proc.memory_info().rss
    mb = float(1 << 20)
    maxrss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"table": table, "depth": depth, "leaves": fw.n_leaves,
            "graph_nodes": g.number_of_nodes(), "graph_edges": g.number_of_edges(),
            "fw_mb": (cur - base) / mb, "peak_mb": (peak - base) / mb,
            "rss_growth_mb": (rss1 - rss0) / mb, "peak_rss_mb": maxrss_kb * 1024 / mb}


def bench_memory(table: str, depth: int, timeout: float = 300.0) -> MemoryRow:
    """:func:`memory_probe` in a fresh subprocess (``timeout`` in s)."""
    code = ("import json, sys; from fws_planner.bench.memory import memory_probe; "
            "print(json.dumps(memory_probe(sys.argv[1], int(sys.argv[2]))))")
    out = subprocess.run([sys.executable, "-c", code, table, str(depth)], capture_output=True,
                         text=True, timeout=timeout, check=True)
    return MemoryRow(**json.loads(out.stdout.strip().splitlines()[-1]))
