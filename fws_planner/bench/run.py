"""One benchmark run: every benchmark of a :class:`BenchConfig` on the same inputs, in one
process (the memory probes in subprocesses), gathered into a :class:`BenchReport`.

Examples
--------
>>> from dataclasses import replace
>>> rep = run_benchmarks(replace(BenchConfig.tiny(), pairs=1, disconnected_pairs=0))
>>> rep.summary["depth"], rep.summary["false_feasible_default"], len(rep.build)
(3, 0, 4)
"""

from __future__ import annotations

import time

from fws_planner.bench.brackets import bench_brackets
from fws_planner.bench.build import bench_build
from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.machine import load_average, machine_info
from fws_planner.bench.memory import bench_memory
from fws_planner.bench.optimum import References
from fws_planner.bench.paths import bench_paths
from fws_planner.bench.planning import bench_planning
from fws_planner.bench.results import BenchReport, BuildRow, MemoryRow
from fws_planner.bench.summary import summarise, targets
from fws_planner.bench.throughput import bench_throughput
from fws_planner.bench.world import bench_world
from fws_planner.core.progress import progress_bar


def run_benchmarks(cfg: BenchConfig, progress: bool = False) -> BenchReport:
    """Run every benchmark of ``cfg`` in this process (memory: in subprocesses).

    Parameters
    ----------
    cfg : BenchConfig
        What the run covers.
    progress : bool
        Show a progress bar on stderr (one step per build, throughput, planning and
        memory probe).

    Returns
    -------
    BenchReport
        Every table, the ``summary``, the targets and the run's wall time (s).
    """
    t_start = time.perf_counter()
    machine = machine_info()
    mem_tables = tuple(dict.fromkeys(cfg.tables + (cfg.plan_table,))) if cfg.memory else ()
    steps = len(cfg.tables) * len(cfg.depths) + 5 + len(mem_tables) + int(cfg.world)
    bar = progress_bar(steps, enabled=progress, unit="step")

    def step(text: str) -> None:
        """Start the next step: the bar shows ``text``."""
        if bar is not None:
            bar.set_description(text)

    def done() -> None:
        if bar is not None:
            bar.update(1)

    build: list[BuildRow] = []
    for t in cfg.tables:
        for d in cfg.depths:
            step(f"build {t} depth {d}")
            build.extend(bench_build(t, d, cfg))
            done()
    step("per-configuration d*")
    throughput = bench_throughput(cfg)
    done()
    step("dense reference grids")
    refs = References.build(model_of(cfg.plan_table), cfg)
    done()
    step("planning")
    pairs, plan_summary, plan_info = bench_planning(cfg, progress=step, refs=refs)
    done()
    step("A -> B")
    paths, paths_info = bench_paths(cfg, refs.optimum if cfg.plan_table == "table2" else None)
    done()
    step("design brackets")
    brackets = bench_brackets(cfg)
    done()
    world = None
    if cfg.world:
        step("world")
        world = bench_world(cfg, progress=step)
        done()
    memory: list[MemoryRow] = []
    for t in mem_tables:
        step(f"memory {t} depth {cfg.deepest}")
        memory.append(bench_memory(t, cfg.deepest))
        done()
    if bar is not None:
        bar.close()
    summary = summarise(cfg, build, plan_summary, memory, pairs, paths, brackets, world)
    machine["loadavg_end"] = load_average()
    return BenchReport(cfg, machine, tuple(build), tuple(throughput), tuple(pairs),
                       tuple(plan_summary), plan_info, tuple(memory),
                       tuple(targets(cfg, summary, pairs, build)), summary,
                       time.perf_counter() - t_start, tuple(paths), paths_info,
                       tuple(brackets), world)
