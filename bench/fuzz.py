"""A long fuzz run of the scene format and the mesh readers; figures to docs/limits.md.

    python bench/fuzz.py --minutes 10            # scene files and mesh files, half the time each
    python bench/fuzz.py --examples 2000 --no-write

The inputs are tests/fuzz_inputs.py's (the fuzz test's, drawn at random here
instead of derandomized), each rendered through polyshade.cli.main.main in
this process. Outcomes are counted by class: an image, exit 2 by the kind
of its message, and anything else (a failure: another exit status, an
exception, a Python warning, stray stderr), whose first examples are
printed and written down.
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench"))

from hypothesis import HealthCheck, given, settings  # noqa: E402

import report  # noqa: E402  (bench/report.py: the machine line and the Markdown section)
from fuzz_inputs import mesh_files, run_case, scene_texts  # noqa: E402


class Budget(Exception):
    pass


def _shape(line: str) -> str:
    """A message with its file names and numbers taken out, so that messages of one kind count together."""
    text = line.removeprefix("polyshade: ")
    text = re.sub(r"^\S*s\.toml: ", "", text)
    text = re.sub(r"(?<![\w/])/(?:[^\s:,/]+/)*[^\s:,/]+", "PATH", text)
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", text)
    text = re.sub(r"\[[^\]]*\]", "[…]", text)
    text = re.sub(r"[-+]?\d[\d,.]*(e[-+]?\d+)?", "N", text)
    return text[:90]


def campaign(name, strategy, make, seconds, examples, counts, failures, messages):
    """Run inputs drawn from ``strategy`` until ``seconds`` or ``examples`` run out."""
    folder = Path(tempfile.mkdtemp(prefix=f"polyshade-fuzz-{name}-"))
    end = time.monotonic() + seconds
    tried = [0]

    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(strategy)
    def one(value):
        if time.monotonic() > end:
            raise Budget
        scene, mesh, extra = make(value)
        outcome, detail = run_case(folder, scene, mesh, extra)
        tried[0] += 1
        counts[(name, outcome)] += 1
        if outcome.startswith("exit 2: "):
            messages[(name, _shape(detail))] += 1
        ok = outcome == "image" or outcome.startswith("exit 2: ")
        if not ok and len(failures[(name, outcome)]) < 3:
            failures[(name, outcome)].append((detail, scene, mesh))
            keep = Path(tempfile.gettempdir()) / "polyshade-fuzz-failures"
            keep.mkdir(exist_ok=True)
            stem = keep / f"{name}-{sum(len(v) for v in failures.values())}"
            stem.with_suffix(".toml").write_text(scene)
            if mesh is not None:
                stem.with_suffix(f".{mesh[0]}").write_bytes(mesh[1])
            print(f"{name}: {outcome}: {detail} (input kept as {stem}.*)", file=sys.stderr)

    try:
        one()
    except Budget:
        pass
    return tried[0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--examples", type=int, default=1_000_000, help="at most this many inputs of each kind")
    ap.add_argument("--out", default=str(ROOT / "docs" / "limits.md"))
    ap.add_argument("--no-write", action="store_true")
    ap.add_argument("--only", choices=("scene", "mesh"), help="one kind of input, all the time")
    args = ap.parse_args()

    counts, failures, messages = collections.Counter(), collections.defaultdict(list), collections.Counter()
    t0 = time.monotonic()
    half = args.minutes * (60.0 if args.only else 30.0)
    kinds = {
        "scene": (scene_texts(), lambda text: (text, None, ())),
        "mesh": (mesh_files(), lambda m: ('[[object]]\nmesh = "m.%s"\ncull = "none"\n' % m[0], m,
                                          ("--width", "24", "--height", "24"))),
    }
    tried = {name: campaign(name, strategy, make, half, args.examples, counts, failures, messages)
             for name, (strategy, make) in kinds.items() if args.only in (None, name)}
    seconds = time.monotonic() - t0
    rows = [[kind, outcome, n, f"{100.0 * n / max(1, tried[kind]):.1f}%"]
            for (kind, outcome), n in sorted(counts.items(), key=lambda kv: (kv[0][0], -kv[1]))]
    table = report.markdown_table(["inputs", "outcome", "count", "share"], rows)
    print(table)
    common = report.markdown_table(["inputs", "message (names and numbers left out)", "count"],
                                   [[k, f"`{m}`", n] for (k, m), n in messages.most_common(20)])
    print(common)
    bad = sum(n for (_, o), n in counts.items() if not (o == "image" or o.startswith("exit 2: ")))
    print(f"{sum(tried.values())} inputs in {seconds:.0f} s, {bad} outside the accepted outcomes")
    if args.no_write:
        return 1 if bad else 0
    from polyshade import Renderer

    with Renderer() as r:
        machine = report.machine(r.device_info)
    failed = "".join(f"\n- {kind}, {outcome}: {examples[0][0]}" for (kind, outcome), examples in failures.items())
    body = f"""## Fuzz figures (`python bench/fuzz.py --minutes {args.minutes:g}`)

Machine: {machine}.

{tried.get('scene', 0):,} scene files and {tried.get('mesh', 0):,} mesh files (tests/fuzz_inputs.py, drawn at random) in
{seconds:.0f} s, each rendered through `polyshade.cli.main.main` with `--max-memory 300M`. Accepted
outcomes: an image (exit 0, finite `--raw`, stderr only `polyshade:` lines) or exit 2 with one line;
the kind of an exit 2 is the first pattern of `fuzz_inputs._KINDS` its message matches.
**{bad} input(s) outside the accepted outcomes.**{failed}

{table}

The twenty most common exit-2 messages, with file names and numbers left out:

{common}
"""
    report.write_section(Path(args.out), "fuzz", body, title="# Limits\n")
    print(f"wrote {args.out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
