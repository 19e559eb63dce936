"""The on-disk cache: a folder that works or a temporary one, entries that prove they are whole.

Three things live in the cache folder (``POLYSHADE_CACHE_DIR``, else
``$XDG_CACHE_HOME/polyshade``, else ``~/.cache/polyshade``):

- ``spirv/KEY.spv`` with its index ``spirv/KEY.deps.json``: the index names
  the key, the size and SHA-256 of the SPIR-V, and the hash of every file the
  compiler read. A binary is used only if its size, hash and SPIR-V magic
  number match the index (:func:`load_verified`);
- ``pipelines-TAG.bin``: the ``VkPipelineCache`` data followed by a trailer
  of our own (magic, length, SHA-256 of the data); the Vulkan header in front
  is checked against the device too (:func:`unwrap_pipeline_cache`);
- ``mesa/``: Mesa's own shader cache, which checks its entries itself
  (a CRC32 of each entry's data, see docs/reliability.md).

Anything damaged is dropped and made again; the first such event of a run
prints one line on stderr (:func:`notice`), later ones of the same run are
silent. Entries are written with :func:`polyshade.files.publish` (temporary
file in the same folder, then renamed), so concurrent writers never expose
half a file, and the last complete one wins. A folder that cannot be used
(the path is a file, read-only, full) is replaced for this run by a fresh
temporary folder, with one line saying so.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import struct
import sys
import tempfile
import threading
from pathlib import Path

from polyshade.errors import DeviceError
from polyshade.files import OutputError, publish

SPIRV_MAGIC = 0x07230203
_lock = threading.Lock()
_resolved: dict = {}  # configured root -> folder actually used
_said: set = set()  # which kinds of notice this run has printed
_temp_dirs: list = []


def notice(kind: str, text: str) -> None:
    """One line on stderr, the first time a ``kind`` of cache trouble happens in this run."""
    with _lock:
        if kind in _said:
            return
        _said.add(kind)
    print(f"polyshade: warning: {text}", file=sys.stderr, flush=True)


def configured_root() -> Path:
    root = os.environ.get("POLYSHADE_CACHE_DIR")
    if not root:
        root = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "polyshade")
    return Path(root)


def _usable(path: Path) -> str | None:
    """Why ``path`` cannot hold the cache, or None: it is made if missing and a few bytes are written."""
    try:
        path.mkdir(parents=True, exist_ok=True)
        (path / "spirv").mkdir(exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".probe.", dir=path / "spirv")
        try:
            os.write(fd, b"polyshade cache probe\n" * 16)
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except FileExistsError:
        return "a file is in the way"
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    return None


def cache_dir() -> Path:
    """The cache folder to use: the configured one, or for this run a temporary one if that is unusable."""
    root = configured_root()
    key = str(root)
    with _lock:
        found = _resolved.get(key)
    if found is not None:
        return found
    why = _usable(root)
    if why is None:
        found = root
    else:
        try:
            found = Path(tempfile.mkdtemp(prefix="polyshade-cache-"))
            (found / "spirv").mkdir()
        except OSError as exc:
            raise DeviceError(f"cache folder {root} is unusable ({why}) and no temporary folder can be made "
                              f"({exc.strerror}); set POLYSHADE_CACHE_DIR to a writable folder") from None
        _temp_dirs.append(found)
        notice("folder", f"cache folder {root} is unusable ({why}); using {found} for this run")
    with _lock:
        _resolved.setdefault(key, found)
        return _resolved[key]


def _remove_temp_dirs():
    for d in _temp_dirs:
        shutil.rmtree(d, ignore_errors=True)


atexit.register(_remove_temp_dirs)


def write_entry(path: Path, data: bytes) -> bool:
    """Write a cache entry atomically (replacing one there); False, after one notice, if it cannot be written."""
    try:
        publish(path, data, force=True)
        return True
    except OutputError as exc:
        notice("write", f"cache entry not saved ({exc}); polyshade works on, without caching it")
        return False


def spirv_record(spirv: bytes) -> dict:
    """What the index records of a SPIR-V binary: its size and SHA-256."""
    return {"size": len(spirv), "sha256": hashlib.sha256(spirv).hexdigest()}


def check_spirv(spirv: bytes, record: dict) -> str | None:
    """Why ``spirv`` is not the binary ``record`` describes (or not SPIR-V at all), or None if it is."""
    if not isinstance(record, dict) or "size" not in record or "sha256" not in record:
        return "its index has no size and hash"
    if len(spirv) != record["size"]:
        return f"{len(spirv)} bytes, the index says {record['size']}"
    if len(spirv) < 20 or len(spirv) % 4 or struct.unpack_from("<I", spirv)[0] != SPIRV_MAGIC:
        return "not SPIR-V (magic number)"
    if hashlib.sha256(spirv).hexdigest() != record["sha256"]:
        return "its SHA-256 differs from the index"
    return None


# -- the pipeline cache ------------------------------------------------------

TRAILER_MAGIC = b"PSPCv1\0\0"
TRAILER = struct.Struct("<8sQ32s")  # magic, length of the data, SHA-256 of the data
VK_HEADER = struct.Struct("<IIII16s")  # headerSize, headerVersion, vendorID, deviceID, pipelineCacheUUID


def wrap_pipeline_cache(data: bytes) -> bytes:
    """The data as saved: Vulkan's blob unchanged (its header first), then our trailer."""
    return data + TRAILER.pack(TRAILER_MAGIC, len(data), hashlib.sha256(data).digest())


def unwrap_pipeline_cache(blob: bytes, vendor_id: int, device_id: int, uuid: bytes) -> tuple[bytes, str | None]:
    """(data to seed a VkPipelineCache with, why the file was refused or None).

    Refused: no or a wrong trailer, a length or checksum that differs, or a
    Vulkan header (VkPipelineCacheHeaderVersionOne) that is short, of another
    version, or from another vendor, device or driver build (UUID).
    """
    if not blob:
        return b"", "an empty file"  # we never write one: the trailer alone is 48 bytes
    if len(blob) < TRAILER.size + VK_HEADER.size:
        return b"", f"{len(blob)} bytes, too short"
    magic, length, digest = TRAILER.unpack_from(blob, len(blob) - TRAILER.size)
    data = blob[: len(blob) - TRAILER.size]
    if magic != TRAILER_MAGIC:
        return b"", "no checksum trailer"
    if length != len(data):
        return b"", f"{len(data)} bytes of data, the trailer says {length}"
    if hashlib.sha256(data).digest() != digest:
        return b"", "its checksum differs"
    size, version, vendor, device, cache_uuid = VK_HEADER.unpack_from(data)
    if size < VK_HEADER.size or size > len(data) or version != 1:
        return b"", f"not a Vulkan pipeline cache header (size {size}, version {version})"
    if (vendor, device, cache_uuid) != (vendor_id, device_id, bytes(uuid)):
        return b"", "made by another device or driver"
    return data, None
