"""FwCache: LRU in memory, disk files written atomically, bad files detected and rebuilt."""

from __future__ import annotations

import json
import os
import threading

import numpy as np
import pytest

from fws_planner import ClimberParams, PlanarClimber
from fws_planner.core import margin
from fws_planner.core.analytic import BallModel
from fws_planner.exceptions import ParameterError
from fws_planner.planning.cache import ARRAYS, FORMAT_VERSION, FwCache, cache_key
from fws_planner.planning.planner import plan, resolve_body


@pytest.fixture()
def model():
    return PlanarClimber(ClimberParams.from_name("table2"))


def _same_fw(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.depth == b.depth and a.test == b.test


def test_memory_hits_and_lru_eviction(model):
    cache = FwCache(capacity=2)
    fw4, hit = cache.get_or_build(model, 4)
    assert not hit
    assert cache.get_or_build(model, 4) == (fw4, True)
    cache.get_or_build(model, 3)
    cache.get_or_build(model, 4)          # 4 is now the most recent
    cache.get_or_build(model, 2)          # evicts 3
    assert cache_key(model, 4) in cache and cache_key(model, 3) not in cache
    _, hit = cache.get_or_build(model, 3)
    assert not hit
    s = cache.stats
    assert (s.hits, s.misses, s.builds, s.disk_hits) == (2, 4, 4, 0)
    assert s.build_seconds > 0 and len(cache) == 2
    cache.clear()
    assert len(cache) == 0


def test_key_separates_params_pose_depth_and_test(model):
    other = PlanarClimber(model.params.with_overrides({"h": "0.3"}))
    keys = {cache_key(model, 5), cache_key(model, 6), cache_key(model, 5, "paper"),
            cache_key(PlanarClimber(model.params, pose=2), 5), cache_key(other, 5)}
    assert len(keys) == 5
    cache = FwCache()
    a, _ = cache.get_or_build(model, 4)
    b, hit = cache.get_or_build(other, 4)
    assert not hit and a is not b


def test_disk_round_trip_gives_the_same_fw(model, tmp_path):
    first = FwCache(directory=tmp_path)
    fw, hit = first.get_or_build(model, 5)
    assert not hit
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"
    second = FwCache(directory=tmp_path)
    again, hit = second.get_or_build(model, 5)
    assert hit and again is not fw and again.model is model
    _same_fw(fw, again)
    assert second.stats.disk_hits == 1 and second.stats.builds == 0
    assert again.stats.count == fw.stats.count
    a, b = resolve_body(fw, (0.62, 0.6)), resolve_body(fw, (0.7, 0.25))
    np.testing.assert_allclose(plan(again, a, b).qs, plan(fw, a, b).qs)
    # the archive holds no pickles
    with np.load(files[0], allow_pickle=False) as z:
        assert set(z.files) == set(ARRAYS) | {"header"}


def _rebuilt(model, tmp_path):
    cache = FwCache(directory=tmp_path)
    fw, hit = cache.get_or_build(model, 5)
    assert not hit and cache.stats.builds == 1 and cache.stats.disk_hits == 0
    # and the bad file has been replaced by a sound one
    fresh = FwCache(directory=tmp_path)
    again, hit = fresh.get_or_build(model, 5)
    assert hit and fresh.stats.disk_hits == 1
    _same_fw(fw, again)
    return fw


def _write_then(model, tmp_path):
    FwCache(directory=tmp_path).get_or_build(model, 5)
    return FwCache(directory=tmp_path).path_for(cache_key(model, 5))


def test_truncated_file_is_ignored_and_rebuilt(model, tmp_path):
    path = _write_then(model, tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _rebuilt(model, tmp_path)


def test_foreign_and_garbage_files_are_ignored(model, tmp_path):
    path = _write_then(model, tmp_path)
    path.write_bytes(b"not a zip at all")
    _rebuilt(model, tmp_path)
    # a sound file of another model copied under this key's name
    other = PlanarClimber(model.params.with_overrides({"h": "0.3"}))
    c = FwCache(directory=tmp_path)
    c.get_or_build(other, 5)
    os.replace(c.path_for(cache_key(other, 5)), path)
    _rebuilt(model, tmp_path)
    # an npz without our header
    with open(path, "wb") as f:
        np.savez(f, level=np.zeros(3))
    _rebuilt(model, tmp_path)


def _rewrite(path, edit):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(bytes(arrays.pop("header")).decode())
    edit(header, arrays)
    blob = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    with open(path, "wb") as f:
        np.savez(f, header=blob, **arrays)


def test_wrong_version_and_corrupted_payload_are_ignored(model, tmp_path):
    path = _write_then(model, tmp_path)
    _rewrite(path, lambda h, a: h.update(version=FORMAT_VERSION + 1))
    _rebuilt(model, tmp_path)

    def older_engine(h, a):  # a sound file whose labels an older cell test gave
        from fws_planner.core.tree import ENGINE_VERSION
        from fws_planner.planning.cache import _checksum

        h["engine"] = ENGINE_VERSION - 1
        body = {k: v for k, v in h.items() if k != "checksum"}
        h["checksum"] = _checksum(body, a)
    _rewrite(path, older_engine)
    _rebuilt(model, tmp_path)

    def flip(h, a):
        a["label"] = a["label"].copy()
        a["label"][0] = 1 - a["label"][0] if a["label"][0] < 2 else 0
    _rewrite(path, flip)
    _rebuilt(model, tmp_path)

    def shape(h, a):  # consistent checksum, wrong shapes: still refused
        from fws_planner.planning.cache import _checksum
        a["index"] = a["index"][:, :1].copy()
        body = {k: v for k, v in h.items() if k != "checksum"}
        h["checksum"] = _checksum(body, a)
    _rewrite(path, shape)
    _rebuilt(model, tmp_path)


def test_atomic_write_leaves_no_partial_file(model, tmp_path, monkeypatch):
    def broken_replace(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", broken_replace)
    cache = FwCache(directory=tmp_path)
    fw, hit = cache.get_or_build(model, 4)      # still answers
    assert not hit and fw.n_leaves > 0
    assert list(tmp_path.iterdir()) == []      # no temp file, no half-written target
    monkeypatch.undo()
    cache.get_or_build(PlanarClimber(model.params, pose=2), 4)
    assert [p.suffix for p in tmp_path.iterdir()] == [".npz"]


def test_invalidate_removes_memory_and_disk(model, tmp_path):
    cache = FwCache(directory=tmp_path)
    cache.get_or_build(model, 4)
    cache.get_or_build(model, 5)
    assert len(list(tmp_path.glob("*.npz"))) == 2
    assert cache.invalidate(model, depth=4) == 2  # one in memory, one file
    assert cache_key(model, 4) not in cache and cache_key(model, 5) in cache
    assert len(list(tmp_path.glob("*.npz"))) == 1
    cache.invalidate()
    assert len(cache) == 0 and not list(tmp_path.glob("*.npz"))
    _, hit = cache.get_or_build(model, 5)
    assert not hit


def test_concurrent_requests_build_once(tmp_path):
    cache = FwCache(directory=tmp_path)
    model = BallModel(dim=3)
    out = []
    threads = [threading.Thread(target=lambda: out.append(cache.get_or_build(model, 4)))
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert cache.stats.builds == 1
    assert len({id(fw) for fw, _ in out}) == 1
    fw = out[0][0]
    assert margin.feasible(model, fw.centres[fw.label == 1]).all()


def test_bad_capacity_is_refused():
    with pytest.raises(ParameterError):
        FwCache(capacity=0)


def test_a_dead_writers_temporary_files_are_swept_but_a_live_ones_kept(tmp_path):
    old = tmp_path / ".fw-dead.tmp"
    old.write_bytes(b"half a file")
    an_hour_ago = os.path.getmtime(old) - 3600
    os.utime(old, (an_hour_ago, an_hour_ago))
    fresh = tmp_path / ".fw-live.tmp"
    fresh.write_bytes(b"being written")
    FwCache(directory=tmp_path)
    assert not old.exists() and fresh.exists()


# ----------------------------------------------------------------- bounded disk layer
def _age(cache, model, depth, seconds_ago):
    path = cache.path_for(cache_key(model, depth))
    t = path.stat().st_mtime - seconds_ago
    os.utime(path, (t, t))


def test_the_disk_layer_keeps_at_most_max_disk_files_least_recently_used_first(tmp_path, model):
    cache = FwCache(capacity=1, directory=tmp_path, max_disk_files=2)
    cache.get_or_build(model, 2)
    _age(cache, model, 2, 30)
    cache.get_or_build(model, 3)
    _age(cache, model, 3, 20)
    assert cache.disk_usage().files == 2
    fresh = FwCache(capacity=1, directory=tmp_path, max_disk_files=2)
    assert fresh.get_or_build(model, 2)[1]     # a disk hit: depth 2 is now the recent one
    fresh.get_or_build(model, 4)               # a third file: the oldest use (depth 3) goes
    names = {p.name for p in tmp_path.glob("fw-*.npz")}
    assert names == {fresh.path_for(cache_key(model, d)).name for d in (2, 4)}
    use = fresh.disk_usage()
    assert (use.files, use.max_files, use.evicted) == (2, 2, 1) and use.fraction == 1.0


def test_the_disk_layer_keeps_its_byte_bound_but_never_the_file_just_written(tmp_path, model):
    cache = FwCache(capacity=1, directory=tmp_path, max_disk_bytes=1)
    for depth in (2, 3, 4):
        cache.get_or_build(model, depth)
        files = list(tmp_path.glob("fw-*.npz"))
        assert [p.name for p in files] == [cache.path_for(cache_key(model, depth)).name]
    assert cache.disk_usage().evicted == 2


def test_a_file_that_would_decompress_past_the_limit_is_refused_unread(tmp_path, model):
    import zipfile

    cache = FwCache(capacity=1, directory=tmp_path, max_file_bytes=1 << 20)
    fw, _ = cache.get_or_build(model, 3)
    path = cache.path_for(cache_key(model, 3))
    # a small file whose members decompress to 64 MiB (zeros compress ~1000x)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("header.npy", b"\0" * (64 << 20))
    assert path.stat().st_size < (1 << 20)
    fresh = FwCache(capacity=1, directory=tmp_path, max_file_bytes=1 << 20)
    fw2, hit = fresh.get_or_build(model, 3)
    assert not hit and fresh.stats.builds == 1   # refused, rebuilt, and the file replaced
    _same_fw(fw, fw2)
    assert FwCache(capacity=1, directory=tmp_path).get_or_build(model, 3)[1]


@pytest.mark.parametrize("key", ["max_disk_files", "max_disk_bytes", "max_file_bytes"])
@pytest.mark.parametrize("value", [0, -1, 2.5, True, None])
def test_disk_bounds_must_be_positive_integers(tmp_path, key, value):
    with pytest.raises(ParameterError, match=key):
        FwCache(directory=tmp_path, **{key: value})


def test_the_climb_memo_stays_within_its_budget_and_the_climb_still_succeeds():
    from fws_planner import plan_climb

    params = ClimberParams.from_name("table3")
    small = FwCache(capacity=16, memo_bytes=2 << 20)
    roomy = FwCache(capacity=16)
    a = plan_climb(params, climb=0.5, depth=6, cache=small)
    b = plan_climb(params, climb=0.5, depth=6, cache=roomy)
    assert 0 < small.memo.nbytes <= 2 << 20 < roomy.memo.nbytes
    assert a.to_dict() == b.to_dict()       # a smaller memo recomputes, never changes the answer
