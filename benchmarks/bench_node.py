"""ROS node benchmarks (issue 4): service round trip, stance-to-FW latency, memory, shutdown.

Run from the repository root:

    .venv/bin/python benchmarks/bench_node.py [--calls 60] [--json FILE] [--no-docs]

It starts ``python -m fws_planner.node`` alone (a fresh disk cache, a random private
ROS_DOMAIN_ID, DDS on loopback); a client node in this process plays the robot (publishes
``stance`` and ``joint_states``) and measures:

* round trip of ``~/plan`` on a cached FW (Table 1, the default depth 8 and margin weight):
  call to answer in the client, median and p95 over ``--calls`` calls (target < 50 ms);
* time from publishing a new stance (a new h, so a new FW) to the node's ``FW ready``
  status line (Table 1, the default depth; target < 1.5 s), cold (built) and warm (cache);
* resident memory of the node process with 8 FWs cached (target < 300 MB);
* time from SIGINT to exit (target < 2 s) and the exit status.

It replaces the block between the ``bench:ros`` markers of docs/ros.md with the
numbers, the machine and the date.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

import psutil

from fws_planner.bench import machine_info, replace_marked_block
from fws_planner.planning.planner import resolve_body
from fws_planner.planning.stance import Stance, reading_of
from fws_planner.ros.harness import NODE_DEPTH, START_STANCE, Pair, fw_of, start_alone
from fws_planner.ros.processes import private_domain
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- bench:ros:start -->", "<!-- bench:ros:end -->"
DOC = ROOT / "docs" / "ros.md"
TARGETS = {"round_trip_ms": 50.0, "stance_to_fw_s": 1.5, "rss_mb": 300.0, "shutdown_s": 2.0}
#: Heights of the right contact (m) of the stances published, each a new FW.
HEIGHTS = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07]


def stance_at(h: float) -> Stance:
    """The mock's stance with the right contact at height ``h`` (m)."""
    return Stance(START_STANCE.left, START_STANCE.right, 0.0, h)


def stance_to_fw(pair: Pair, heights: list[float], strict: bool) -> list[float]:
    """Seconds from publishing each stance to its ``FW ready`` line (RuntimeError on none
    if ``strict``)."""
    out = []
    for h in heights:
        st = stance_at(h)
        t0 = time.perf_counter()
        k = pair.publish_stance(st)
        line = pair.client.status_after(k, f"FW ready for {st.chart}", 60.0)
        if strict and not line:
            raise RuntimeError(f"no FW for h={h}:\n{pair.log()[-2000:]}")
        out.append(time.perf_counter() - t0)
        if strict:
            time.sleep(0.2)
    return out


def round_trips(pair: Pair, calls: int) -> tuple[list[float], list[int]]:
    """Round trips (s) and plan sizes of ``calls`` ~/plan calls on the cached FW of the
    last stance published (after 5 warm-up calls)."""
    st = stance_at(HEIGHTS[3])
    fw = fw_of(st)
    q = resolve_body(fw, (0.20, 0.15))
    pub_joints = pair.client.publisher("joint_states")
    time.sleep(1.0)  # discovery of the client's publisher
    pub_joints.publish(joint_state_to_msg(reading_of(st, fw.model, q)))
    time.sleep(0.3)
    requests = [PlanRequest(Endpoint("world", 0.20, 0.15), Endpoint("world", 0.15, 0.20)),
                PlanRequest(Endpoint("world", 0.15, 0.20), Endpoint("world", 0.20, 0.15)),
                PlanRequest(None, Endpoint("world", 0.22, 0.16))]
    rt, sizes = [], []
    for i in range(calls + 5):
        t0 = time.perf_counter()
        resp = pair.client.plan(requests[i % len(requests)], timeout=30)
        dt = time.perf_counter() - t0
        if i >= 5:  # warm-up calls excluded
            rt.append(dt)
            sizes.append(len(resp.plan.poses))
    return rt, sizes


def run(calls: int) -> dict:
    """Every measure of the module docstring, on a planner started here."""
    tmp = Path(tempfile.mkdtemp(prefix="bench_node_"))
    out: dict = {"calls": calls, "load_average": os.getloadavg()[0]}
    with start_alone(tmp, {"cache.capacity": 16}, 60.0, private_domain(),
                     "fws_bench_client") as pair:
        proc = psutil.Process(pair.planner.pid)
        out["rss_mb_idle"] = proc.memory_info().rss / 2**20
        # 1. stance -> ready FW, cold (each h new) and warm (h seen before)
        out["stance_to_fw_cold_s"] = stance_to_fw(pair, HEIGHTS, strict=True)
        out["stance_to_fw_warm_s"] = stance_to_fw(pair, HEIGHTS[:4], strict=False)
        time.sleep(0.5)
        out["rss_mb_8_fws"] = proc.memory_info().rss / 2**20
        # 2. round trip of ~/plan on the cached FW of the last stance published
        rt, sizes = round_trips(pair, calls)
        out["round_trip_ms"] = [1e3 * v for v in rt]
        out["round_trip_poses"] = sizes
        out["rss_mb_after_plans"] = proc.memory_info().rss / 2**20
        # 3. shutdown
        pair.client.close()
        code, seconds = pair.planner.interrupt(signal.SIGINT, 15.0)
        out["shutdown_s"] = seconds
        out["exit_code"] = code
    return out


def summary(res: dict) -> dict:
    rt = sorted(res["round_trip_ms"])
    return {
        "round_trip_ms_median": statistics.median(rt),
        "round_trip_ms_p95": rt[min(len(rt) - 1, int(0.95 * len(rt)))],
        "stance_to_fw_cold_s_median": statistics.median(res["stance_to_fw_cold_s"]),
        "stance_to_fw_cold_s_max": max(res["stance_to_fw_cold_s"]),
        "stance_to_fw_warm_s_median": statistics.median(res["stance_to_fw_warm_s"]),
        "rss_mb_idle": res["rss_mb_idle"],
        "rss_mb_8_fws": res["rss_mb_8_fws"],
        "shutdown_s": res["shutdown_s"],
        "exit_code": res["exit_code"],
        "load_average": res["load_average"],
    }


def table(s: dict, machine: str) -> str:
    def ok(v, target):
        return "yes" if v < target else "NO"

    rows = [
        ("`~/plan` round trip on a cached FW (median / p95)",
         f"{s['round_trip_ms_median']:.1f} / {s['round_trip_ms_p95']:.1f} ms", "< 50 ms",
         ok(s["round_trip_ms_median"], TARGETS["round_trip_ms"])),
        (f"new stance message to ready FW, Table 1 depth {NODE_DEPTH}, built (median / max)",
         f"{s['stance_to_fw_cold_s_median']:.3f} / {s['stance_to_fw_cold_s_max']:.3f} s",
         "< 1.5 s", ok(s["stance_to_fw_cold_s_max"], TARGETS["stance_to_fw_s"])),
        ("new stance message to ready FW, from the cache (median)",
         f"{s['stance_to_fw_warm_s_median']:.3f} s", "", ""),
        ("node resident memory, idle / with 8 FWs cached",
         f"{s['rss_mb_idle']:.0f} / {s['rss_mb_8_fws']:.0f} MB", "< 300 MB",
         ok(s["rss_mb_8_fws"], TARGETS["rss_mb"])),
        ("SIGINT to exit (exit status)", f"{s['shutdown_s']:.2f} s ({s['exit_code']})", "< 2 s",
         ok(s["shutdown_s"], TARGETS["shutdown_s"])),
    ]
    lines = [f"Measured {datetime.date.today().isoformat()} on {machine}, load average "
             f"{s['load_average']:.1f} at the start (a machine shared with other jobs) "
             "(`.venv/bin/python benchmarks/bench_node.py`; the client is in the benchmark "
             "process, so a round trip includes both ends' Python and DDS on loopback).", "",
             "| measure | result | target | met |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--calls", type=int, default=60)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--no-docs", action="store_true")
    args = ap.parse_args(argv)
    res = run(args.calls)
    s = summary(res)
    m = machine_info()
    machine = (f"{m['cpu']}, {m['nproc']} cores, Python {m['python']}, "
               f"{platform.system()} {platform.release()}")
    text = table(s, machine)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summary": s, "raw": res, "machine": machine,
                                         "date": datetime.date.today().isoformat()}, indent=1))
    if not args.no_docs:
        replace_marked_block(DOC, START, END, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
