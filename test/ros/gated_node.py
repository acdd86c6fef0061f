"""``python gated_node.py GATE_DIR MODE [ros args]``: the planner node whose FW builds wait at a
gate the test opens, so that a build is "still running" because the test says so, not
because the machine is slow (issue 14, item 9).

The script patches the worker's ``build_active`` (in every module of ``fws_planner.ros``
that holds it) and counts the builds the builder takes, 1, 2, ... Build ``N`` writes
``GATE_DIR/build-N`` as it starts and ``GATE_DIR/held-N`` (its stance's chart) when it
reaches its gate, then goes on only once ``GATE_DIR/open-N`` or ``GATE_DIR/open-all``
exists. Where the gate is depends on ``MODE``:

* ``before``: in ``build_active``, before any work (nothing built, nothing written);
* ``computing``: inside the tree build, at level :data:`COMPUTING_LEVEL`: the builder
  classifies that level's boxes again and again, as busy as a build is, until opened.

Every request that starts waiting for a FW (the node's ``wait_active``) writes
``GATE_DIR/waiting-K`` (K = 1, 2, ...), so a test knows its requests are at the node.

The test side is :class:`Gate` and :func:`start_gated` (a harness
:class:`~fws_planner.ros.harness.Pair` of this node alone and a client). The patches are
made only when this file runs as a script: pytest's doctest collection imports it.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from fws_planner.ros.client import PlannerClient
from fws_planner.ros.harness import Pair
from fws_planner.ros.processes import RosProcess, ros_arguments, ros_env

SCRIPT = Path(__file__).resolve()
MODES = ("before", "computing")
#: The tree level whose boxes a ``computing`` build keeps classifying until opened.
COMPUTING_LEVEL = 3
#: How often a held build looks for its open file (s); not a test's timing.
POLL = 0.005


# ----------------------------------------------------------------- the test's side
class Gate:
    """The test's end of the gate in ``directory`` (see the module docstring).

    Parameters
    ----------
    directory : pathlib.Path
        The gate directory (made if missing).
    """

    def __init__(self, directory: Path) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)

    def open(self, n: int | str = "all") -> None:
        """Let build ``n`` (or every build, ``"all"``) go on."""
        (self.dir / f"open-{n}").touch()

    def held(self, n: int, timeout: float = 60.0) -> str | None:
        """The chart of build ``n`` once it is held at the gate (None after ``timeout`` s)."""
        path = self.dir / f"held-{n}"
        return _poll(lambda: path.read_text() if path.exists() else None, timeout)

    def builds(self) -> int:
        """How many builds the builder has started."""
        return len(list(self.dir.glob("build-*")))

    def waiting(self) -> int:
        """How many requests have started waiting for a FW."""
        return len(list(self.dir.glob("waiting-*")))

    def wait_waiting(self, n: int, timeout: float = 60.0) -> bool:
        """Until ``n`` requests have started waiting for a FW; whether they did in time."""
        return bool(_poll(lambda: self.waiting() >= n, timeout))


def _poll(predicate: Any, timeout: float) -> Any:
    deadline = time.monotonic() + timeout
    while True:
        v = predicate()
        if v or time.monotonic() > deadline:
            return v
        time.sleep(0.01)


def start_gated(logs: Path, mode: str, params: dict[str, object] | None = None,
                timeout: float = 90.0, client_name: str = "fws_gated_client") -> Pair:
    """This node alone (cache under ``logs``/cache, gate ``logs``/gate, on the environment's
    domain) and a client that plays the robot, as :func:`~fws_planner.ros.harness.start_alone`
    does: waits until the services are up and the client's stance publisher reaches the
    node. The pair's ``gate`` is the :class:`Gate`. RuntimeError (with the log) otherwise."""
    if mode not in MODES:
        raise ValueError(f"mode {mode!r}: one of {MODES}")
    logs.mkdir(parents=True, exist_ok=True)
    gate = Gate(logs / "gate")
    params = {"cache.directory": str(logs / "cache"), **(params or {})}
    log_path = logs / "planner.log"
    with open(log_path, "w") as out:
        popen = subprocess.Popen(
            [sys.executable, str(SCRIPT), str(gate.dir), mode, *ros_arguments(params)],
            env=ros_env(), stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True)
    proc = RosProcess("planner", popen, log_path)
    client = PlannerClient(None, name=client_name)
    pair = Pair(proc, None, client, logs, Path(str(params["cache.directory"])), {proc.pid})
    pair.gate = gate  # type: ignore[attr-defined]
    pub = pair.stance_publisher()
    if not (client.wait_for_services(timeout) and client.wait_for(lambda: client.matched(pub),
                                                                    30)):
        pair.stop()
        raise RuntimeError(f"the gated planner did not come up\n{pair.logs_text()}")
    return pair


# ----------------------------------------------------------------- the node's side
class _Held:
    """The node's end: numbers the builds, writes the marker files, holds at the gate."""

    def __init__(self, directory: Path) -> None:
        self.dir = directory
        self._builds = itertools.count(1)
        self._waits = itertools.count(1)
        self._lock = threading.Lock()
        self.local = threading.local()

    def _write(self, name: str, text: str = "") -> None:
        tmp = self.dir / f".{name}.tmp"
        tmp.write_text(text)
        os.replace(tmp, self.dir / name)

    def start(self) -> int:
        """A build starts: its number."""
        with self._lock:
            n = next(self._builds)
        self._write(f"build-{n}")
        return n

    def opened(self, n: int) -> bool:
        return (self.dir / f"open-{n}").exists() or (self.dir / "open-all").exists()

    def hold(self, n: int, chart: str) -> None:
        """Say build ``n`` is at the gate and wait (polling) until it is opened."""
        self._write(f"held-{n}", chart)
        print(f"GATE build {n} ({chart}) held", flush=True)
        while not self.opened(n):
            time.sleep(POLL)
        print(f"GATE build {n} opened", flush=True)

    def waiting(self) -> None:
        with self._lock:
            k = next(self._waits)
        self._write(f"waiting-{k}")


def _patch(held: _Held, mode: str) -> None:
    """Gate the builds and mark the waiting requests of the node about to run."""
    import fws_planner.core.celltests as celltests
    import fws_planner.ros.node as node_mod
    import fws_planner.ros.worker as worker

    real_build = worker.build_active

    def build_active(job: Any, cache: Any) -> Any:
        n = held.start()
        held.local.build, held.local.level = (n, job.stance.chart), 0
        try:
            if mode == "before":
                held.hold(n, job.stance.chart)
            return real_build(job, cache)
        finally:
            held.local.build = None

    patched = [name for name, mod in list(sys.modules.items())
               if name.startswith("fws_planner.ros")
               and getattr(mod, "build_active", None) is real_build]
    for name in patched:
        sys.modules[name].build_active = build_active
    if not patched:
        raise SystemExit("gated_node: no module holds worker.build_active; nothing to gate")

    if mode == "computing":
        real_classify = celltests.classify

        def classify(model: Any, lo: Any, hi: Any, *args: Any, **kwargs: Any) -> Any:
            build = getattr(held.local, "build", None)
            if build is None:  # not the builder (a planner's own use): as it is
                return real_classify(model, lo, hi, *args, **kwargs)
            level, held.local.level = held.local.level, held.local.level + 1
            if level == COMPUTING_LEVEL:
                n, chart = build
                held._write(f"held-{n}", chart)
                print(f"GATE build {n} ({chart}) computing at level {level}", flush=True)
                while not held.opened(n):  # busy, as a long build is
                    real_classify(model, lo, hi, *args, **kwargs)
            return real_classify(model, lo, hi, *args, **kwargs)

        celltests.classify = classify

    real_wait = node_mod.PlannerNode.wait_active

    def wait_active(self: Any, *args: Any, **kwargs: Any) -> Any:
        held.waiting()
        return real_wait(self, *args, **kwargs)

    node_mod.PlannerNode.wait_active = wait_active


def main(argv: list[str]) -> int:
    """``argv``: the script, GATE_DIR, MODE, then the node's arguments."""
    if len(argv) < 3 or argv[2] not in MODES:
        print(f"usage: {argv[0]} GATE_DIR {'|'.join(MODES)} [--ros-args ...]", file=sys.stderr)
        return 2
    import fws_planner.ros.node as node_mod

    directory = Path(argv[1])
    directory.mkdir(parents=True, exist_ok=True)
    _patch(_Held(directory), argv[2])
    return node_mod.main([argv[0], *argv[3:]])


if __name__ == "__main__":
    sys.exit(main(sys.argv))
