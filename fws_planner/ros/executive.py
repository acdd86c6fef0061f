"""A small task executive over rclpy: what ``fws ros`` does on a machine without ``ros2``.

:class:`Executive` is a :class:`~fws_planner.ros.client.PlannerClient` on the environment's
``ROS_DOMAIN_ID`` (and Fast DDS profile, ``FASTRTPS_DEFAULT_PROFILES_FILE``, if set) that
asks one planner node, by its name (``/fws_planner`` or ``/robot1/fws_planner``), for

* a plan to a body goal (``~/plan``) or a climb (``~/plan_climb``): :meth:`Executive.plan`,
  a JSON-ready document of the answer;
* its force workspace (``~/get_force_workspace``): :meth:`Executive.fetch_map`, drawn by
  :func:`save_map_png`;
* its ``~/status`` lines as they come: :meth:`Executive.stream_status`.

Body positions are in ROS ``world`` (REP-103, z up): the climber lives in world's x-z
plane, so a body goal is (x, z) m. The conversions are the message adapters'
(:mod:`msg_adapters.paths`, :mod:`msg_adapters.grid`); the planar library's (x, y) is
world's (x, z).

A planner that does not answer within the timeout raises :class:`NoAnswerError` (exit status
:data:`NO_ANSWER` of ``fws ros``); an empty answer, the node's refusal, raises
:class:`EmptyAnswerError` (:data:`EMPTY_ANSWER`) with the reason the node gave on ``~/status``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap

from fws_planner.core.bodyspace import FREE, OBSTACLE, UNRESOLVED
from fws_planner.planning.stance import WORLD
from fws_planner.ros import runtime
from fws_planner.ros.client import PlannerClient
from msg_adapters.grid import OccupancyData, occupancy_from_msg
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_from_msg,
    chart_path_from_msg,
    plan_request_to_msg,
)

#: Exit status of ``fws ros`` when the planner answered with an empty plan or map.
EMPTY_ANSWER = 3
#: Exit status of ``fws ros`` when no planner answered within the timeout.
NO_ANSWER = 4
#: Longest wait (s) for the ``~/status`` line that gives an empty answer's reason, and for
#: the ``~/body_path`` of a plan, once the answer is in.
AFTER_ANSWER = 2.0
#: Longest wait (s) for the ``~/status`` subscription to match before a call.
STATUS_MATCH = 5.0
#: The sheets of the body-space map (the left limb's elbow), by ``--sheet`` name, as the
#: node's ``left_elbow`` parameter spells them.

#: PNG layout: pixels around the raster (left, right, bottom, top) and the raster's size
#: in pixels of its longer side at most (each cell a square of whole pixels).
MARGINS = (80, 230, 60, 40)
RASTER_PX = 600
DPI = 100


class ExecutiveError(Exception):
    """A request the planner did not serve; ``status`` is the exit status of ``fws ros``."""

    status = 1


class NoAnswerError(ExecutiveError):
    """No planner answered within the timeout."""

    status = NO_ANSWER


class EmptyAnswerError(ExecutiveError):
    """The planner answered with an empty plan or map (it refused the request)."""

    status = EMPTY_ANSWER


def domain_text() -> str:
    """``ROS_DOMAIN_ID=<id>`` of the environment (``0``, rclpy's default, if unset)."""
    return f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '') or '0'}"


@dataclass(frozen=True)
class MapAnswer:
    """A force workspace the planner gave.

    Attributes
    ----------
    grid : OccupancyData
        The raster: origin (x, z) in ``world`` (m), cells of ``resolution`` m; 0 feasible,
        100 obstacle or out of reach, -1 mixed / unknown.
    sheet : str or None
        ``elbow_down`` or ``elbow_up`` (None if the planner's parameters did not say).
    source : str
        The service or topic it came from.
    """

    grid: OccupancyData
    sheet: str | None
    source: str


@dataclass
class Executive:
    """A client of one planner node, for one ``fws ros`` command.

    Parameters
    ----------
    planner : str
        The planner node's fully qualified name, e.g. ``/fws_planner`` (its services and
        topics are ``<planner>/plan``, ``<planner>/status``, ...).
    timeout : float
        Longest wait (s) for the planner to appear and answer, from the start.
    """

    planner: str
    timeout: float

    def __post_init__(self) -> None:
        self.deadline = time.monotonic() + self.timeout
        self.client = PlannerClient(None, name=f"fws_cli_{os.getpid()}", planner=self.planner)

    # ----------------------------------------------------------------- plumbing
    def remaining(self) -> float:
        """Seconds left before the deadline (0 once it passed)."""
        return max(0.0, self.deadline - time.monotonic())

    def _no_planner(self, what: str) -> NoAnswerError:
        return NoAnswerError(f"no planner answered {self.planner}/{what} within "
                             f"{self.timeout:g} s ({domain_text()}): is fws_planner_node "
                             "running and active?")

    def _ready(self, service: Any, what: str) -> int:
        """Wait for ``service`` and for the ``~/status`` stream; the index of the status
        lines that follow (NoAnswerError if the service does not appear in time)."""
        if not service.wait_for_service(timeout_sec=self.remaining()):
            raise self._no_planner(what)
        c = self.client
        c.wait_for(c.hears_status, min(STATUS_MATCH, self.remaining()))
        return len(c.snapshot("status"))

    def _call(self, service: Any, request: Any, what: str) -> Any:
        try:
            return self.client.call(service, request, max(self.remaining(), 0.1))
        except TimeoutError:
            raise NoAnswerError(f"no answer from {self.planner}/{what} within "
                                f"{self.timeout:g} s ({domain_text()})") from None

    def reason(self, start: int, what: str) -> str:
        """The ``~/status`` line after index ``start`` that says why ``what`` was refused."""
        heads = (f"{what} refused", f"BUG in {what}")
        line = self.client.wait_for(
            lambda: next((s for s in self.client.snapshot("status")[start:]
                          if s.startswith(heads)), None), AFTER_ANSWER)
        return line or f"{what} refused (no reason heard on {self.planner}/status)"

    def close(self) -> None:
        """Stop the client node (idempotent)."""
        self.client.close()

    def __enter__(self) -> Executive:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------- plans
    def plan(self, goal: tuple[float, float], start: tuple[float, float] | None = None,
             tolerance: float = 0.0, climb: bool = False) -> dict[str, Any]:
        """Ask for a plan (``climb``: a climb) to a body goal; the answer as a JSON document.

        Parameters
        ----------
        goal : (float, float)
            The body goal (x, z) in ``world`` (m).
        start : (float, float), optional
            The body start (x, z) in ``world`` (m); None: the robot's current joint state.
        tolerance : float
            If > 0, the nearest feasible goal within this body distance (m) is accepted.
        climb : bool
            ``~/plan_climb`` instead of ``~/plan``.

        Returns
        -------
        dict
            ``planner``, ``service``, ``goal`` and ``start`` (``{"frame", "x", "z"}``, m),
            ``tolerance`` (m), ``charts``, ``transfers`` (indices i where poses i, i + 1
            are the two sides of a stance transfer), ``duration`` (s), ``seconds`` (the
            round trip, s) and ``waypoints`` (``{"chart", "q", "t", "body"}``: q1, q2 in
            the chart, rad; t from the start, s; ``body`` (x, z) in ``world``, m, from
            ``~/body_path``, or None if it was not heard).

        Raises
        ------
        NoAnswerError
            No planner answered within the timeout.
        EmptyAnswerError
            The planner answered an empty plan; the message is its reason.
        """
        what = "plan_climb" if climb else "plan"
        c = self.client
        service = c.climb_client if climb else c.plan_client
        request = PlanRequest(None if start is None else Endpoint(WORLD, *start),
                              Endpoint(WORLD, *goal), float(tolerance))
        first = self._ready(service, what)
        t0 = time.monotonic()
        resp = self._call(service, plan_request_to_msg(request), what)
        seconds = time.monotonic() - t0
        cp = chart_path_from_msg(resp.plan)
        if not cp.points:
            raise EmptyAnswerError(self.reason(first, what))
        times = np.array([p.t for p in cp.points], dtype=float)
        body = c.wait_for(lambda: self._body_of(times), min(AFTER_ANSWER, self.remaining()))
        return {
            "planner": self.planner, "service": f"{self.planner}/{what}",
            "goal": _point(goal), "start": None if start is None else _point(start),
            "tolerance": float(tolerance), "charts": cp.charts, "transfers": cp.transfers(),
            "duration": cp.duration, "seconds": seconds,
            "waypoints": [{"chart": p.chart, "q": [float(v) for v in p.q], "t": p.t,
                           "body": None if body is None else body[i]}
                          for i, p in enumerate(cp.points)],
        }

    def _body_of(self, times: np.ndarray) -> list[list[float]] | None:
        """The body positions ([x, z] m, one per pose) of the latest ``~/body_path`` if it
        is the plan of ``times`` (same number of poses, same times, s), else None."""
        msg = self.client.snapshot("body_path")
        if msg is None:
            return None
        xz, t = body_path_from_msg(msg)
        if len(t) != len(times) or not np.allclose(t, times, rtol=0, atol=1e-6):
            return None
        return xz.tolist()

    # ----------------------------------------------------------------- the map
    def fetch_map(self, sheet: str | None = None) -> MapAnswer:
        """The planner's force workspace in body space and its sheet.

        Parameters
        ----------
        sheet : str, optional
            ``elbow_down`` or ``elbow_up``: that sheet, from the latched
            ``~/force_workspace/<sheet>``; None: ``~/get_force_workspace``, the sheet the
            robot's configuration is on (``current``).

        Returns
        -------
        MapAnswer
            The raster, its sheet and where it came from.

        Raises
        ------
        NoAnswerError, EmptyAnswerError
        """
        what = "get_force_workspace"
        first = self._ready(self.client.map_client, what)
        if sheet is not None:
            topic = f"{self.planner}/force_workspace/{sheet}"
            msg = self._latched_sheet(sheet)
            if msg is None:
                raise NoAnswerError(f"no map on {topic} within {AFTER_ANSWER:g} s (no FW "
                                    f"served yet?); {self.reason(first, what)}")
            return MapAnswer(occupancy_from_msg(msg), sheet, topic)
        resp = self._call(self.client.map_client, GetMap.Request(), what)
        if not resp.map.data:  # the empty answer of a refusal (no stance, inactive, ...)
            raise EmptyAnswerError(self.reason(first, what))
        return MapAnswer(occupancy_from_msg(resp.map), "current", f"{self.planner}/{what}")

    def _latched_sheet(self, sheet: str) -> OccupancyGrid | None:
        """The last non-empty grid on ``~/force_workspace/<sheet>`` (latched), or None if
        nothing is published there within :data:`AFTER_ANSWER` s."""
        got: list[OccupancyGrid] = []
        node = self.client.node
        sub = node.create_subscription(OccupancyGrid, f"{self.planner}/force_workspace/{sheet}",
                                       got.append, runtime.latched())
        try:
            ok = self.client.wait_for(lambda: any(m.data for m in got),
                                      min(AFTER_ANSWER, self.remaining()))
            return next((m for m in reversed(got) if m.data), None) if ok else None
        finally:
            node.destroy_subscription(sub)

    # ----------------------------------------------------------------- status
    def stream_status(self, write: Callable[[str], None], count: int | None = None,
                      seconds: float | None = None, period: float = 0.05,
                      heard: Callable[[], None] | None = None) -> int:
        """Pass each ``~/status`` line to ``write`` as it comes; the number of lines.

        Parameters
        ----------
        write : callable
            Called with each line.
        count : int, optional
            Stop after this many lines.
        seconds : float, optional
            Stop after this long (s), counted from when the stream is heard.
        period : float
            Polling period (s).
        heard : callable, optional
            Called once the stream is heard (a publisher of ``~/status`` matched).

        Raises
        ------
        NoAnswerError
            No planner publishes ``~/status`` within the timeout.
        """
        c = self.client
        if not c.wait_for(c.hears_status, self.remaining()):
            raise self._no_planner("status")
        if heard is not None:
            heard()
        end = math.inf if seconds is None else time.monotonic() + seconds
        seen = 0
        while (count is None or seen < count) and time.monotonic() < end:
            lines = c.snapshot("status")[seen:]
            for line in lines[: None if count is None else count - seen]:
                write(line)
                seen += 1
            time.sleep(period)
        return seen


def _point(xz: tuple[float, float]) -> dict[str, Any]:
    return {"frame": WORLD, "x": float(xz[0]), "z": float(xz[1])}


# ----------------------------------------------------------------- the PNG
def png_layout(shape: tuple[int, int]) -> tuple[int, tuple[int, int], tuple[int, int]]:
    """Where a raster of ``shape`` (rows, columns) lands in the PNG of :func:`save_map_png`.

    Returns
    -------
    (int, (int, int), (int, int))
        Pixels per cell, the raster's lower-left corner (column, row from the top of the
        image) and the image size (width, height), all in pixels.

    Examples
    --------
    >>> png_layout((100, 80))
    (6, (80, 640), (790, 700))
    """
    ny, nx = (max(1, int(v)) for v in shape)
    s = max(1, RASTER_PX // max(nx, ny))
    left, right, bottom, top = MARGINS
    width, height = left + nx * s + right, bottom + ny * s + top
    return s, (left, height - bottom), (width, height)


def save_map_png(grid: OccupancyData, png: str | Path, title: str,
                 metadata: dict[str, str] | None = None) -> Path:
    """Draw an occupancy raster with world axes in metres and write it whole to ``png``.

    Each cell is a square of whole pixels (:func:`png_layout`), x to the right and z up;
    0 feasible, 100 obstacle or out of reach, -1 mixed / unknown, in the figures' palette.
    The file appears complete or not at all (a temporary file, fsync, then a rename).

    Parameters
    ----------
    grid : OccupancyData
        The raster (origin (x, z) in ``world``, m).
    png : str or pathlib.Path
        The output file.
    title : str
        The figure's title.
    metadata : dict, optional
        PNG text chunks to add.

    Returns
    -------
    pathlib.Path
        ``png``.

    Raises
    ------
    InputError
        If the file cannot be written (no partial file is left).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from fws_planner.viz import palette
    from fws_planner.viz.figure_file import save_figure

    obstacle, free, mixed = (palette.CATEGORY_COLOURS[c] for c in (OBSTACLE, FREE, UNRESOLVED))
    colours = (mixed, free, obstacle)  # -1, 0, 1..100
    names = ("mixed / unknown (-1)", "feasible (0)", "obstacle or out of reach (100)")
    ny, nx = grid.data.shape
    s, (left, lower), (width, height) = png_layout((ny, nx))
    index = np.where(grid.data < 0, 0, np.where(grid.data == 0, 1, 2))
    r, (x0, z0) = grid.resolution, grid.origin
    fig = plt.figure(figsize=(width / DPI, height / DPI), dpi=DPI)
    try:
        ax = fig.add_axes((left / width, (height - lower) / height, nx * s / width,
                           ny * s / height))
        ax.imshow(index, cmap=ListedColormap(colours), vmin=-0.5, vmax=2.5, origin="lower",
                  interpolation="nearest", aspect="auto",
                  extent=(x0, x0 + nx * r, z0, z0 + ny * r))
        ax.set_xlabel("x in world (m)")
        ax.set_ylabel("z in world (m)")
        ax.set_title(title, fontsize=9)
        fig.legend(handles=[Patch(facecolor=c, edgecolor="k", lw=0.5, label=n)
                            for c, n in zip(colours, names)],
                   loc="center right", frameon=False, fontsize=8)
        return save_figure(fig, png, dpi=DPI, metadata=metadata)
    finally:
        plt.close(fig)

