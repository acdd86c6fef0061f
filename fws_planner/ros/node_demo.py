"""Run the planner node with the mock climber for one plan (``make demo`` calls :func:`demo`).

Both run as separate processes (``python -m fws_planner.node`` and ``python -m
fws_planner.mock_climber``), each in its own process group, on a random private
ROS_DOMAIN_ID with DDS kept on loopback (config/fastdds_loopback.xml;
:mod:`fws_planner.ros.processes`). A client node in this process
(:class:`~fws_planner.ros.client.PlannerClient`) calls ``~/plan`` once, prints a summary
of the answer, watches the mock reach the goal, and shuts both down.

Example (not run as a doctest: it starts processes)::

    from fws_planner.ros.node_demo import demo
    print("\\n".join(demo("out")))
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path

from nav_msgs.srv import GetPlan

from fws_planner.ros.client import PlannerClient, joint_error
from fws_planner.ros.processes import private_domain, ros_arguments, ros_env, start_process
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

#: The demo's goal: a body position in world (m), reachable from the mock's start.
DEMO_GOAL = (0.15, 0.20)
#: The namespace the demo moves its pair into (``-r __ns:=``), as a robot's launch would.
DEMO_NAMESPACE = "/robot1"


# ----------------------------------------------------------------- the demo
def summarise_plan(resp: GetPlan.Response) -> list[str]:
    """Human lines about a GetPlan answer."""
    cp = chart_path_from_msg(resp.plan)
    if not cp.points:
        return ["plan: empty answer (refused; the reason is on ~/status)"]
    first, last = cp.points[0], cp.points[-1]
    lines = [f"plan: {len(cp)} poses in {' -> '.join(cp.charts)}, {len(cp.transfers())} "
             f"transfers, {cp.duration:.2f} s of motion",
             f"  first pose q = ({first.q[0]:+.4f}, {first.q[1]:+.4f}) rad at t = {first.t:.2f} s",
             f"  last pose  q = ({last.q[0]:+.4f}, {last.q[1]:+.4f}) rad at t = {last.t:.2f} s"]
    return lines


def demo(out_dir: str | Path, goal: tuple[float, float] = DEMO_GOAL,
         timeout: float = 60.0, namespace: str = DEMO_NAMESPACE) -> list[str]:
    """Start node + mock in ``namespace`` on a private domain, call ``~/plan`` once, shut
    both down.

    The mock starts once the client hears ~/status, so that the node's lines about the
    mock's stance are among those shown.

    Parameters
    ----------
    out_dir : path
        Where the logs of both processes (and the node's FW cache) go.
    goal : (float, float)
        The body goal in world (m).
    timeout : float
        Longest wait for each step (s).
    namespace : str
        The pair's namespace ('' for the root).

    Returns
    -------
    list of str
        The lines to print.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    domain = private_domain()
    env = ros_env(domain)
    lines = [f"ROS demo: planner node + mock climber in namespace {namespace or '/'} on "
             f"ROS_DOMAIN_ID={domain}, DDS on loopback"]
    remap = ["--ros-args", "-r", f"__ns:={namespace}"] if namespace else []
    t0 = time.monotonic()
    procs = [start_process("fws_planner.node",
                           [*ros_arguments({"cache.directory": out / "fws_cache"}), *remap],
                           env, out / "node.log", "planner")]
    try:
        with PlannerClient(domain, name="fws_demo_client", namespace=namespace) as client:
            if not client.wait_for_services(timeout):
                raise RuntimeError("the planner's services did not appear")
            # the robot comes once ~/status is heard, so that its first lines are shown
            client.wait_for(client.hears_status, timeout)
            procs.append(start_process("fws_planner.mock_climber", remap, env,
                                       out / "mock.log", "mock"))
            client.wait_for(lambda: client.snapshot("joint_states")
                            and client.snapshot("force_workspace"), timeout)
            lines.append(f"  services up after {time.monotonic() - t0:.1f} s")
            t1 = time.monotonic()
            k = len(client.snapshot("status"))
            resp = client.plan(PlanRequest(None, Endpoint("world", *goal)), timeout)
            answered = time.monotonic() - t1
            lines.append(f"{client.planner}/plan from the current joint_states to body "
                         f"({goal[0]:g}, {goal[1]:g}) m in world answered in {answered:.3f} s")
            lines += summarise_plan(resp)
            cp = chart_path_from_msg(resp.plan)
            client.status_after(k, "plan", 2.0)  # the node's line about it may come after
            for s in client.snapshot("status")[-3:]:
                lines.append(f"  status: {s}")
            if cp.points:
                t2 = time.monotonic()
                reached = client.wait_for(lambda: joint_error(client) < 1e-3,
                                          cp.duration + 10.0, 0.05)
                lines.append(f"mock climber {'reached' if reached else 'did NOT reach'} the goal "
                             f"({time.monotonic() - t2:.1f} s, joint error "
                             f"{joint_error(client):.2e} rad)")
    finally:
        codes = [p.stop(5.0) for p in procs] + [None]
        lines.append(f"shut down: planner exit {codes[0]}, mock exit {codes[1]}; logs in {out}")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Run the demo (output directory: the first argument, else ``out``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    lines = demo(args[0] if args else "out")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
