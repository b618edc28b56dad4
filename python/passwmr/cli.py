"""The `passwmr` command line. Each module of passwmr.commands is one subcommand: it defines
`register(subparsers)`, which adds its parser and sets `run(args) -> int` as the default."""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

from . import commands
from ._core import __version__
from .errors import PasswmrError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="passwmr",
        description="Monte Carlo studies of the passivity-based switching control of wheeled mobile robots "
        "(D. J. Lee). Run `passwmr COMMAND --help` for the options of one command.",
    )
    parser.add_argument("--version", action="version", version=f"passwmr {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = int(args.run(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the try, not at the interpreter's exit
        return code
    except PasswmrError as exc:
        print(f"passwmr {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"passwmr {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader left (`passwmr summarize DIR | head`): not an error of ours
        _silence_stdout()
        return 0


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again
    (the recipe of the Python docs' "Note on SIGPIPE")."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
