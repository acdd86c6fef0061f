"""A :class:`~fws_planner.ros.node.PlannerNode` inside the test process (its callbacks and
handlers called directly), on a ROS domain apart from the session's, its ~/status lines
recorded. Used by test_fuzz_adapters.py and test_node_integration.py."""

from __future__ import annotations

import os
import threading
from collections.abc import Sequence
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from fws_planner.ros.node import PlannerNode


class Recorded:
    """The node's ~/status lines as said (thread-safe: the builder thread says them too)."""

    def __init__(self, node: PlannerNode) -> None:
        self.lines: list[str] = []
        self._lock = threading.Lock()
        say = node.say

        def recording_say(level, line):
            with self._lock:
                self.lines.append(line)
            say(level, line)
        node.say = recording_say

    def since(self, k: int) -> list[str]:
        with self._lock:
            return list(self.lines[k:])

    def __len__(self) -> int:
        with self._lock:
            return len(self.lines)


def start_node(cache_dir: Path | None = None, args: Sequence[str] | None = None,
               **params: object) -> tuple[PlannerNode, Context]:
    """A node in a context of its own (``args``: a command line), on a domain that is never
    the session's DDS domain; ``node.rec`` records what it says."""
    ctx = Context()
    domain = int(os.environ["ROS_DOMAIN_ID"]) % 100 + 101  # never the session's DDS domain
    rclpy.init(context=ctx, domain_id=domain, args=None if args is None else list(args),
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    overrides = ([] if cache_dir is None else [Parameter("cache.directory", value=str(cache_dir))])
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    node = PlannerNode(context=ctx, parameter_overrides=overrides)
    node.rec = Recorded(node)
    if node.autostart:  # as main() does
        node.start()
    return node, ctx


def stop_node(node: PlannerNode, ctx: Context) -> None:
    """Close and destroy the node, shut its context down."""
    node.close()
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)
