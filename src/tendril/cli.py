"""``tendril`` command line: one subcommand per task; bad input exits with code 2 and one line."""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from ._validate import ConvergenceError, ParameterError

# Subcommand modules under tendril._cli, each exposing register(subparsers).
COMMANDS = ["helix", "spring", "contact", "figures", "export", "normal_form", "perversion", "family", "connections"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit code 2, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tendril", description=__doc__)
    p.add_argument("--version", action="version", version=f"tendril {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"tendril._cli.{name}").register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParameterError as e:
        print(f"tendril {args.command}: error: {e}", file=sys.stderr)
        return 2
    except ConvergenceError as e:
        print(f"tendril {args.command}: solver failed: {e}", file=sys.stderr)
        return 3
