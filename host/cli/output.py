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


def add_dask_options(parser, what: str, workers_note: str = "", threads: bool = True):
    """``--workers``, ``--scheduler`` and (with ``threads``) ``--threads``: where ``what`` runs on Dask."""
    parser.add_argument("--workers", type=int, help=f"{what} on a Dask LocalCluster of N worker processes{workers_note}")
    parser.add_argument("--scheduler", help=f"{what} on a running Dask scheduler (or POLYSHADE_SCHEDULER)")
    if threads:
        parser.add_argument("--threads", type=int, help="lavapipe threads per Dask worker (default: the cores shared out)")


def on_dask(args) -> bool:
    """Whether ``--workers``, ``--scheduler`` or POLYSHADE_SCHEDULER sends the command's work to Dask."""
    return bool(args.workers or args.scheduler or os.environ.get("POLYSHADE_SCHEDULER"))


def check_threads(args) -> None:
    """``--threads`` below 1 refused (exit 2), before the work starts."""
    if args.threads is not None and args.threads < 1:
        raise InputError(f"--threads {args.threads}: must be >= 1")


def cluster(args):
    """The Dask client of the command's options (polyshade.batch.cluster.connect); its address
    and dashboard announced on stderr unless ``--quiet``."""
    from polyshade.batch.cluster import connect

    announce = (lambda line: None) if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    return connect(args.workers, args.scheduler, getattr(args, "threads", None), announce=announce)
