"""`wayframe`: the command-line entry point.

Each module in `wayframe.commands` adds its own sub-commands with `register(subparsers)` and
`parser.set_defaults(run=function)`; `run(args) -> int | None` does the work. Heavy imports
happen inside `run` so that `wayframe --help` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

import wayframe.commands
from wayframe.schema.errors import WayframeError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wayframe",
        description="Route instructions in free English -> action frames -> a destination on the map.",
    )
    parser.add_argument("--version", action="version", version=f"wayframe {version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(wayframe.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"wayframe.commands.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    return parser


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("wayframe")
    except PackageNotFoundError:
        return "0+unknown"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run = getattr(args, "run", None)
    if run is None:
        parser.print_help()
        return 2
    try:
        return int(run(args) or 0)
    except WayframeError as err:
        print(f"wayframe: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wayframe: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`| head`): silence the flush at exit and report it as SIGPIPE would.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
