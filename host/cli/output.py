"""Where the commands write: output paths checked before anything is written.

An existing file is never overwritten without ``--force``, and an output
path that is one of the command's inputs is refused (exit status 2). These
checks are a fast first answer, before the work; the binding ones are made
again by polyshade.files.publish when the file takes its name, so a file
that appears while a command works is not overwritten either.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from polyshade.errors import InputError
from polyshade.files import check_target


def check_output(path: str, flag: str, force: bool, inputs: list[Path] = ()) -> Path:
    """The output path, unless writing it would lose something the user has (exit 2)."""
    out = Path(path)
    if any(out.resolve() == Path(i).resolve() for i in inputs):
        raise InputError(f"{flag} {path}: that is an input file; refusing to overwrite it")
    check_target(out, f"{flag} {path}", force)
    return out


def number_or_text(value):
    """A command-line value as a float where it reads as one, else the text."""
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        return value


def add_define_option(parser):
    parser.add_argument("--define", action="append", default=[], metavar="NAME=VALUE",
                        help="compile every shader with -DNAME=VALUE, after the plan's defines (repeatable; "
                             "e.g. POLYSHADE_DISABLE_GUARD_<NAME>=1 switches a guard off to show what it prevents)")


def shader_defines(values: list) -> dict:
    """``--define NAME=VALUE`` options as a dict (exit 2 on a malformed one)."""
    out = {}
    for item in values or ():
        name, eq, value = item.partition("=")
        if not name.isidentifier() or not eq or not value:
            raise InputError(f"--define {item}: expected NAME=VALUE, NAME a C identifier")
        out[name] = value
    return out


AUTO_WORDS = "a LocalCluster of one worker per core where there is more than one task and more than one core"


def add_dask_options(parser, what: str, workers_note: str = "", threads: bool = True, auto: str = AUTO_WORDS):
    """``--workers``, ``--scheduler`` and (with ``threads``) ``--threads``: where ``what`` runs on Dask;
    ``auto``: what --workers auto does, in words."""
    from polyshade.batch.cluster import workers_option

    parser.add_argument("--workers", type=workers_option, metavar="auto|0|N",
                        help=f"{what} on a Dask LocalCluster of N worker processes; 0: in this process; auto (the "
                             f"default, or POLYSHADE_WORKERS): {auto}, else in this process{workers_note}")
    parser.add_argument("--scheduler", help=f"{what} on a running Dask scheduler (or POLYSHADE_SCHEDULER)")
    if threads:
        parser.add_argument("--threads", type=int, help="lavapipe threads per Dask worker (default: the cores shared out)")


def on_dask(args, tasks: int, frames: int | None = None) -> bool:
    """Whether the command's work (``tasks`` Dask tasks, ``frames`` frames for a render batch) runs on
    Dask: --workers (default auto, polyshade.batch.cluster.workers_for), --scheduler or POLYSHADE_SCHEDULER.
    The decision is kept in ``args.dask_workers`` for :func:`cluster`."""
    from polyshade.batch.cluster import requested_workers, workers_for

    args.dask_workers = workers_for(requested_workers(args.workers, args.scheduler), tasks, frames,
                                    getattr(args, "threads", None))
    return args.dask_workers != 0


def where(args) -> str:
    """Where :func:`on_dask` sent the work, in words."""
    w = getattr(args, "dask_workers", 0)
    if w == 0:
        return "in this process"
    if w == "scheduler":
        return f"on Dask (scheduler {args.scheduler or os.environ.get('POLYSHADE_SCHEDULER')})"
    return f"on Dask (LocalCluster of {w} workers)"


def check_threads(args) -> None:
    """``--threads`` below 1 refused (exit 2), before the work starts."""
    if args.threads is not None and args.threads < 1:
        raise InputError(f"--threads {args.threads}: must be >= 1")


def cluster(args):
    """The Dask client of the command's options (polyshade.batch.cluster.connect), as :func:`on_dask`
    decided; its address, start-up time and dashboard announced on stderr unless ``--quiet``."""
    from polyshade.batch.cluster import connect

    announce = (lambda line: None) if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    w = getattr(args, "dask_workers", None)
    return connect(w if isinstance(w, int) and w > 0 else None, args.scheduler, getattr(args, "threads", None),
                   announce=announce)
