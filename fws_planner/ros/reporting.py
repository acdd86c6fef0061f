"""What the planner node says: log lines and ``~/status``, counters, ``/diagnostics``.

:class:`Reporting` is a mixin of :class:`fws_planner.ros.node.PlannerNode`. Every refusal
and every bug goes through :meth:`Reporting.refuse` and :meth:`Reporting.bug` (one line on
the log and on ``~/status``, a counter); :meth:`Reporting.diagnostics` is the node's
``/diagnostics`` status, named by the node's fully qualified name.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from typing import Any

from std_msgs.msg import Header

from fws_planner.planning.stance import WORLD
from fws_planner.ros.memory import release_free_memory
from fws_planner.ros.runtime import guarded
from fws_planner.ros.worker import disk_dict, stats_dict
from msg_adapters.diagnostics import ERROR, OK, WARN, Diagnostic, diagnostics_to_msg
from msg_adapters.status import status_to_msg


class Reporting:
    """Log lines, counters and diagnostics of the planner node (a mixin; see the module)."""

    def say(self, level: str, line: str) -> None:
        """One line to the log and to ~/status (``level``: info, warn or error)."""
        try:
            log = self.get_logger()
            # rclpy fixes a call site's severity at its first call: one call site per level
            if level == "error":
                log.error(line)
            elif level == "warn":
                log.warning(line)
            else:
                log.info(line)
            self.pub_status.publish(status_to_msg(line))
        except Exception:  # publishing after shutdown: nothing left to tell
            pass

    def refuse(self, what: str, exc: BaseException) -> None:
        """Report a refused input or request (with its reason), and count it."""
        reason = getattr(exc, "reason", None)
        tag = f" ({reason})" if reason else ""
        line = f"{what} refused{tag}: {exc}"
        self.last_failure = line
        self.count("plans_refused" if what.startswith("plan") else "inputs_refused")
        self.say("warn", line)

    def count(self, key: str, n: int = 1) -> None:
        """Add ``n`` to the counter ``key`` (under a lock: service threads count at once).
        A plan served ends the fault the diagnostics report."""
        with self._count_lock:
            self.counters[key] += n
            if key == "plans_served":
                self._fault = ""

    def counts(self) -> dict[str, int]:
        """A consistent copy of the counters."""
        with self._count_lock:
            return dict(self.counters)

    def bug(self, what: str, exc: BaseException) -> None:
        """Report an unexpected exception (with its traceback in the log), and count it."""
        self.count("bugs")
        self.last_failure = f"{what}: internal error {type(exc).__name__}: {exc}"
        self._fault = f"BUG in {self.last_failure}"
        try:
            self.get_logger().error("".join(traceback.format_exception(exc)).rstrip())
        except Exception:
            pass
        self.say("error", f"BUG in {what}: {type(exc).__name__}: {exc} (input refused, "
                          "node keeps its last good state)")

    def publish(self, pub: Any, make: Callable[[], Any]) -> None:
        """Publish ``make()`` unless the node is closing (builder thread, shutdown)."""
        if self.closing:
            return
        try:
            pub.publish(make())
        except Exception as exc:
            if not self.closing:  # SIGINT shuts the context down before close() runs
                self.bug(f"publishing on {pub.topic_name}", exc)

    @property
    def closing(self) -> bool:
        """Whether the node is shutting down (closed, or its context shut down)."""
        try:
            return self._closing or not self.context.ok()
        except Exception:
            return True

    def diagnostics(self) -> list[Diagnostic]:
        """The node's /diagnostics status: counters, cache statistics, build state.

        The level says what holds now: ERROR while a bug or a failed FW build is the latest
        news (until a FW is served or a plan answered), WARN when the node does not serve
        (not active, no stance yet, building), OK otherwise. The status name is the node's
        fully qualified name, so that namespaced planners stay apart."""
        with self._cv:
            active, stance, gen = self._active, self._stance, self._generation
            building = (self._builder is not None and self._builder.busy) or (
                stance is not None and (active is None or active.job.generation != gen))
            serving, fault = self._serving, self._fault
        counts = self.counts()
        values = {k: str(v) for k, v in counts.items()}
        cache = self._cache
        if cache is not None:
            values.update({f"fw_cache.{k}": str(v) for k, v in stats_dict(cache.stats).items()})
            values.update(disk_dict(cache))
        values["lifecycle_state"] = self.lifecycle_state
        values["last_build_seconds"] = f"{self.last_build_seconds:.4f}"
        values["stance"] = stance.chart if stance else ""
        values["generation"] = str(gen)
        values["building"] = str(building)
        values["last_failure"] = self.last_failure
        if active is not None:
            values["feasible_cells"] = str(active.feasible)
        if fault:
            level, message = ERROR, fault
        elif not serving:
            level, message = WARN, f"{self.lifecycle_state}: not serving"
        elif building:
            level, message = WARN, "building"
        elif active is None:
            level, message = WARN, "waiting for a stance"
        else:
            level, message = OK, "ready"
        name = self.get_fully_qualified_name()
        return [Diagnostic(f"{name}: force workspace", level, message, values, hardware_id=name)]

    @guarded("diagnostics")
    def publish_diagnostics(self) -> None:
        """Publish :meth:`diagnostics` on /diagnostics (the timer's callback); then, if the
        node did anything since the last tick, give its freed heap back to the system
        (:func:`~fws_planner.ros.memory.release_free_memory`)."""
        self.publish(self.pub_diagnostics,
                     lambda: diagnostics_to_msg(self.diagnostics(), self._header()))
        activity = sum(self.counts().values())
        if activity != self._released_at:
            self._released_at = activity
            release_free_memory()

    def _header(self) -> Header:
        h = Header()
        h.stamp = self.get_clock().now().to_msg()
        h.frame_id = WORLD
        return h
