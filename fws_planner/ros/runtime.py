"""How the package's nodes run: spin until SIGINT or SIGTERM and shut down cleanly, callbacks
that never let an exception escape, and the QoS profiles the nodes and their clients share.

:func:`spin_main` is the ``main`` of the planner node and of the mock climber: it spins the
node on a multi-threaded executor, and on a signal (or an FwsError while the node is made:
exit status 2 with the reason on stderr) closes the node (``close()`` if it has one: the
planner stops its builder and releases waiting requests), shuts the executor down and
destroys the node before rclpy shuts down.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from fws_planner.exceptions import FwsError


def latched(depth: int = 1) -> QoSProfile:
    """Reliable and transient local: a late subscriber gets the last ``depth`` messages."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def reliable(depth: int = 10) -> QoSProfile:
    """Reliable and volatile, ``depth`` messages deep."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)


#: Depth of each service's request and response queues, at both ends.
SERVICE_QUEUE = 1000


def service_queue() -> QoSProfile:
    """Reliable, volatile and :data:`SERVICE_QUEUE` deep: the QoS of the node's services
    and of every client of them. DDS drops, unanswered, what a full queue cannot hold: a
    request at a server with a shallow queue, a response at a client whose executor is
    slower than a burst of answers (the default depth is 10)."""
    return reliable(SERVICE_QUEUE)


def guarded(what: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Wrap a node's callback so that no exception escapes it.

    An :class:`~fws_planner.exceptions.FwsError` becomes ``self.refuse(what, exc)``, any
    other exception ``self.bug(what, exc)``; the callback then returns None.

    Parameters
    ----------
    what : str
        What the callback handles, for the refusal or bug line (``"stance"``, ...).
    """

    def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(fn)
        def wrapper(self, *args, **kwargs):
            try:
                return fn(self, *args, **kwargs)
            except FwsError as exc:
                self.refuse(what, exc)
            except Exception as exc:
                self.bug(what, exc)
            return None

        return wrapper

    return deco


def guard_lifecycle_services(node: Node) -> None:
    """Make the lifecycle services of ``node`` (an rclpy LifecycleNode) answer, never raise.

    rclpy's ``~/change_state`` handler lets the RCLError of a transition that the current
    state does not offer (``activate`` while unconfigured) escape into the executor, which
    would end the node's spin; wrapped, such a request is answered ``success: false`` and
    the refusal goes to ``node.refuse`` (the log and ``~/status``).
    """
    for attr in ("_service_change_state", "_service_get_state",
                 "_service_get_available_states", "_service_get_available_transitions",
                 "_service_get_transition_graph"):
        srv = getattr(node, attr, None)
        if srv is None:
            continue
        srv.callback = _answering(node, srv.callback, srv.srv_name)


def _answering(node: Any, callback: Callable[[Any, Any], Any], name: str
               ) -> Callable[[Any, Any], Any]:
    @functools.wraps(callback)
    def wrapper(request: Any, response: Any) -> Any:
        try:
            return callback(request, response)
        except Exception as exc:
            label = getattr(getattr(request, "transition", None), "label", "") or getattr(
                getattr(request, "transition", None), "id", "")
            state = getattr(node, "lifecycle_state", "?")
            reason = f"transition {label!r} is not available in state {state!r} ({exc})"
            if hasattr(node, "refuse"):
                node.refuse(f"lifecycle request on {name}", FwsError(reason))
            if hasattr(response, "success"):
                response.success = False
            return response
    return wrapper


def leave_promptly(code: int, grace: float = 1.0, what: str = "fws_planner") -> int:
    """``code``, once the process's other non-daemon threads are done; if some are still
    busy after ``grace`` s (a service thread in the middle of a long plan: the executor's
    workers are joined at exit, which could take a minute), one line on stderr and
    ``os._exit(code)`` at once. Call it after :func:`spin_main` has shut everything down.

    Parameters
    ----------
    code : int
        The exit status.
    grace : float
        Seconds the other threads get to finish (s).
    what : str
        The process's name in the line.
    """
    me = threading.current_thread()
    deadline = time.monotonic() + grace
    for t in threading.enumerate():
        if t is not me and not t.daemon:
            t.join(max(0.0, deadline - time.monotonic()))
    busy = [t for t in threading.enumerate() if t is not me and not t.daemon and t.is_alive()]
    if not busy:
        return code
    print(f"{what}: {len(busy)} request(s) still being planned at shutdown: abandoned",
          file=sys.stderr)
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(code)


def spin_main(make_node: Callable[[], Node], argv: Sequence[str] | None = None,
              threads: int = 6, name: str = "fws") -> int:
    """init, spin ``make_node()`` on a multi-threaded executor until SIGINT/SIGTERM, clean up.

    Parameters
    ----------
    make_node : callable
        Makes the node (after ``rclpy.init``).
    argv : sequence of str, optional
        The command line (``sys.argv`` if None), ``--ros-args`` included.
    threads : int
        Threads of the executor.
    name : str
        The process's name in the line of a refused start.

    Returns
    -------
    int
        The exit status: 0, or 2 if making the node raised an FwsError.
    """
    rclpy.init(args=list(sys.argv if argv is None else argv))
    node = None
    code = 0
    executor = MultiThreadedExecutor(num_threads=threads)
    try:
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except FwsError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        code = 2
    except Exception:
        # SIGINT shuts the context down under the executor, which may then fail ("context is
        # not valid"): a shutdown, not an error. Anything else is a bug and says so.
        if rclpy.ok():
            raise
    finally:
        with contextlib.suppress(Exception):  # the context may already be gone
            if node is not None:
                if hasattr(node, "close"):
                    node.close()
                executor.shutdown(timeout_sec=0.5)
                node.destroy_node()
        with contextlib.suppress(Exception):
            rclpy.try_shutdown()
    return code
