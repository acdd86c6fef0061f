"""The package installs with colcon, and the installed node runs from the install space.

A copy of the package's sources (the working tree's files that git tracks or would track,
so the uncommitted edits of a work tree are built as they are) is built with the venv's
colcon (requirements-dev.txt) into an install space under a temporary directory:

* the layout ROS tools expect: the executables in ``lib/fws_planner/`` (``ros2 run``),
  package.xml, the YAML files and the Fast DDS profile in ``share/fws_planner/``, the
  package in the ament index;
* the installed ``fws_planner_node`` runs from a directory outside the source tree in the
  environment that ``install/local_setup.bash`` gives, imports fws_planner and
  msg_adapters from the install space (not from the source tree nor the venv's editable
  install), reads its parameters from the installed config (whose ``map_resolution`` the
  test changes, so that only that file explains the answer), builds the FW of a stance
  published to it, answers ``~/get_force_workspace`` with it, and exits 0 on SIGINT;
* ``colcon test`` runs the package's pytest suite (a small part, test/core/test_params.py) with
  the test dependencies package.xml declares, and ``colcon test-result`` finds it passed.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from fws_planner.ros.client import PlannerClient
from fws_planner.ros.harness import START_STANCE, Pair, serve_stance
from fws_planner.ros.processes import RosProcess, leftover_processes, ros_arguments

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(300)]

ROOT = Path(__file__).resolve().parents[2]
PKG = "fws_planner"
EXECUTABLES = ("fws", "fws_planner_node", "fws_mock_climber")
SITE = f"lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages"
#: Not sources: left out of the copy when git cannot list the sources.
IGNORED = (".venv", ".git", "build", "install", "log", "out", "__pycache__", "*.egg-info",
           ".pytest_cache", ".ruff_cache", ".hypothesis")
#: The installed config's map resolution in the test (the shipped one is 0.005 m).
RESOLUTION = 0.01
#: Seconds of each step, printed at the end.
times: dict[str, float] = {}


def colcon() -> str:
    """The venv's colcon (beside this interpreter)."""
    exe = Path(sys.executable).parent / "colcon"
    assert exe.is_file(), f"{exe} missing: colcon-common-extensions is in requirements-dev.txt"
    return str(exe)


def copy_sources(dest: Path) -> None:
    """The files of the work tree that git tracks or would track (not ignored) into
    ``dest``; without git, the tree less :data:`IGNORED`."""
    try:
        out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                              "--exclude-standard"], cwd=ROOT, capture_output=True,
                             check=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        shutil.copytree(ROOT, dest, ignore=shutil.ignore_patterns(*IGNORED))
        return
    for name in sorted({n for n in out.decode().split("\0") if n}):
        src = ROOT / name
        if src.is_file():  # a tracked file deleted in the work tree stays out
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None,
        timeout: float = 240.0) -> subprocess.CompletedProcess:
    """``cmd`` to completion, output captured; AssertionError with it on a non-zero exit."""
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, (f"{cmd} exited {p.returncode}\n{p.stdout[-4000:]}\n"
                               f"{p.stderr[-4000:]}")
    return p


def setup_env(install: Path) -> dict[str, str]:
    """This process's environment with ``install/local_setup.bash`` sourced (and no paths
    of its own to Python packages or ament prefixes), DDS on loopback with the installed
    profile."""
    base = {k: v for k, v in os.environ.items()
            if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH")}
    out = subprocess.run(["bash", "-c", '. "$1/local_setup.bash" && env -0', "bash",
                          str(install)], env=base, capture_output=True, check=True,
                         timeout=60).stdout
    env = dict(kv.split("=", 1) for kv in out.decode().split("\0") if "=" in kv)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(install / PKG / "share" / PKG / "config"
                                                / "fastdds_loopback.xml")
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)  # it would override the profile
    env["PYTHONUNBUFFERED"] = "1"
    return env


@pytest.fixture(scope="module")
def space(tmp_path_factory):
    """(the temporary directory, its source copy, build and install bases) after a
    ``colcon build``; the build's seconds in ``times``."""
    tmp = tmp_path_factory.mktemp("colcon")
    src, build, install = tmp / "src" / PKG, tmp / "build", tmp / "install"
    src.mkdir(parents=True)
    copy_sources(src)
    t0 = time.monotonic()
    run([colcon(), "--log-base", str(tmp / "log"), "build", "--base-paths", str(src),
         "--build-base", str(build), "--install-base", str(install)], cwd=tmp)
    times["build"] = time.monotonic() - t0
    return tmp, src, build, install


def test_install_layout(space):
    _tmp, _src, _build, install = space
    prefix = install / PKG
    for exe in EXECUTABLES:
        path = prefix / "lib" / PKG / exe
        assert path.is_file() and os.access(path, os.X_OK), path
    share = prefix / "share" / PKG
    assert (share / "package.xml").read_text() == (ROOT / "package.xml").read_text()
    shipped = sorted(p.name for p in (ROOT / "config").glob("*.yaml"))
    assert "fws_planner.yaml" in shipped
    assert sorted(p.name for p in (share / "config").glob("*.yaml")) == shipped
    assert (share / "config" / "fastdds_loopback.xml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PKG).is_file()
    for module in (PKG, "msg_adapters"):
        assert (prefix / SITE / module / "__init__.py").is_file(), module


def test_installed_node_finds_config_and_builds_fw(space):
    tmp, src, _build, install = space
    prefix = install / PKG
    site, share = (prefix / SITE).resolve(), (prefix / "share" / PKG).resolve()
    env = setup_env(install)
    outside = tmp / "elsewhere"
    outside.mkdir()
    # the packages and the config resolve into the install space, not a source tree
    probe = ("import fws_planner, msg_adapters; from fws_planner.core.params import config_dir;"
             " print(fws_planner.__file__); print(msg_adapters.__file__); print(config_dir())")
    lines = run([sys.executable, "-c", probe], cwd=outside, env=env).stdout.split()[-3:]
    found = [Path(s).resolve() for s in lines]
    assert found[0].is_relative_to(site / PKG), found
    assert found[1].is_relative_to(site / "msg_adapters"), found
    assert found[2] == share / "config", found
    for p in found:
        assert not p.is_relative_to(ROOT) and not p.is_relative_to(src.resolve()), p

    # only the installed config can give the node this resolution
    cfg = share / "config" / "fws_planner.yaml"
    doc = yaml.safe_load(cfg.read_text())
    assert doc[PKG]["ros__parameters"]["map_resolution"] != RESOLUTION
    doc[PKG]["ros__parameters"]["map_resolution"] = RESOLUTION
    cfg.write_text(yaml.safe_dump(doc))

    logs = tmp / "node"
    logs.mkdir()
    args = ros_arguments({"cache.directory": str(logs / "cache")})
    t0 = time.monotonic()
    with open(logs / "planner.log", "w") as out:
        popen = subprocess.Popen([str(prefix / "lib" / PKG / "fws_planner_node"), *args],
                                 cwd=outside, env=env, stdout=out, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True)
    node = RosProcess("planner", popen, logs / "planner.log")
    try:
        client = PlannerClient(None, name="fws_colcon_test_client")  # the session's domain
    except BaseException:
        node.stop()
        raise
    pair = Pair(node, None, client, logs, logs / "cache", {popen.pid})
    try:
        pub = pair.stance_publisher()
        assert client.wait_for_services(60) and client.wait_for(
            lambda: client.matched(pub), 30), pair.logs_text()
        assert serve_stance(pair, START_STANCE, 60), pair.logs_text()
        times["node up, FW ready"] = time.monotonic() - t0
        answer = client.get_map(30)
        assert len(answer.map.data) > 0, pair.logs_text()
        assert answer.map.info.resolution == pytest.approx(RESOLUTION), pair.logs_text()
        client.close()
        code, _seconds = node.interrupt(signal.SIGINT, 10.0)
        assert code == 0, pair.logs_text()
        times["run"] = time.monotonic() - t0
    finally:
        pair.stop()
    assert not leftover_processes(pair.pids)


def test_colcon_test_passes(space):
    tmp, src, build, install = space
    t0 = time.monotonic()
    run([colcon(), "--log-base", str(tmp / "log"), "test", "--base-paths", str(src),
         "--build-base", str(build), "--install-base", str(install),
         "--pytest-args", "-q", "test/core/test_params.py"], cwd=tmp)
    times["colcon test"] = time.monotonic() - t0
    result = build / PKG / "pytest.xml"
    suites = ET.parse(result).getroot()
    cases = list(suites.iter("testcase"))
    assert cases, f"{result}: no test ran"
    assert not [c for c in cases if c.find("failure") is not None or c.find("error") is not None]
    summary = run([colcon(), "test-result", "--test-result-base", str(build)], cwd=tmp).stdout
    assert "0 errors, 0 failures" in summary, summary
    print(f"colcon: {len(cases)} tests passed; seconds {times}")
