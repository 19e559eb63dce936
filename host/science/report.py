"""Shared by the benchmark scripts and the measuring commands: the machine
description every report carries, Markdown tables and report sections.

Each benchmark owns one section of a Markdown file, between
``<!-- bench:NAME -->`` and ``<!-- /bench:NAME -->``; rerunning it replaces
only that section, so several benchmarks can share docs/benchmarks.md.
"""

from __future__ import annotations

import datetime
import os
import platform
import re
from pathlib import Path

import polyshade.files

def machine(device_info) -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    threads = os.environ.get("LP_NUM_THREADS", "default")
    return (f"{datetime.date.today().isoformat()}, {cpu}, {os.cpu_count()} cores, "
            f"device {device_info.name}, driver {device_info.driver}, LP_NUM_THREADS={threads}, "
            f"Python {platform.python_version()}")


def markdown_table(header: list[str], rows: list[list]) -> str:
    def fmt(v):
        return f"{v:.2f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def write_section(path: Path, name: str, body: str, title: str = "# polyshade benchmarks\n"):
    path = Path(path)
    text = path.read_text() if path.exists() else title
    start, end = f"<!-- bench:{name} -->", f"<!-- /bench:{name} -->"
    block = f"{start}\n{body.rstrip()}\n{end}"
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end), re.S)
    text = pattern.sub(lambda _m: block, text) if pattern.search(text) else text.rstrip() + "\n\n" + block + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    polyshade.files.publish(path, text, force=True)  # atomic: a reader never sees half a file
