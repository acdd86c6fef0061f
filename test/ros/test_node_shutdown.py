"""Issue 14, item 6: SIGINT while a plan is being made exits at once, without a BUG line
(the plan is injected to never return: no timing involved)."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from fws_planner.ros.processes import leftover_processes, private_domain, ros_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

SCRIPT = Path(__file__).with_name("stuck_node.py")
#: Hang bound (s): a node that waits for its stuck plan never exits.
HANG = 20.0


def test_sigint_during_a_plan_that_never_ends_exits_promptly_and_cleanly(tmp_path):
    env = ros_env(private_domain())
    args = ["--ros-args", "-p", f"cache.directory:={tmp_path / 'cache'}"]
    p = subprocess.Popen([sys.executable, str(SCRIPT), *args], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, start_new_session=True)
    out = []
    try:
        # until the request is inside the planner; the node's log lines share the pipe and a
        # log line's newline may come after STUCK (seen once: the loop then never ended)
        for line in p.stdout:
            out.append(line)
            if "STUCK" in line:
                break
        assert out and "STUCK" in out[-1], "".join(out)
        p.send_signal(signal.SIGINT)
        try:
            rest, _ = p.communicate(timeout=HANG)
        except subprocess.TimeoutExpired:
            pytest.fail("the node did not exit while a plan was being made: "
                        + "".join(out))
        text = "".join(out) + rest
        assert p.returncode == 0, text
        assert "BUG" not in text, text
        assert "abandoned" in text, text
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert not leftover_processes({p.pid})
