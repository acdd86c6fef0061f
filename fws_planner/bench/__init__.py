"""Benchmarks side by side: the FW cell tests, a uniform grid of LPs, and OMPL, in one run
(behind ``fws bench``; a leaf: only the CLI imports it, and only when the command runs).

Every benchmark is a function that returns frozen result rows (dataclasses with SI units,
:mod:`~fws_planner.bench.results`); :func:`run_benchmarks` runs them all on the same inputs
in one process and returns a :class:`BenchReport`, whose :meth:`~BenchReport.to_dict` is
the ``fws bench --json`` document and whose :func:`format_report` is the table printed on
stdout.

1. :func:`bench_build` (:mod:`~fws_planner.bench.build`) - the FW of a parameter set at
   one depth, built by the default (interval) cell test and by the source paper's test,
   against a uniform grid at the finest resolution of the same depth whose d* comes from
   one scipy HiGHS LP per point or from the vectorised closed form; accuracy against the
   dense reference grid of :mod:`~fws_planner.bench.reference`.
2. :func:`bench_throughput` (:mod:`~fws_planner.bench.throughput`) - configurations per
   second of the vectorised d* against one clarabel LP and one HiGHS LP per configuration.
3. :func:`bench_planning` (:mod:`~fws_planner.bench.planning`) - the FW planner (distance
   and margin weights, cached FW and from a cold start) against OMPL's RRTConnect
   (:mod:`~fws_planner.bench.ompl_baseline`) on random start/goal pairs, some of them with
   no feasible connection; every returned path is re-checked by dense sampling
   (:mod:`~fws_planner.bench.pathcheck`).
4. :func:`bench_memory` (:mod:`~fws_planner.bench.memory`) - the size of an FW with its
   search graph, measured in a fresh subprocess.
5. :func:`~fws_planner.bench.paths.bench_paths` - the paper's Table 2 A -> B with every
   weight; :func:`~fws_planner.bench.brackets.bench_brackets` - the design areas' brackets.
6. :func:`bench_world` (:mod:`~fws_planner.bench.world`) - the robot in its world (issue
   18): coverage with solid walls and obstacles against an independent dense truth, what
   the walls remove from the paper's feasible area, the geometry's build cost, and A -> B
   in both worlds. Every other benchmark runs in the paper's world (:func:`model_of`).

:mod:`~fws_planner.bench.summary` reduces a run to the ``summary`` object and the targets,
:mod:`~fws_planner.bench.report` formats it as text, :mod:`~fws_planner.bench.docs_writer`
as markdown for the docs, :mod:`~fws_planner.bench.machine` describes the machine.

Wall times are medians of repeats; on a shared machine the ratios measured in one run are
what holds, not the absolute seconds.
"""

from fws_planner.bench.build import bench_build
from fws_planner.bench.config import BenchConfig, model_of, params_of
from fws_planner.bench.docs_writer import markdown_tables, replace_marked_block
from fws_planner.bench.machine import machine_info
from fws_planner.bench.memory import bench_memory, memory_probe
from fws_planner.bench.planning import bench_planning
from fws_planner.bench.reference import grid_accuracy, reference_grid
from fws_planner.bench.report import format_report
from fws_planner.bench.results import (
    BenchReport,
    BuildRow,
    MemoryRow,
    PairResult,
    PlanSummary,
    Target,
    ThroughputRow,
)
from fws_planner.bench.run import run_benchmarks
from fws_planner.bench.throughput import bench_throughput
from fws_planner.bench.world import WorldResult, WorldTruth, bench_world

__all__ = [
    "BenchConfig",
    "BenchReport",
    "BuildRow",
    "MemoryRow",
    "PairResult",
    "PlanSummary",
    "Target",
    "ThroughputRow",
    "WorldResult",
    "WorldTruth",
    "bench_build",
    "bench_memory",
    "bench_planning",
    "bench_throughput",
    "bench_world",
    "format_report",
    "grid_accuracy",
    "machine_info",
    "markdown_tables",
    "memory_probe",
    "model_of",
    "params_of",
    "reference_grid",
    "replace_marked_block",
    "run_benchmarks",
]
