"""Start and stop the package's ROS processes from Python, with DDS kept on loopback.

Every process is a ``python -m`` child in a session (process group) of its own, so that a
stop reaches whatever it started; :meth:`RosProcess.stop` sends a signal, waits, and kills
the group if it must. :func:`ros_env` is the environment of such a child: the project's
Fast DDS profile (config/fastdds_loopback.xml, every socket on 127.0.0.1), discovery on
the local host, and a ROS_DOMAIN_ID if one is given (:func:`private_domain` picks one).
Used by the demo (:mod:`fws_planner.ros.node_demo`), the harness of the tests and
benchmarks (:mod:`fws_planner.ros.harness`).
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Mapping, MutableMapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import psutil

from fws_planner.core.params import config_dir


def loopback_profile() -> str:
    """The project's Fast DDS profile that keeps every socket on 127.0.0.1."""
    return str(config_dir() / "fastdds_loopback.xml")


def use_loopback_profile(env: MutableMapping[str, str]) -> None:
    """Point ``env`` at the loopback profile unless it names a profile already; with the
    loopback profile, drop ROS_AUTOMATIC_DISCOVERY_RANGE: rmw_fastrtps replaces the
    profile's transports when it says LOCALHOST, binding sockets to 0.0.0.0 and the other
    interfaces and adding shared memory."""
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", loopback_profile())
    if env["FASTRTPS_DEFAULT_PROFILES_FILE"] == loopback_profile():
        env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)


def private_domain() -> int:
    """A random ROS_DOMAIN_ID in 101..200 for a run of its own (tests use 1..100).

    This process's own participants (a client) use the loopback profile too, unless
    FASTRTPS_DEFAULT_PROFILES_FILE is already set (and, with that profile, without
    ROS_AUTOMATIC_DISCOVERY_RANGE, which would override it: see :func:`use_loopback_profile`).
    """
    use_loopback_profile(os.environ)
    return random.SystemRandom().randint(101, 200)


def ros_env(domain_id: int | None = None, base: Mapping[str, str] | None = None,
            ) -> dict[str, str]:
    """An environment for ROS processes: loopback profile, ``domain_id`` if given.

    Parameters
    ----------
    domain_id : int, optional
        The ROS_DOMAIN_ID (else the one of ``base``).
    base : mapping, optional
        The environment to start from (``os.environ`` if None).
    """
    env = dict(os.environ if base is None else base)
    use_loopback_profile(env)
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env.setdefault("PYTHONUNBUFFERED", "1")
    # msg_adapters sits beside fws_planner: make sure a child finds both (a source tree, or
    # an editable install made before msg_adapters existed)
    import msg_adapters

    root = str(Path(msg_adapters.__file__).resolve().parents[1])
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    if root not in paths:
        env["PYTHONPATH"] = os.pathsep.join([root, *paths])
    return env


def ros_arguments(params: Mapping[str, object]) -> list[str]:
    """``--ros-args -p name:=value ...`` ([] for no parameters)."""
    if not params:
        return []
    out = ["--ros-args"]
    for k, v in params.items():
        out += ["-p", f"{k}:={v}"]
    return out


@dataclass
class RosProcess:
    """A ``python -m`` process started in its own session (process group)."""

    name: str
    popen: subprocess.Popen
    log_path: Path | None = None

    @property
    def pid(self) -> int:
        """The process id (also its session's and process group's)."""
        return self.popen.pid

    def alive(self) -> bool:
        """Whether it has not exited yet."""
        return self.popen.poll() is None

    def send(self, sig: int) -> None:
        """Send ``sig`` to the process group (nothing if it is gone)."""
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.popen.pid, sig)

    def interrupt(self, sig: int = signal.SIGINT, timeout: float = 10.0,
                  ) -> tuple[int | None, float]:
        """Send ``sig`` and wait up to ``timeout`` s: the exit status (None if it did not
        exit) and the seconds it took."""
        t0 = time.monotonic()
        self.send(sig)
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            code = None
        return code, time.monotonic() - t0

    def stop(self, timeout: float = 5.0, sig: int = signal.SIGINT) -> int | None:
        """Send ``sig`` to the group, wait up to ``timeout`` s, then SIGKILL the group.

        Returns the exit status of the first stop (None if it had to be killed)."""
        if self.popen.poll() is not None:
            self._reap_group()
            return self.popen.returncode
        code, _seconds = self.interrupt(sig, timeout)
        if code is None:
            self.send(signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(5.0)
        self._reap_group()
        return code

    def _reap_group(self) -> None:
        # anything left in the group (there should be nothing) goes too
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.popen.pid, signal.SIGKILL)

    def log(self) -> str:
        """What it wrote so far ('' without a log file)."""
        if self.log_path is None or not self.log_path.is_file():
            return ""
        return self.log_path.read_text(errors="replace")


def start_process(module: str, args: Sequence[str] = (), env: Mapping[str, str] | None = None,
                  log_path: Path | None = None, name: str | None = None) -> RosProcess:
    """``python -m module args`` in a new session, output to ``log_path``."""
    out = open(log_path, "w") if log_path is not None else subprocess.DEVNULL
    try:
        p = subprocess.Popen([sys.executable, "-m", module, *args], env=env, stdout=out,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=True)
    finally:
        if log_path is not None:
            out.close()
    return RosProcess(name or module, p, log_path)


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
