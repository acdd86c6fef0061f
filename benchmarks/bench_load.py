"""Reliability benchmarks (issue 7): ~/plan latency under load, and memory over a storm.

Run from the repository root:

    .venv/bin/python benchmarks/bench_load.py [--rounds 3] [--no-storm] [--json FILE] [--no-docs]

1. Load: ``python -m fws_planner.node`` alone (fresh cache, random private ROS_DOMAIN_ID,
   DDS on loopback), the Table 1 stance of the mock, its FW cached; a client node in this
   process holds 10 GetPlan clients, one thread each, released together, 20 calls each
   (``--rounds`` times). Requests and harness are test/ros/test_load.py's, from
   :mod:`fws_planner.ros.harness` (:func:`make_requests`, :func:`hammer`): distinct
   (start, goal) pairs in the chart, each answer checked against its own request. Reported:
   round trip median / p95 / max, calls per second, and, for scale, the same requests one
   at a time from one client.
2. Storm: the planner with the mock climber (the harness's ``start_pair``), the storm of
   test/ros/test_storm.py (a warm-up storm of the same size, then 1000 messages within
   6 s); reported: the node's resident memory before and after, and the time the storm
   took.

It replaces the block between the ``bench:load`` markers of docs/reliability.md
with the numbers, the machine and the date.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

import psutil

from fws_planner.bench import machine_info, replace_marked_block
from fws_planner.ros import harness as h
from fws_planner.ros.processes import private_domain
from msg_adapters.grid import occupancy_from_msg

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- bench:load:start -->", "<!-- bench:load:end -->"
DOC = ROOT / "docs" / "reliability.md"
#: Requests of the one-client warm-up, and how many of them are not counted.
SEQUENTIAL, WARM_UP = 40, 10


def run_load(rounds: int) -> dict:
    """Round trips of ~/plan from 10 clients at once, ``rounds`` times, and one at a time."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_load_"))
    out: dict = {"clients": h.CLIENTS, "calls": h.CALLS, "rounds": rounds}
    with h.start_alone(tmp, domain=private_domain(),
                       client_name="fws_bench_load_client") as pair:
        if not h.serve_stance(pair, h.START_STANCE):  # the mock's stance, its FW built
            raise RuntimeError(f"no FW for the mock's stance:\n{pair.log()[-3000:]}")
        node = pair.client.node
        n = h.CLIENTS * h.CALLS
        cases = h.make_requests(h.fw_of(h.START_STANCE), n * rounds + SEQUENTIAL, seed=11)
        proc = psutil.Process(pair.planner.pid)
        # one client, one call at a time (warm-up first)
        seq = cases[:SEQUENTIAL]
        res = h.hammer(node, "/fws_planner/plan", [[h.request_of(s, g) for s, g, _ in seq]])[0]
        out["sequential_ms"] = [1e3 * dt for _, dt in res[WARM_UP:]]
        out["rss_mb_before"] = proc.memory_info().rss / 2**20
        rts, walls, bad = [], [], 0
        for r in range(rounds):
            chunk = cases[SEQUENTIAL + r * n: SEQUENTIAL + (r + 1) * n]
            batches = [[h.request_of(s, g) for s, g, _ in chunk[i * h.CALLS:(i + 1) * h.CALLS]]
                       for i in range(h.CLIENTS)]
            t0 = time.perf_counter()
            results = h.hammer(node, "/fws_planner/plan", batches)
            walls.append(time.perf_counter() - t0)
            for i, batch in enumerate(results):
                for j, (resp, dt) in enumerate(batch):
                    s, g, _ = chunk[i * h.CALLS + j]
                    bad += not h.answers_request(resp, s, g)
                    rts.append(1e3 * dt)
        out["concurrent_ms"] = rts
        out["walls_s"] = walls
        out["wrong_or_missing"] = bad
        out["rss_mb_after"] = proc.memory_info().rss / 2**20
    return out


def run_storm() -> dict:
    """The node's memory and the time over a storm (after a warm-up storm)."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_storm_"))
    with h.start_pair(tmp, h.STORM_PLANNER_PARAMS, domain=private_domain(),
                      client_name="fws_bench_storm_client") as pair:
        c = pair.client
        pubs = h.input_publishers(c)
        rng = random.Random(12345)
        reference = occupancy_from_msg(c.get_map().map)
        time.sleep(1.0)
        h.storm(c, pubs, h.storm_items(rng, h.STORM), h.STORM_SECONDS)
        if not h.settle(c, reference):
            raise RuntimeError("no settle after the warm-up")
        rss0 = h.rss_mb(pair.planner.pid)
        items = h.storm_items(rng, h.STORM)
        seconds, calls = h.storm(c, pubs, items, h.STORM_SECONDS)
        c.wait_for(lambda: calls.answered == len(calls.futures), 120)
        settled = h.settle(c, reference)
        return {"messages": len(items), "malformed": sum(not v for *_, v in items),
                "service_calls": len(calls.futures), "answered": calls.answered,
                "seconds": seconds, "settled": settled, "rss_mb_before": rss0,
                "rss_mb_after": h.rss_mb(pair.planner.pid), "bound_mb": h.RSS_GROWTH_MB}


def table(load: dict, storm: dict | None, machine: dict) -> str:
    """The docs' Markdown block of the results."""
    c, s = load["concurrent_ms"], load["sequential_ms"]
    rate = len(c) / sum(load["walls_s"])
    lines = [
        f"Measured {machine['date']} on {machine['cpu']}, {machine['nproc']} cores, Python "
        f"{machine['python']}, load average {machine['loadavg_start'][0]:.1f} at the start "
        f"(a machine shared with other jobs), commit {machine['git']} "
        "(`.venv/bin/python benchmarks/bench_load.py`; the clients are in the benchmark "
        "process: a round trip includes both ends' Python and DDS on loopback).", "",
        "| measure | result |", "|---|---|",
        f"| `~/plan`, {load['clients']} clients x {load['calls']} calls at once, "
        f"x {load['rounds']} rounds: round trip median / p95 / max | "
        f"{statistics.median(c):.0f} / {h.percentile(c, 95):.0f} / {max(c):.0f} ms |",
        f"| the same: calls answered per second | {rate:.0f} |",
        f"| the same: answers missing or not their request's | {load['wrong_or_missing']} of "
        f"{len(c)} |",
        f"| the same requests one at a time, one client: median / p95 | "
        f"{statistics.median(s):.1f} / {h.percentile(s, 95):.1f} ms |",
        f"| node resident memory before / after the load | {load['rss_mb_before']:.0f} / "
        f"{load['rss_mb_after']:.0f} MB |",
    ]
    if storm:
        lines += [
            f"| storm: {storm['messages']} messages ({storm['malformed']} malformed, "
            f"{storm['service_calls']} service calls) sent in | {storm['seconds']:.1f} s; "
            f"{storm['answered']} calls answered; back on the robot's stance: "
            f"{'yes' if storm['settled'] else 'NO'} |",
            f"| storm: node resident memory before / after (test bound: growth < "
            f"{storm['bound_mb']:.0f} MB) | {storm['rss_mb_before']:.1f} / "
            f"{storm['rss_mb_after']:.1f} MB "
            f"({storm['rss_mb_after'] - storm['rss_mb_before']:+.1f} MB) |",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--no-storm", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--no-docs", action="store_true")
    args = ap.parse_args(argv)
    machine = machine_info()
    load = run_load(args.rounds)
    storm = None if args.no_storm else run_storm()
    text = table(load, storm, machine)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"load": load, "storm": storm, "machine": machine},
                                        indent=1))
    if not args.no_docs:
        replace_marked_block(DOC, START, END, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
