"""Helpers for the ROS integration tests: start the planner node and the mock climber as
``python -m`` processes (each in its own session), wait for them, build messages, and
check that nothing is left behind.

The processes inherit ROS_DOMAIN_ID and FASTRTPS_DEFAULT_PROFILES_FILE from
test/conftest.py (a private domain per session, DDS on loopback). Per test domain there are
three participants: the planner, the mock and the test client.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import psutil
from geometry_msgs.msg import Transform, Vector3, WrenchStamped
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core.climber import PlanarClimber
from fws_planner.planning.stance import Stance
from fws_planner.ros.node import ROBOT_DEFAULTS, robot_params
from fws_planner.ros.node_demo import PlannerClient, RosProcess, ros_env, start_process
from msg_adapters.contacts import contacts_from_msg

#: The robot of config/fws_planner.yaml (checked equal to the built-in defaults).
ROBOT = robot_params(ROBOT_DEFAULTS)
#: The mock's start stance and body position (config/fws_planner.yaml).
START_STANCE = Stance("limb1", "limb2", 0.0, 0.0)
START_BODY = (0.20, 0.15)


def ros_arguments(params: dict[str, object]) -> list[str]:
    """``--ros-args -p name:=value ...``."""
    out = ["--ros-args"]
    for k, v in params.items():
        out += ["-p", f"{k}:={v}"]
    return out


@dataclass
class Pair:
    """A running planner + mock climber and the test's client."""

    planner: RosProcess
    mock: RosProcess
    client: PlannerClient
    logs: Path
    pids: set[int] = field(default_factory=set)

    def logs_text(self) -> str:
        return (f"--- planner log ---\n{self.planner.log()[-4000:]}\n"
                f"--- mock log ---\n{self.mock.log()[-2000:]}")


def start_pair(logs: Path, planner_params: dict[str, object] | None = None,
               mock_params: dict[str, object] | None = None, timeout: float = 90.0) -> Pair:
    """Start both processes and a client; wait until the planner serves a FW and the mock's
    joint states arrive. Raises RuntimeError (with the logs) otherwise."""
    env = ros_env()
    params = {"cache.directory": str(logs / "cache"), **(planner_params or {})}
    planner = start_process("fws_planner.node", ros_arguments(params), env,
                            logs / "planner.log", "planner")
    mock = start_process("fws_planner.mock_climber", ros_arguments(mock_params or {})
                         if mock_params else [], env, logs / "mock.log", "mock")
    client = PlannerClient(name="fws_test_client")
    pair = Pair(planner, mock, client, logs, {planner.pid, mock.pid})
    ok = (client.wait_for_services(timeout)
          and client.wait_for(lambda: client.snapshot("force_workspace"), timeout)
          and client.wait_for(lambda: client.snapshot("joint_states"), timeout))
    if not ok:
        stop_pair(pair)
        raise RuntimeError(f"planner + mock did not come up\n{pair.logs_text()}")
    return pair


def stop_pair(pair: Pair) -> dict[str, int | None]:
    """Stop everything (idempotent); exit codes by name."""
    pair.client.close()
    return {"planner": pair.planner.stop(5.0), "mock": pair.mock.stop(5.0)}


def leftover_processes(pids: set[int]) -> list[psutil.Process]:
    """Processes still alive among ``pids`` or in their sessions (nothing should be)."""
    left = []
    for proc in psutil.process_iter(["pid", "status"]):
        try:
            if proc.info["status"] == psutil.STATUS_ZOMBIE:
                continue
            if proc.pid in pids or os.getsid(proc.pid) in pids:
                left.append(proc)
        except (psutil.NoSuchProcess, ProcessLookupError, PermissionError):
            continue
    return left


def timed_stop(proc: RosProcess, sig: int) -> tuple[int | None, float]:
    """Send ``sig``; exit status and the seconds it took."""
    t0 = time.monotonic()
    proc.send(sig)
    try:
        code = proc.popen.wait(10.0)
    except Exception:
        code = None
    return code, time.monotonic() - t0


# ----------------------------------------------------------------- reading what came back
def stance_of(msg: MultiDOFJointState) -> Stance:
    """The stance a two-contact stance message describes (left contact first by x)."""
    c = sorted(contacts_from_msg(msg), key=lambda c: c.point[0])
    return Stance(c[0].limb, c[-1].limb, c[0].point[1], c[-1].point[1])


def model_of(stance: Stance, pose: int = 1) -> PlanarClimber:
    return PlanarClimber(stance.params_for(ROBOT), pose=pose)


def wrapped(d: np.ndarray) -> np.ndarray:
    return (np.asarray(d, dtype=float) + np.pi) % (2 * np.pi) - np.pi


# ----------------------------------------------------------------- bad messages
def stance_msg(points: list[tuple[str, tuple[float, float, float]]], frame: str = "world",
               n_transforms: int | None = None) -> MultiDOFJointState:
    """A stance message, possibly malformed (``n_transforms`` != number of names)."""
    msg = MultiDOFJointState()
    msg.header.frame_id = frame
    msg.joint_names = [n for n, _ in points]
    pts = [p for _, p in points][: n_transforms if n_transforms is not None else None]
    for p in pts:
        tr = Transform()
        tr.translation = Vector3(x=float(p[0]), y=float(p[1]), z=float(p[2]))
        msg.transforms.append(tr)
    return msg


def load_msg(fx: float, fy: float, mz: float = 0.0, frame: str = "world") -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force = Vector3(x=float(fx), y=float(fy), z=0.0)
    msg.wrench.torque = Vector3(x=0.0, y=0.0, z=float(mz))
    return msg


def joint_msg(names: list[str], positions: list[float]) -> JointState:
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    return msg


NAN, INF = math.nan, math.inf
