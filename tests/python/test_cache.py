"""The simulation's cache (dcf.binpick): rebuilt when it is deleted under a process that
remembers its parts, a full disk said as such and leaving no partial file, and temporary files
of a killed process cleaned up. V-HACD is a stand-in here (a fake ``pybullet`` module), so
these run without pybullet."""

import errno
import fcntl
import os
import shutil
import sys
import time
import types

import pytest

import meshes
from dcf import binpick


def fake_vhacd(source, out, log, **kwargs):
    """Two convex hulls: the part's file twice, as V-HACD writes objects."""
    with open(source) as f:
        body = [line for line in f if line.startswith(("v ", "f "))]
    n = sum(1 for line in body if line.startswith("v "))
    with open(out, "w") as f:
        f.write("o hull0\n" + "".join(body))
        f.write("o hull1\n" + "".join(
            line if line.startswith("v ") else
            "f %s\n" % " ".join(str(int(i) + n) for i in line.split()[1:])
            for line in body))


@pytest.fixture
def vhacd(monkeypatch):
    """The fake pybullet; returns the list its vhacd calls append their output path to."""
    calls = []

    def run(source, out, log, **kwargs):
        calls.append(out)
        fake_vhacd(source, out, log)

    monkeypatch.setitem(sys.modules, "pybullet", types.SimpleNamespace(vhacd=run))
    monkeypatch.setattr(binpick, "_PARTS", {})
    return calls


@pytest.fixture
def part_file(tmp_path):
    return meshes.write_obj(tmp_path / "box.obj", *meshes.box(0.06, 0.035, 0.025))


def test_a_deleted_cache_is_rebuilt_for_a_remembered_part(vhacd, part_file, tmp_path):
    cache = str(tmp_path / "cache")
    first = binpick.prepare(part_file, cache_dir=cache)
    shutil.rmtree(cache)
    again = binpick.prepare(part_file, cache_dir=cache)
    assert os.path.exists(again.clean) and os.path.exists(again.hulls)
    assert again.hulls == first.hulls
    assert len(vhacd) == 2
    # With its files there, the part is remembered.
    assert binpick.prepare(part_file, cache_dir=cache) is again
    assert len(vhacd) == 2


def no_space(monkeypatch):
    full = types.SimpleNamespace(f_bavail=0, f_frsize=4096)
    monkeypatch.setattr(binpick.os, "statvfs", lambda path: full)


def test_a_full_disk_after_vhacd_is_the_cache_s_not_the_mesh_s(monkeypatch, part_file,
                                                                 tmp_path):
    # V-HACD writes nothing on a full disk, without a word: not "no convex hull in it".
    monkeypatch.setitem(sys.modules, "pybullet", types.SimpleNamespace(
        vhacd=lambda source, out, log, **kwargs: open(out, "w").close()))
    monkeypatch.setattr(binpick, "_PARTS", {})
    monkeypatch.setattr(binpick, "has_pybullet", lambda: True)
    no_space(monkeypatch)
    cache = str(tmp_path / "cache")
    with pytest.raises(binpick.CacheFullError, match="No space left"):
        binpick.prepare(part_file, cache_dir=cache)
    assert os.listdir(os.path.join(cache, "vhacd")) == []
    out = binpick.check_part(part_file, cache_dir=cache)
    assert out["cache_full"] == os.path.join(cache, "vhacd")
    assert out["problem"] is None


def test_a_write_cut_short_by_a_full_disk_leaves_no_file(vhacd, monkeypatch, part_file,
                                                          tmp_path):
    def write_half(path, vertices, faces, comment=None):
        with open(path, "w") as f:
            f.write("v 0 0 0\n")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(binpick.mesh, "write_obj", write_half)
    cache = str(tmp_path / "cache")
    with pytest.raises(binpick.CacheFullError) as e:
        binpick.prepare(part_file, cache_dir=cache)
    assert e.value.directory == os.path.join(cache, "parts")
    assert os.listdir(os.path.join(cache, "parts")) == []


def test_temporary_files_of_a_killed_process_are_removed(vhacd, part_file, tmp_path):
    cache = str(tmp_path / "cache")
    vhacd_dir = os.path.join(cache, "vhacd")
    # The part decomposed before, by a process that died: the next one finds the files.
    binpick.prepare(part_file, cache_dir=cache)
    binpick._PARTS.clear()
    old = time.time() - 2 * binpick.CACHE_STALE_SECONDS

    def temp(name, age):
        path = os.path.join(vhacd_dir, name)
        open(path, "w").close()
        os.utime(path, (age, age))
        return path

    stale = [temp("tmpdead1.obj", old), temp("tmpdead1.obj.log", old),
             temp("tmpdead1.obj.in.obj", old)]
    young = temp("tmpyoung.obj", time.time())
    # Another process's V-HACD, running for long, holds its lock.
    busy = temp("tmpbusy1.obj", old)
    held = os.open(busy, os.O_RDONLY)
    fcntl.flock(held, fcntl.LOCK_EX)
    try:
        binpick.prepare(part_file, cache_dir=cache)
        assert not any(os.path.exists(f) for f in stale)
        assert os.path.exists(young) and os.path.exists(busy)
    finally:
        os.close(held)
    names = os.listdir(vhacd_dir)
    assert sorted(n for n in names if n.startswith("tmp")) == ["tmpbusy1.obj", "tmpyoung.obj"]
    assert len(names) == 3  # and the decomposition
