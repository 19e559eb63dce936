"""A file size limit (``ulimit -f``) below the device memory a render needs, where the driver keeps
device memory in files (lavapipe on Mesa 25: memory files), is one line and exit status 2, not the
SIGBUS that the first touch of the cut-short memory would give (polyshade.gpu.memory).

The decision is checked with a stand-in device both ways; the mapping test with real memory files
and anonymous memory; and the command itself under a 100 kB limit on this machine's driver, which
either keeps device memory in files (then the one-line refusal) or does not (then the render works).
"""

from __future__ import annotations

import ctypes
import mmap
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from polyshade.errors import LimitError
from polyshade.gpu import memory

ROOT = Path(__file__).resolve().parent.parent


def _address(m: mmap.mmap) -> int:
    return ctypes.addressof(ctypes.c_char.from_buffer(m))


def test_a_memory_file_is_a_file_and_anonymous_memory_is_not():
    fd = os.memfd_create("polyshade-test")
    try:
        os.ftruncate(fd, 8192)
        backed = mmap.mmap(fd, 8192)
        anonymous = mmap.mmap(-1, 8192, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
        shared = mmap.mmap(-1, 8192, flags=mmap.MAP_SHARED | mmap.MAP_ANONYMOUS)  # /dev/zero in the maps
        assert memory.mapping_is_file(_address(backed))
        assert memory.mapping_is_file(_address(backed) + 4096)  # any address inside the mapping
        assert not memory.mapping_is_file(_address(anonymous))
        assert not memory.mapping_is_file(_address(shared))
        for m in (backed, anonymous, shared):
            del m
    finally:
        os.close(fd)
    # an address no mapping holds
    assert not memory.mapping_is_file(0x1000, maps="7f0000000000-7f0000001000 rw-s 00000000 00:01 5 /memfd:x\n")


class _Device:
    """A stand-in for a Context whose memory-in-files probe has already run."""

    def __init__(self, in_files):
        self.memory_in_files = in_files


def test_the_check_refuses_only_past_the_limit_where_memory_is_in_files(monkeypatch):
    monkeypatch.setattr(memory.resource, "getrlimit", lambda what: (100_000, 100_000))
    with pytest.raises(LimitError) as info:
        memory.check_file_size_limit(_Device(True), 4_194_304, "visibility")
    msg = str(info.value)
    assert "visibility" in msg and "4194304" in msg and "100000" in msg and "ulimit -f" in msg and "\n" not in msg
    assert LimitError.exit_status == 2
    memory.check_file_size_limit(_Device(True), 100_000, "visibility")  # at the limit: fits
    memory.check_file_size_limit(_Device(False), 4_194_304, "visibility")  # memory not in files: no limit
    # no limit: nothing to check, and the device is not even probed (a bare object has no probe result)
    monkeypatch.setattr(memory.resource, "getrlimit", lambda what: (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
    memory.check_file_size_limit(object(), 1 << 40, "visibility")


def _limited():
    resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000))


def test_the_command_under_a_100_kB_limit(renderer, tmp_path):
    in_files = renderer.ctx.memory_in_files
    out = tmp_path / "demo.png"
    env = dict(os.environ, POLYSHADE_CACHE_DIR=str(tmp_path / "cache"))
    res = subprocess.run([sys.executable, "-m", "polyshade", "render", str(ROOT / "scenes" / "demo.toml"),
                          "-o", str(out)], env=env, capture_output=True, text=True, preexec_fn=_limited,
                         timeout=300, check=False)
    if in_files:
        assert res.returncode == 2, res.stderr[-2000:]
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and "ulimit -f" in lines[0] and "Traceback" not in res.stderr, res.stderr[-2000:]
        assert not out.exists()
    else:
        # the device memory is not a file: the limit only bounds what the command writes, and the demo's
        # image is far below it
        assert res.returncode == 0, res.stderr[-2000:]
        assert 0 < out.stat().st_size < 100_000
