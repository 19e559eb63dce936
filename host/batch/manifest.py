"""The manifest of a batch: one JSON line per frame written, with its settings, times and hash.

    {"output": "out/demo_phong.png", "sha256": "...", "bytes": 5123, "index": 2, "scene": "demo",
     "mode": "phong", "frame": 0, "settings": "<sha256 of the frame's scene>", "fields": {...},
     "gpu_ms": 3.1, "timings": {...}, "host_ms": {...}, "write_ms": 0.4, "worker": "host:pid"}

Paths are relative to the manifest's folder where they lie under it. The
manifest is rewritten whole (polyshade.files.publish) at most every
``EVERY_S`` seconds while a batch runs and once at its end, so it is never
half written; a frame written in the last seconds before a kill is not in
it, and ``--resume`` renders it again and finds the same bytes.

A frame is *done* when the manifest records it with the same settings and
its file exists with the recorded sha256.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

from polyshade.errors import InputError
from polyshade.files import publish

EVERY_S = 1.0


def sha256_file(path: Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


class Manifest:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.folder = self.path.parent
        self.records: dict = {}  # output path (as recorded) -> record
        self._dirty, self._last = False, 0.0

    def key(self, output: Path) -> str:
        p = Path(os.path.abspath(output))
        try:
            return str(p.relative_to(os.path.abspath(self.folder)))
        except ValueError:
            return str(p)

    def load(self) -> Manifest:
        """The records of an existing manifest (exit 2 on one that is not a polyshade manifest)."""
        try:
            text = self.path.read_text()
        except FileNotFoundError:
            return self
        except OSError as exc:
            raise InputError(f"--manifest {self.path}: cannot read: {exc.strerror}") from None
        for n, line in enumerate(text.splitlines(), 1):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
                self.records[rec["output"]] = rec
            except (ValueError, KeyError, TypeError):
                raise InputError(f"--manifest {self.path}: line {n} is not a frame record") from None
        return self

    def done(self, output: Path, settings: str) -> bool:
        """Whether ``output`` is recorded with these settings and its file still has the recorded hash."""
        rec = self.records.get(self.key(output))
        return bool(rec and rec.get("settings") == settings and sha256_file(output) == rec.get("sha256"))

    def record(self, output: Path, data: bytes | None, job, result, write_ms: float) -> dict:
        """The record of ``job``'s frame written to ``output``; ``data`` None: a frame a worker wrote
        itself, its hash and size from ``result``."""
        digest, size = (hashlib.sha256(data).hexdigest(), len(data)) if data is not None else \
            (result.sha256, result.nbytes)
        rec = {"output": self.key(output), "sha256": digest, "bytes": size,
               "index": job.index, "scene": job.fields["scene"], "mode": job.mode, "frame": job.fields["frame"],
               "settings": job.settings, "fields": job.fields, "width": result.width, "height": result.height,
               "gpu_ms": round(result.gpu_ms, 4), "timings": {k: round(v, 4) for k, v in result.timings.items()},
               "host_ms": {k: round(v, 3) for k, v in result.host_ms.items()}, "write_ms": round(write_ms, 3),
               "worker": result.worker, "written_by": "caller" if data is not None else "worker"}
        self.records[rec["output"]] = rec
        self._dirty = True
        return rec

    def save(self, now: bool = False) -> None:
        """Rewrite the manifest whole if anything changed (at most every EVERY_S seconds unless ``now``)."""
        t = time.monotonic()
        if not self._dirty or (not now and t - self._last < EVERY_S):
            return
        lines = sorted(self.records.values(), key=lambda r: (r.get("index", 0), r["output"]))
        publish(self.path, "".join(json.dumps(r, sort_keys=True) + "\n" for r in lines), force=True,
                flag="--manifest")
        self._dirty, self._last = False, t
