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
    parser.add_argument("--version", action=_VersionAction)
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(wayframe.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"wayframe.commands.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
    return parser


class _VersionAction(argparse.Action):
    """`--version`, looked up only when asked for: reading the installed metadata costs about
    30 ms, which every `follow` would otherwise pay (bench/bench_startup.py)."""

    def __init__(self, option_strings: list[str], dest: str = argparse.SUPPRESS, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help="show the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, *_: object) -> None:
        print(f"wayframe {version()}")
        parser.exit()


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
        _check_common_options(args)
        return int(run(args) or 0)
    except WayframeError as err:
        print(f"wayframe: error: {_one_line(str(err))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader went away (`| head`): silence the flush at exit and report it as SIGPIPE would.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as err:  # last resort: the causes are handled where they are; a miss is still one line
        where = err.filename or "wayframe"
        print(f"wayframe: error: {_one_line(str(where))}: {err.strerror or _one_line(str(err))}", file=sys.stderr)
        return 2
    except MemoryError:
        print("wayframe: error: out of memory (the input is too large for this machine)", file=sys.stderr)
        return 2
    except RecursionError:
        print("wayframe: error: the input is nested too deeply", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wayframe: interrupted", file=sys.stderr)
        return 130


def _check_common_options(args: argparse.Namespace) -> None:
    """Options shared by several commands, checked once: a seed is a whole number 0..2**32-1."""
    seed = getattr(args, "seed", None)
    if seed is not None and not 0 <= seed < 2**32:
        raise WayframeError(f"--seed {seed}: must be a whole number from 0 to {2**32 - 1}")


def _one_line(text: str) -> str:
    """`text` on one line with control characters escaped (what a user or a file supplied can hold
    anything; the terminal must see one line)."""
    from wayframe.schema.printable import printable

    return printable(text)


if __name__ == "__main__":
    sys.exit(main())
