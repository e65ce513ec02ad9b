"""``tendril`` command line: one subcommand per task; bad input exits with code 2 and one line."""

from __future__ import annotations

import argparse
import importlib
import re
import sys
from typing import Any, NoReturn

from ._validate import ConvergenceError, ParameterError
from ._version import __version__

DESCRIPTION = ("Static Kirchhoff rods with intrinsic curvature: helices, perversions, spring laws, "
               "self-contact, normal forms, figures and 3-D exports (scaled units: length 1/K, force EI1 K^2). "
               "'tendril COMMAND --help' for each command.")

# Subcommand modules under tendril._cli, each exposing register(subparsers).
COMMANDS = ["helix", "spring", "contact", "figures", "export", "normal_form", "perversion", "family", "connections"]


class _Parser(argparse.ArgumentParser):
    """One-line errors (exit code 2, no usage dump); negative numbers in any notation (-1e-10,
    -inf) are values, not options."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tendril", description=DESCRIPTION)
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
    except OSError as e:
        print(f"tendril {args.command}: error: cannot write output: {e}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"tendril {args.command}: error: out of memory; ask for fewer points (a shorter --length, "
              "a larger step)", file=sys.stderr)
        return 1
