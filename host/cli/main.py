"""The ``polyshade`` command line: one module of polyshade.cli per command.

    polyshade render [SCENE] [-o out.png] [--raw out.npy] [--mode M] ...
    polyshade devices | plan | compare | tradeoff | stability | bench   (see each --help)
    polyshade --version

Each command module has ``add_parser(subparsers)`` and ``run(args) -> exit
status``. Bad input is one line on stderr and exit status 2; a device,
driver or shader failure is one line and exit status 3. Existing files are
never overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from polyshade import __version__
from polyshade.errors import InputError, PolyshadeError

COMMANDS = ("render", "devices", "plan", "compare", "tradeoff", "stability", "check-model", "bench", "schema",
            "serve", "soak")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as for every other bad input
        raise InputError(message)


def _modules() -> dict:
    return {name: importlib.import_module(f"polyshade.cli.{name.replace('-', '_')}") for name in COMMANDS}


def _parser(modules: dict) -> argparse.ArgumentParser:
    p = _Parser(prog="polyshade", description="Flat, Gouraud and Phong shading on Vulkan compute.")
    p.add_argument("--version", action="version", version=f"polyshade {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    for module in modules.values():
        module.add_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        modules = _modules()
        parser = _parser(modules)
        args = parser.parse_args(argv)
        if args.command in modules:
            return modules[args.command].run(args)
        parser.print_help()
        return 2
    except PolyshadeError as exc:
        print(f"polyshade: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
