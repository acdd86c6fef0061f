"""Reliability benchmarks (issue 7): ~/plan latency under load, and memory over a storm.

Run from the repository root:

    .venv/bin/python benchmarks/bench_load.py [--rounds 3] [--no-storm] [--json FILE] [--no-docs]

1. Load: ``python -m fws_planner.node`` alone (fresh cache, random private ROS_DOMAIN_ID,
   DDS on loopback), the Table 1 stance of the mock, its FW cached; a client node in this
   process holds 10 GetPlan clients, one thread each, released together, 20 calls each
   (``--rounds`` times). Requests and harness are test/test_load.py's
   (:func:`make_requests`, :func:`hammer`): distinct (start, goal) pairs in the chart, each
   answer checked against its own request. Reported: round trip median / p95 / max, calls
   per second, and, for scale, the same requests one at a time from one client.
2. Storm: the planner with the mock climber (test/ros_support.py's ``start_pair``), the
   storm of test/test_storm.py (a 200-message warm-up, then 1000 messages within 6 s);
   reported: the node's resident memory before and after, and the time the storm took.

It replaces the block between the ``bench:load`` markers of docs/reliability.md
with the numbers, the machine and the date.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test")]

import numpy as np  # noqa: E402
import psutil  # noqa: E402
from sensor_msgs.msg import MultiDOFJointState  # noqa: E402

from fws_planner.bench.suite import machine_info, replace_marked_block  # noqa: E402
from fws_planner.core.tree import build_force_workspace  # noqa: E402
from fws_planner.ros.node_demo import PlannerClient, ros_env, start_process  # noqa: E402
from msg_adapters.paths import chart_path_from_msg  # noqa: E402

START, END = "<!-- bench:load:start -->", "<!-- bench:load:end -->"
DOC = ROOT / "docs" / "reliability.md"


def _answer_ok(resp, start, goal) -> bool:
    if resp is None:
        return False
    cp = chart_path_from_msg(resp.plan)
    if not cp.points:
        return False
    got = np.array([p.q for p in cp.points])
    d = (np.stack([got[0] - start, got[-1] - goal]) + np.pi) % (2 * np.pi) - np.pi
    return bool(np.max(np.abs(d)) < 1e-9)


def run_load(rounds: int) -> dict:
    import test_load as tl
    from ros_support import model_of

    domain = random.SystemRandom().randint(101, 200)
    env = ros_env(domain)
    os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    tmp = Path(tempfile.mkdtemp(prefix="bench_load_"))
    node = start_process("fws_planner.node", ["--ros-args", "-p",
                                              f"cache.directory:={tmp / 'cache'}"],
                         env, tmp / "node.log", "planner")
    out: dict = {"clients": tl.CLIENTS, "calls": tl.CALLS, "rounds": rounds}
    try:
        with PlannerClient(domain, name="fws_bench_load_client") as client:
            if not client.wait_for_services(90):
                raise RuntimeError(f"node did not come up:\n{node.log()}")
            tl.serve_stance(node, client)  # the mock's stance, its FW built
            fw = build_force_workspace(model_of(tl.STANCE), depth=6)
            n = tl.CLIENTS * tl.CALLS
            cases = tl.make_requests(fw, n * rounds + 40, seed=11)
            proc = psutil.Process(node.pid)
            # one client, one call at a time (warm-up first)
            seq = cases[:40]
            res = tl.hammer(client.node, "/fws_planner/plan",
                            [[tl.request_of(s, g) for s, g, _ in seq]])[0]
            out["sequential_ms"] = [1e3 * dt for _, dt in res[10:]]
            out["rss_mb_before"] = proc.memory_info().rss / 2**20
            rts, walls, bad = [], [], 0
            for r in range(rounds):
                chunk = cases[40 + r * n: 40 + (r + 1) * n]
                batches = [[tl.request_of(s, g) for s, g, _ in chunk[i * tl.CALLS:
                                                                     (i + 1) * tl.CALLS]]
                           for i in range(tl.CLIENTS)]
                t0 = time.perf_counter()
                results = tl.hammer(client.node, "/fws_planner/plan", batches)
                walls.append(time.perf_counter() - t0)
                for i, batch in enumerate(results):
                    for j, (resp, dt) in enumerate(batch):
                        s, g, _ = chunk[i * tl.CALLS + j]
                        bad += not _answer_ok(resp, s, g)
                        rts.append(1e3 * dt)
            out["concurrent_ms"] = rts
            out["walls_s"] = walls
            out["wrong_or_missing"] = bad
            out["rss_mb_after"] = proc.memory_info().rss / 2**20
    finally:
        node.stop(5.0)
    return out


def run_storm() -> dict:
    import test_storm as ts
    from geometry_msgs.msg import WrenchStamped
    from ros_support import start_pair, stop_pair
    from sensor_msgs.msg import JointState

    from msg_adapters.grid import occupancy_from_msg

    env = ros_env(random.SystemRandom().randint(101, 200))
    for key in ("ROS_DOMAIN_ID", "FASTRTPS_DEFAULT_PROFILES_FILE"):  # the client's too
        os.environ[key] = env[key]
    tmp = Path(tempfile.mkdtemp(prefix="bench_storm_"))
    pair = start_pair(tmp, {"diagnostics_period": 0.5, "body_speed": 0.3, "joint_speed": 3.0})
    try:
        n = pair.client.node
        pair.pubs = {"stance": n.create_publisher(MultiDOFJointState, "/stance", 10),
                     "load": n.create_publisher(WrenchStamped, "/load", 10),
                     "joint_states": n.create_publisher(JointState, "/joint_states", 10)}
        rng = random.Random(12345)
        reference = occupancy_from_msg(pair.client.get_map().map)
        time.sleep(1.0)
        ts.storm(pair, ts.storm_items(rng, 200), 1.5)
        if not ts.settle(pair, reference):
            raise RuntimeError("no settle after the warm-up")
        rss0 = ts.rss_mb(pair)
        items = ts.storm_items(rng, ts.STORM)
        seconds, calls = ts.storm(pair, items, ts.STORM_SECONDS)
        pair.client.wait_for(lambda: calls.answered == len(calls.futures), 120)
        settled = ts.settle(pair, reference)
        return {"messages": len(items), "malformed": sum(not v for *_, v in items),
                "service_calls": len(calls.futures), "answered": calls.answered,
                "seconds": seconds, "settled": settled, "rss_mb_before": rss0,
                "rss_mb_after": ts.rss_mb(pair), "bound_mb": ts.RSS_GROWTH_MB}
    finally:
        stop_pair(pair)


def percentile(values, p: float) -> float:
    v = sorted(values)
    return v[min(len(v) - 1, max(0, int(np.ceil(p / 100 * len(v))) - 1))]


def table(load: dict, storm: dict | None, machine: dict) -> str:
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
        f"{statistics.median(c):.0f} / {percentile(c, 95):.0f} / {max(c):.0f} ms |",
        f"| the same: calls answered per second | {rate:.0f} |",
        f"| the same: answers missing or not their request's | {load['wrong_or_missing']} of "
        f"{len(c)} |",
        f"| the same requests one at a time, one client: median / p95 | "
        f"{statistics.median(s):.1f} / {percentile(s, 95):.1f} ms |",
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
