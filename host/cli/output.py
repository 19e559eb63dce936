"""Where the commands write: output paths checked before anything is written.

An existing file is never overwritten without ``--force``, and an output
path that is one of the command's inputs is refused (exit status 2). These
checks are a fast first answer, before the work; the binding ones are made
again by polyshade.files.publish when the file takes its name, so a file
that appears while a command works is not overwritten either.
"""

from __future__ import annotations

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
