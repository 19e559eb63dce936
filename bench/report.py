"""The benchmark scripts' helpers: polyshade.science.report, the repository root, and timing
another checkout beside this one."""

import json
import os
import subprocess
import sys
from pathlib import Path

from polyshade.science.report import machine, markdown_table, write_section  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent


def checkout_label(d: Path) -> str:
    """A checkout's short commit, or its folder's name where it is not a git checkout."""
    rev = subprocess.run(["git", "-C", str(d), "log", "-1", "--format=%h"], capture_output=True, text=True,
                         check=False)
    return rev.stdout.strip() if rev.returncode == 0 and rev.stdout.strip() else Path(d).name


def run_in_checkout(script: str, argv: list, root: Path | None, tmp: str) -> dict:
    """``script --worker argv`` in a process of its own that imports polyshade from checkout ``root``
    (None: this one), with a cache folder of its own in ``tmp`` and validation off; the JSON of the
    last line it prints. A process a checkout, so each compiles its own shaders."""
    env = dict(os.environ)
    env.pop("POLYSHADE_VALIDATION", None)
    tag = abs(hash(str(root or ROOT)))
    if root is not None:
        link = Path(tmp) / f"pp-{tag}"
        link.mkdir(exist_ok=True)
        if not (link / "polyshade").exists():
            (link / "polyshade").symlink_to(Path(root) / "host")
        env["PYTHONPATH"] = str(link)
    env["POLYSHADE_CACHE_DIR"] = os.path.join(tmp, f"cache-{tag}")
    res = subprocess.run([sys.executable, str(script), "--worker", *map(str, argv)], env=env,
                         capture_output=True, text=True, cwd=tmp, check=False)
    if res.returncode != 0:
        raise SystemExit(f"worker failed ({root or ROOT}):\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])
