"""ROS node benchmarks (issue 4): service round trip, stance-to-FW latency, memory, shutdown.

Run from the repository root:

    .venv/bin/python benchmarks/bench_node.py [--calls 60] [--json FILE] [--no-docs]

It starts ``python -m fws_planner.node`` alone (a fresh disk cache, a random private
ROS_DOMAIN_ID, DDS on loopback); a client node in this process plays the robot (publishes
``stance`` and ``joint_states``) and measures:

* round trip of ``~/plan`` on a cached FW (Table 1, depth 6, the default margin weight):
  call to answer in the client, median and p95 over ``--calls`` calls (target < 50 ms);
* time from publishing a new stance (a new h, so a new FW) to the node's ``FW ready``
  status line (Table 1, default depth 6; target < 1.5 s), cold (built) and warm (cache);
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
import random
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import psutil  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState, MultiDOFJointState  # noqa: E402

from fws_planner.bench.suite import machine_info, replace_marked_block  # noqa: E402
from fws_planner.core.climber import PlanarClimber  # noqa: E402
from fws_planner.core.tree import build_force_workspace  # noqa: E402
from fws_planner.planning.planner import resolve_body  # noqa: E402
from fws_planner.planning.stance import Stance, reading_of  # noqa: E402
from fws_planner.ros.node import ROBOT_DEFAULTS, robot_params  # noqa: E402
from fws_planner.ros.node_demo import PlannerClient, ros_env, start_process  # noqa: E402
from msg_adapters.contacts import contacts_to_msg  # noqa: E402
from msg_adapters.joints import joint_state_to_msg  # noqa: E402
from msg_adapters.paths import Endpoint, PlanRequest  # noqa: E402

START, END = "<!-- bench:ros:start -->", "<!-- bench:ros:end -->"
DOC = ROOT / "docs" / "ros.md"
ROBOT = robot_params(ROBOT_DEFAULTS)
TARGETS = {"round_trip_ms": 50.0, "stance_to_fw_s": 1.5, "rss_mb": 300.0, "shutdown_s": 2.0}


def stance_at(h: float) -> Stance:
    return Stance("limb1", "limb2", 0.0, h)


def publish_stance(pub, stance: Stance) -> None:
    pub.publish(contacts_to_msg(list(stance.contacts(ROBOT.L))))


def wait_ready(client: PlannerClient, start: int, chart: str, timeout: float = 60.0):
    line = client.status_after(start, f"FW ready for {chart}", timeout)
    return line


def run(calls: int) -> dict:
    domain = random.SystemRandom().randint(101, 200)
    env = ros_env(domain)
    os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    tmp = Path(tempfile.mkdtemp(prefix="bench_node_"))
    node = start_process("fws_planner.node",
                         ["--ros-args", "-p", f"cache.directory:={tmp / 'cache'}",
                          "-p", "cache.capacity:=16"], env, tmp / "node.log", "planner")
    out: dict = {"calls": calls, "load_average": os.getloadavg()[0]}
    try:
        with PlannerClient(domain, name="fws_bench_client") as client:
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            pub_stance = client.node.create_publisher(MultiDOFJointState, "/stance", latched)
            pub_joints = client.node.create_publisher(JointState, "/joint_states", 10)
            if not client.wait_for_services(60):
                raise RuntimeError(f"node did not come up:\n{node.log()}")
            proc = psutil.Process(node.pid)
            out["rss_mb_idle"] = proc.memory_info().rss / 2**20
            time.sleep(1.0)  # discovery of the client's publishers

            # 1. stance -> ready FW, cold (each h new) and warm (h seen before)
            cold, warm = [], []
            heights = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07]
            for h in heights:
                st = stance_at(h)
                k = len(client.snapshot("status"))
                t0 = time.perf_counter()
                publish_stance(pub_stance, st)
                if not wait_ready(client, k, st.chart):
                    raise RuntimeError(f"no FW for h={h}:\n{node.log()[-2000:]}")
                cold.append(time.perf_counter() - t0)
                time.sleep(0.2)
            for h in heights[:4]:
                st = stance_at(h)
                k = len(client.snapshot("status"))
                t0 = time.perf_counter()
                publish_stance(pub_stance, st)
                wait_ready(client, k, st.chart)
                warm.append(time.perf_counter() - t0)
            time.sleep(0.5)
            out["stance_to_fw_cold_s"] = cold
            out["stance_to_fw_warm_s"] = warm
            out["rss_mb_8_fws"] = proc.memory_info().rss / 2**20

            # 2. round trip of ~/plan on the cached FW of h = 0 (the last stance published)
            st = stance_at(heights[3])
            model = PlanarClimber(st.params_for(ROBOT))
            fw = build_force_workspace(model, depth=6)
            q = resolve_body(fw, (0.20, 0.15))
            pub_joints.publish(joint_state_to_msg(reading_of(st, model, q)))
            time.sleep(0.3)
            requests = [PlanRequest(Endpoint("world", 0.20, 0.15), Endpoint("world", 0.15, 0.20)),
                        PlanRequest(Endpoint("world", 0.15, 0.20), Endpoint("world", 0.20, 0.15)),
                        PlanRequest(None, Endpoint("world", 0.22, 0.16))]
            rt, sizes = [], []
            for i in range(calls + 5):
                t0 = time.perf_counter()
                resp = client.plan(requests[i % len(requests)], timeout=30)
                dt = time.perf_counter() - t0
                if i >= 5:  # warm-up calls excluded
                    rt.append(dt)
                    sizes.append(len(resp.plan.poses))
            out["round_trip_ms"] = [1e3 * v for v in rt]
            out["round_trip_poses"] = sizes
            out["rss_mb_after_plans"] = proc.memory_info().rss / 2**20

        # 3. shutdown
        t0 = time.perf_counter()
        node.send(signal.SIGINT)
        code = node.popen.wait(15)
        out["shutdown_s"] = time.perf_counter() - t0
        out["exit_code"] = code
    finally:
        node.stop(5.0)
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
        ("new stance message to ready FW, Table 1 depth 6, built (median / max)",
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
