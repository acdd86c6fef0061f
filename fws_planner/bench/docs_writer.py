"""Keeping measured numbers in the docs current: markdown tables of a ``fws bench --json``
document, and :func:`replace_marked_block` (also used by the scripts in benchmarks/)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fws_planner.bench.tables import fmt_value, markdown_table, outcome_counts
from fws_planner.bench.world_tables import world_markdown


def replace_marked_block(path: str | Path, start: str, end: str, text: str) -> bool:
    r"""Put ``text`` between the ``start`` and ``end`` marker lines of the file ``path``.

    Parameters
    ----------
    path : str or pathlib.Path
        The document.
    start, end : str
        The marker lines (kept).
    text : str
        The new block.

    Returns
    -------
    bool
        False, writing nothing, when the file or a marker is missing.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "doc.md"
    >>> _ = f.write_text("a\n<!-- s -->\nold\n<!-- e -->\nb\n")
    >>> replace_marked_block(f, "<!-- s -->", "<!-- e -->", "new"), f.read_text()
    (True, 'a\n<!-- s -->\nnew\n<!-- e -->\nb\n')
    """
    path = Path(path)
    if not path.is_file():
        return False
    doc = path.read_text()
    if start not in doc or end not in doc:
        return False
    head, rest = doc.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{start}\n{text}\n{end}{tail}")
    return True


def _ratio_text(r: dict[str, Any], base: dict[str, Any] | None) -> str:
    """``wall ratio / cpu ratio`` of a build row against the default row."""
    if base is None or r["method"] == "default":
        return "1"
    return (f"{fmt_value(r['seconds'] / base['seconds'])} / "
            f"{fmt_value(r['cpu_seconds'] / base['cpu_seconds'])}")


def _build_table(build: list[dict[str, Any]]) -> str:
    base = {(r["table"], r["depth"]): r for r in build if r["method"] == "default"}
    return markdown_table(
        ["table", "depth", "method", "wall s", "cpu s", "x default (wall / cpu)",
         "d* evals", "misclassified rad^2", "unresolved rad^2", "decidable mixed rad^2",
         "coverage (bound)", "false-feasible cells", "note"],
        [[r["table"], r["depth"], r["method"], r["seconds"], r["cpu_seconds"],
          _ratio_text(r, base.get((r["table"], r["depth"]))), r["d_star_evaluations"],
          r["misclassified_area"], r["unresolved_area"], r.get("decidable_mixed_area"),
          (f"{fmt_value(r['coverage'])} ({fmt_value(r.get('coverage_bound'))})"
           if r.get("coverage") is not None else "-"), r["false_feasible_cells"],
          (f"extrapolated from {r['extrapolated_from']} points"
           if r.get("extrapolated_from") else "")] for r in build])


def _paths_table(rows: list[dict[str, Any]]) -> str:
    return markdown_table(
        ["depth", "weight", "body travel m", "min d*/W", "margin cost m", "x grid optimum",
         "certified", "plan s"],
        [[r["depth"], r["weight"], r["length_body"], r["min_d_star_over_w"], r["margin_cost"],
          r["cost_ratio"], r["certified"], r["seconds"]] for r in rows])


def _brackets_table(rows: list[dict[str, Any]]) -> str:
    return markdown_table(
        ["table", "depth", "feasible cm^2", "unresolved cm^2", "unresolved / feasible",
         "truth cm^2", "truth in bracket"],
        [[r["table"], r["depth"], r["feasible_area"] * 1e4, r["unresolved_area"] * 1e4,
          r["bracket_ratio"], r["true_area"] * 1e4, r["inside"]] for r in rows])


def _planning_table(summary: list[dict[str, Any]]) -> str:
    return markdown_table(
        ["method", "success", "success (connected pairs)", "median s (cached)",
         "median s cold", "median body length m", "median min d* N",
         "disconnected pairs answered"],
        [[r["method"], r["success_rate"], r["success_rate_connected"], r["median_seconds"],
          r["median_seconds_cold"], r["median_length_body"], r["median_min_d_star"],
          outcome_counts(r["disconnected"])] for r in summary])


def markdown_tables(doc: dict[str, Any]) -> str:
    """Markdown tables of a ``fws bench --json`` document (for the README and docs).

    >>> print(markdown_tables({"machine": {"nproc": 2, "cpu": "x", "date": "d"}, "build": [],
    ...                        "summary": {"depth": 8}}).splitlines()[0])
    Measured on 2 cores (x), d.
    """
    m = doc.get("machine", {})
    tables = []
    if doc.get("build"):
        tables.append(_build_table(doc["build"]))
    if doc.get("throughput"):
        tables.append(markdown_table(
            ["route", "configs/s", "x slower than vectorised", "max abs d* diff (N)"],
            [[r["route"], r["configs_per_second"], r["slowdown_vs_vectorised"],
              r["max_abs_diff"]] for r in doc["throughput"]]))
    if doc.get("planning", {}).get("summary"):
        tables.append(_planning_table(doc["planning"]["summary"]))
    if doc.get("paths", {}).get("rows"):
        tables.append(_paths_table(doc["paths"]["rows"]))
    if doc.get("brackets"):
        tables.append(_brackets_table(doc["brackets"]))
    if doc.get("memory"):
        tables.append(markdown_table(
            ["table", "depth", "leaves", "graph nodes / edges", "retained MB",
             "tracemalloc peak MB", "RSS growth MB"],
            [[r["table"], r["depth"], r["leaves"], f"{r['graph_nodes']} / {r['graph_edges']}",
              r["fw_mb"], r["peak_mb"], r["rss_growth_mb"]] for r in doc["memory"]]))
    tables += world_markdown(doc.get("world") or {})
    if doc.get("targets"):
        tables.append(markdown_table(["target", "wanted", "measured", "met"],
                                     [[t["name"], t["target"], t["measured"], t["met"]]
                                      for t in doc["targets"]]))
    out = [f"Measured on {m.get('nproc')} cores ({m.get('cpu')}), {m.get('date')}"
           + (f", commit {m['git']}" if m.get("git") else "") + "."]
    for t in tables:
        out += ["", t]
    out += ["", "`summary`: `" + json.dumps(doc.get("summary", {})) + "`"]
    return "\n".join(out)
