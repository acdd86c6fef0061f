"""A cache of built force workspaces: in-memory LRU, optionally backed by files on disk.

Key: the model's ``key()`` (robot parameters, load, pose), the tree depth and the force
test. A gait reuses one FW per relative contact height h and pose (design note, section
6), so a whole climb needs only a handful of builds.

Disk files are numpy ``.npz`` archives of the leaf arrays (no pickles: the model is
passed in by the caller and never stored) plus a JSON header carrying a format name and
version, the full key, the build statistics and a sha256 checksum of the payload. A file
is written to a temporary file in the same directory, flushed, fsynced and moved into
place with ``os.replace``, so a reader sees the old file or the new one, never half of
one. A truncated, foreign, wrong-version or corrupted file is detected (checksum, key,
shapes), ignored and rebuilt over; it is never loaded and never makes the cache fail.
Disk errors (read-only or full disk) only cost the disk layer: the cache still answers.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber
>>> cache = FwCache(capacity=2)
>>> model = PlanarClimber(ClimberParams.from_name("table2"))
>>> fw, hit = cache.get_or_build(model, depth=4)
>>> hit, cache.get_or_build(model, depth=4) == (fw, True)
(False, True)
>>> cache.stats.hits, cache.stats.builds
(1, 1)
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import tempfile
import threading
import time
import zipfile
from collections import OrderedDict
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.core.tree import ENGINE_VERSION, ForceWorkspace, TreeStats, build_force_workspace
from fws_planner.exceptions import ParameterError

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel

log = logging.getLogger(__name__)

#: Name and version written into every disk file; other values are refused.
FORMAT_NAME = "fws_planner-force-workspace"
FORMAT_VERSION = 1
#: Age (s) past which a left-over temporary file is a dead writer's, not a live one's.
STALE_TEMP_SECONDS = 600.0
#: Default bounds of the disk layer: files kept and their total size (bytes); the least
#: recently used files are removed past either.
DEFAULT_MAX_DISK_FILES = 256
DEFAULT_MAX_DISK_BYTES = 1 << 30
#: Largest size a disk file may decompress to (bytes), checked from the archive's
#: directory before any array is read (a depth-12 FW of the climber is about 40 MB).
DEFAULT_MAX_FILE_BYTES = 256 << 20
#: Leaf arrays stored on disk, with their dtypes.
ARRAYS = {
    "level": np.int8, "index": np.int64, "label": np.int8, "d_star": np.float64,
    "upper_row": np.int16, "lower_row": np.int16, "binding": np.int16,
}


#: Default memory budget (bytes) of the data a cache keeps for its models beside the FWs
#: (the stance records of climbs through holds: about 110 MB for a 3 m climb past 40 holds).
DEFAULT_MEMO_BYTES = 128 << 20


class SizedMemo:
    """A thread-safe LRU store bounded by the memory of its values (numpy arrays counted
    by their bytes): the least recently used entries go once ``budget`` bytes are passed.

    Examples
    --------
    >>> m = SizedMemo(budget=10_000)
    >>> _ = m.put("a", np.zeros(1000)); _ = m.put("b", np.zeros(1000))   # 8 kB each
    >>> m.get("a") is None, m.get("b").shape
    (True, (1000,))
    """

    def __init__(self, budget: int = DEFAULT_MEMO_BYTES) -> None:
        self.budget = int(budget)
        self.nbytes = 0
        self._items: OrderedDict[Any, tuple[Any, int]] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: object) -> bool:
        return key in self._items

    def get(self, key: Any, default: Any = None) -> Any:
        """The value of ``key`` (now the most recently used), or ``default``."""
        with self._lock:
            item = self._items.get(key)
            if item is None:
                return default
            self._items.move_to_end(key)
            return item[0]

    def put(self, key: Any, value: Any) -> Any:
        """Store ``value`` under ``key``, evicting the least recently used past the budget;
        returns ``value``."""
        size = _nbytes(value)
        with self._lock:
            old = self._items.pop(key, None)
            if old is not None:
                self.nbytes -= old[1]
            self._items[key] = (value, size)
            self.nbytes += size
            while self.nbytes > self.budget and len(self._items) > 1:
                _, (_, gone) = self._items.popitem(last=False)
                self.nbytes -= gone
        return value


def _nbytes(value: Any) -> int:
    """Approximate memory (bytes) of a value: its numpy arrays (also as fields of a
    dataclass or items of a list / tuple), plus a small fixed cost."""
    if isinstance(value, np.ndarray):
        return value.nbytes + 112
    if isinstance(value, (list, tuple)):
        return 64 + sum(_nbytes(v) for v in value)
    fields = getattr(value, "__dataclass_fields__", None)
    if fields:
        return 64 + sum(_nbytes(getattr(value, f)) for f in fields)
    return 64


@dataclass(frozen=True)
class DiskUsage:
    """How full the disk layer is.

    Attributes
    ----------
    files: FW files in the directory.
    bytes: their total size (bytes).
    max_files, max_bytes: the bounds (least recently used files are removed past them).
    evicted: files removed by the bounds since the cache was made.
    """

    files: int
    bytes: int
    max_files: int
    max_bytes: int
    evicted: int

    @property
    def fraction(self) -> float:
        """The larger of files / max_files and bytes / max_bytes (0 = empty, 1 = full)."""
        return max(self.files / self.max_files, self.bytes / self.max_bytes)


@dataclass(frozen=True)
class CacheStats:
    """Counters of one cache (since it was made).

    Attributes
    ----------
    hits: requests answered from memory.
    misses: requests not in memory (answered from disk or by a build).
    disk_hits: misses answered from a valid disk file.
    builds: FWs built.
    build_seconds: wall time spent building (s).
    """

    hits: int = 0
    misses: int = 0
    disk_hits: int = 0
    builds: int = 0
    build_seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def cache_key(model: RobotModel, depth: int, test: str = "default") -> str:
    """The cache key of a FW: ``<model key>|depth=<depth>|test=<test>``."""
    return f"{model.key()}|depth={int(depth)}|test={test}"


def _checksum(header: dict[str, Any], arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    h.update(json.dumps(header, sort_keys=True).encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class FwCache:
    """LRU cache of :class:`~fws_planner.core.tree.ForceWorkspace` objects, thread-safe.

    One build per key at a time: concurrent requests for the same FW wait for the first.

    Parameters
    ----------
    capacity : int
        FWs kept in memory (least recently used dropped first), >= 1.
    directory : str or pathlib.Path, optional
        If given, FWs are also stored there as ``.npz`` files and read back.
    max_disk_files, max_disk_bytes : int
        Bounds of the disk layer: past either, the least recently used files (by the
        time they were last written or read) are removed.
    max_file_bytes : int
        A disk file that would decompress to more than this (bytes) is refused before
        any of it is read.
    memo_bytes : int
        Memory budget (bytes) of :attr:`memo`, the data kept for the cache's models beside
        the FWs (stance records of climbs through holds); least recently used first out.

    Raises
    ------
    ParameterError
        If ``capacity`` or a bound is not an integer >= 1, or ``directory`` cannot be
        created.

    Examples
    --------
    >>> from fws_planner import ClimberParams, FwCache, PlanarClimber
    >>> cache = FwCache(capacity=2)
    >>> fw, hit = cache.get_or_build(PlanarClimber(ClimberParams.from_name("table2")), depth=4)
    >>> hit, len(cache)
    (False, 1)
    """

    def __init__(self, capacity: int = 8, directory: str | Path | None = None,
                 max_disk_files: int = DEFAULT_MAX_DISK_FILES,
                 max_disk_bytes: int = DEFAULT_MAX_DISK_BYTES,
                 max_file_bytes: int = DEFAULT_MAX_FILE_BYTES,
                 memo_bytes: int = DEFAULT_MEMO_BYTES) -> None:
        for key, value in (("capacity", capacity), ("max_disk_files", max_disk_files),
                           ("max_disk_bytes", max_disk_bytes),
                           ("max_file_bytes", max_file_bytes), ("memo_bytes", memo_bytes)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(key, value, "must be an integer >= 1")
        self.capacity = capacity
        self.max_disk_files, self.max_disk_bytes = max_disk_files, max_disk_bytes
        self.max_file_bytes = max_file_bytes
        self.memo = SizedMemo(memo_bytes)
        self._evicted = 0
        self.directory = Path(directory) if directory is not None else None
        if self.directory is not None:
            try:
                self.directory.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ParameterError("directory", str(directory), f"cannot be created: {exc}")\
                    from None
            self._sweep_stale_temp_files()
        self._mem: OrderedDict[str, ForceWorkspace] = OrderedDict()
        self._lock = threading.Lock()
        self._building: dict[str, threading.Lock] = {}
        self._counts = {"hits": 0, "misses": 0, "disk_hits": 0, "builds": 0}
        self._build_seconds = 0.0

    # ----------------------------------------------------------------- public
    @property
    def stats(self) -> CacheStats:
        with self._lock:
            return CacheStats(build_seconds=self._build_seconds, **self._counts)

    def __len__(self) -> int:
        with self._lock:
            return len(self._mem)

    def disk_usage(self) -> DiskUsage | None:
        """How full the disk layer is (None without a directory)."""
        if self.directory is None:
            return None
        files = self._disk_files()
        return DiskUsage(len(files), sum(size for _, size, _ in files), self.max_disk_files,
                         self.max_disk_bytes, self._evicted)

    def __contains__(self, key: str) -> bool:
        with self._lock:
            return key in self._mem

    def get_or_build(self, model: RobotModel, depth: int, test: str = "default",
                     progress: bool = False) -> tuple[ForceWorkspace, bool]:
        """The FW of ``model`` at ``depth`` with ``test``, and whether it was found (True)
        or had to be built (False)."""
        key = cache_key(model, depth, test)
        with self._lock:
            fw = self._mem.get(key)
            if fw is not None:
                self._mem.move_to_end(key)
                self._counts["hits"] += 1
                return fw, True
            self._counts["misses"] += 1
            gate = self._building.setdefault(key, threading.Lock())
        with gate:  # one build per key, even when several threads ask at once
            with self._lock:
                fw = self._mem.get(key)
            if fw is not None:
                return fw, True
            fw = self._load(model, depth, test, key)
            if fw is not None:
                with self._lock:
                    self._counts["disk_hits"] += 1
                self._insert(key, fw)
                return fw, True
            t0 = time.perf_counter()
            fw = build_force_workspace(model, depth=depth, test=test, progress=progress)
            dt = time.perf_counter() - t0
            with self._lock:
                self._counts["builds"] += 1
                self._build_seconds += dt
            self._store(fw, key)
            self._insert(key, fw)
            return fw, False

    def clear(self) -> None:
        """Forget every FW held in memory (disk files stay)."""
        with self._lock:
            self._mem.clear()

    def invalidate(self, model: RobotModel | None = None, depth: int | None = None,
                   test: str | None = None) -> int:
        """Drop matching FWs from memory and disk (all of them when no argument is given).

        Returns the number of memory entries and disk files removed.
        """
        def match(header_key: str) -> bool:
            mk, d, t = header_key.split("|")
            return ((model is None or mk == model.key())
                    and (depth is None or d == f"depth={int(depth)}")
                    and (test is None or t == f"test={test}"))

        removed = 0
        with self._lock:
            for key in [k for k in self._mem if match(k)]:
                del self._mem[key]
                removed += 1
        everything = model is None and depth is None and test is None
        if self.directory is not None:
            for path in self.directory.glob("fw-*.npz"):
                header = None if everything else self._header(path)
                key = header.get("key") if isinstance(header, dict) else None
                if everything or (isinstance(key, str) and key.count("|") == 2
                                  and match(key)):
                    try:
                        path.unlink()
                        removed += 1
                    except OSError as exc:
                        log.warning("cannot remove %s: %s", path, exc)
        return removed

    def _sweep_stale_temp_files(self, older_than: float = STALE_TEMP_SECONDS) -> int:
        """Remove temporary files a writer killed mid-write left behind (older than
        ``older_than`` s, so a live writer in another process is never disturbed)."""
        removed = 0
        now = time.time()
        for tmp in self.directory.glob(".fw-*.tmp"):
            try:
                if now - tmp.stat().st_mtime > older_than:
                    tmp.unlink()
                    removed += 1
            except OSError:
                pass
        return removed

    def path_for(self, key: str) -> Path | None:
        """Disk file of ``key`` (whether or not it exists), or None without a directory."""
        if self.directory is None:
            return None
        return self.directory / f"fw-{hashlib.sha256(key.encode()).hexdigest()[:32]}.npz"

    # ----------------------------------------------------------------- internals
    def _insert(self, key: str, fw: ForceWorkspace) -> None:
        with self._lock:
            self._mem[key] = fw
            self._mem.move_to_end(key)
            while len(self._mem) > self.capacity:
                self._mem.popitem(last=False)
            self._building.pop(key, None)

    def _store(self, fw: ForceWorkspace, key: str) -> None:
        path = self.path_for(key)
        if path is None:
            return
        arrays = {name: np.asarray(getattr(fw, name), dtype=dt) for name, dt in ARRAYS.items()}
        header = {
            "format": FORMAT_NAME, "version": FORMAT_VERSION, "engine": ENGINE_VERSION,
            "key": key, "depth": fw.depth,
            "test": fw.test, "dim": int(fw.model.dim), "stats": fw.stats.to_dict(),
        }
        header["checksum"] = _checksum(header, arrays)
        blob = np.frombuffer(json.dumps(header, sort_keys=True).encode(), dtype=np.uint8)
        tmp = None
        try:
            fd, tmp = tempfile.mkstemp(prefix=".fw-", suffix=".tmp", dir=path.parent)
            with os.fdopen(fd, "wb") as f:
                np.savez(f, header=blob, **arrays)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
            tmp = None
            _fsync_dir(path.parent)
            self._evict(keep=path)
        except OSError as exc:
            log.warning("FW cache: cannot write %s (%s); continuing without it", path, exc)
        finally:
            if tmp is not None:
                try:
                    os.unlink(tmp)
                except OSError:
                    pass

    def _disk_files(self) -> list[tuple[float, int, Path]]:
        """(last use, size in bytes, path) of every FW file, oldest use first."""
        out = []
        for path in self.directory.glob("fw-*.npz"):
            try:
                st = path.stat()
            except OSError:  # removed meanwhile
                continue
            out.append((st.st_mtime, st.st_size, path))
        return sorted(out)

    def _evict(self, keep: Path) -> None:
        """Remove the least recently used files until both disk bounds hold (never ``keep``,
        the file just written)."""
        files = self._disk_files()
        count, total = len(files), sum(size for _, size, _ in files)
        for _, size, path in files:
            if count <= self.max_disk_files and total <= self.max_disk_bytes:
                break
            if path == keep:
                continue
            try:
                path.unlink()
            except OSError as exc:
                log.warning("FW cache: cannot evict %s: %s", path, exc)
                continue
            count, total = count - 1, total - size
            with self._lock:
                self._evicted += 1

    @staticmethod
    def _header(path: Path) -> dict[str, Any] | None:
        try:
            with np.load(path, allow_pickle=False) as z:
                return json.loads(bytes(z["header"]).decode())
        except Exception:
            return None

    def _load(self, model: RobotModel, depth: int, test: str, key: str) -> ForceWorkspace | None:
        path = self.path_for(key)
        if path is None or not path.is_file():
            return None
        try:
            why = _size_check(path, self.max_file_bytes)
            if why:
                log.warning("FW cache: ignoring %s: %s; rebuilding", path, why)
                return None
            with np.load(path, allow_pickle=False) as z:
                header = json.loads(bytes(z["header"]).decode())
                arrays = {name: z[name] for name in ARRAYS}
            why = _check(header, arrays, key, depth, test, model.dim)
        except Exception as exc:  # truncated zip, missing member, bad JSON, ...
            why = f"unreadable ({type(exc).__name__}: {exc})"
        if why:
            log.warning("FW cache: ignoring %s: %s; rebuilding", path, why)
            return None
        with contextlib.suppress(OSError):
            os.utime(path)  # recently used: the last to be evicted
        stats = header["stats"]
        return ForceWorkspace(
            model=model, depth=int(depth), test=test,
            stats=TreeStats(dict(stats["count"]), int(stats["d_star_evaluations"]),
                            int(stats["boxes_tested"]), float(stats["seconds"])),
            **{name: np.asarray(arrays[name], dtype=dt) for name, dt in ARRAYS.items()},
        )


def _check(header: dict[str, Any], arrays: dict[str, np.ndarray], key: str, depth: int,
           test: str, dim: int) -> str | None:
    """Why a disk file must not be used, or None if it is sound."""
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        return "not a force-workspace cache file"
    if header.get("version") != FORMAT_VERSION:
        return f"format version {header.get('version')!r}, expected {FORMAT_VERSION}"
    if header.get("engine") != ENGINE_VERSION:
        return f"built by engine version {header.get('engine')!r}, expected {ENGINE_VERSION}"
    if header.get("key") != key or header.get("depth") != depth or header.get("test") != test:
        return "written for another model, depth or test"
    body = {k: v for k, v in header.items() if k != "checksum"}
    if header.get("checksum") != _checksum(body, arrays):
        return "checksum mismatch (corrupted)"
    n = arrays["level"].shape[0]
    for name, dt in ARRAYS.items():
        a = arrays[name]
        if a.dtype != np.dtype(dt):
            return f"array {name} has dtype {a.dtype}"
        want = (n, dim) if name == "index" else (n,)
        if a.shape != want:
            return f"array {name} has shape {a.shape}, expected {want}"
    if n == 0 or int(arrays["level"].max()) > depth or int(arrays["level"].min()) < 0:
        return "leaf levels out of range"
    return None


def _size_check(path: Path, limit: int) -> str | None:
    """Why ``path`` must not be decompressed (its members would take more than ``limit``
    bytes, or it is not a zip archive), from the archive's directory alone."""
    try:
        with zipfile.ZipFile(path) as zf:
            total = sum(info.file_size for info in zf.infolist())
    except (OSError, zipfile.BadZipFile) as exc:
        return f"unreadable ({type(exc).__name__}: {exc})"
    if total > limit:
        return (f"would decompress to {total} bytes, above the limit of {limit} bytes "
                "(max_file_bytes)")
    return None


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
