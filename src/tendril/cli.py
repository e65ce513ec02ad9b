"""``tendril`` command line: one subcommand per task; bad input exits with code 2 and one line.

Exit codes: 0 done, 1 output could not be written (or out of memory), 2 bad input, 3 a solver did not
converge, 70 an internal error (a bug; TENDRIL_TRACEBACK=1 shows its traceback), 130 interrupted
(Ctrl-C, SIGINT), 141 stdout closed by its reader, 143 terminated (SIGTERM); each failure is one
stderr line.
On SIGINT and SIGTERM the files being written are removed (:func:`tendril._io.atomic_path`), so
nothing is left half-written, also no hidden temporaries.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import warnings
from collections.abc import Iterator
from types import FrameType
from typing import Any, NoReturn

from ._validate import ConvergenceError, ParameterError
from ._version import __version__

DESCRIPTION = ("Static Kirchhoff rods with intrinsic curvature: helices, perversions, spring laws, "
               "self-contact, normal forms, figures and 3-D exports (scaled units L, EI1/L^2, or SI with --E --poisson --wire-diameter --curvature). "
               "'tendril COMMAND --help' for each command.")

# Subcommand modules under tendril._cli, each exposing register(subparsers).
COMMANDS = ["helix", "spring", "contact", "figures", "export", "normal_form", "perversion", "family", "connections", "sweep", "explore", "clamped", "force_extension", "compile"]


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


#: exit code of an unexpected exception (sysexits.h EX_SOFTWARE)
INTERNAL_ERROR = 70


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM while a command runs (a BaseException, as
    KeyboardInterrupt for SIGINT, so that no ``except Exception`` swallows it and the atomic
    writers remove their temporaries on the way out)."""


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a second SIGTERM ends the process at once
    raise Terminated


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` inside the block, if it has the default action and this is
    the main thread (an application that set its own handler keeps it); restored afterwards."""
    try:
        previous = signal.getsignal(signal.SIGTERM)
        if previous is not signal.SIG_DFL:
            previous = None
        else:
            signal.signal(signal.SIGTERM, _raise_terminated)
    except ValueError:  # not the main thread
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            with contextlib.suppress(ValueError):
                signal.signal(signal.SIGTERM, previous)


def _one_line_warnings(name: str) -> Any:
    """A ``warnings.showwarning`` that prints each warning as one stderr line, without the source line."""

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: Any = None, line: str | None = None) -> None:
        _fail(f"{name}: warning: {message}", 0)

    return show


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:  # while the command modules load
        return _fail("tendril: interrupted (SIGINT)", 130)
    name = f"tendril {args.command}"
    try:
        with _sigterm_raises(), warnings.catch_warnings():
            warnings.showwarning = _one_line_warnings(name)
            return int(args.func(args) or 0)
    except ParameterError as e:
        return _fail(f"{name}: error: {e}", 2)
    except ConvergenceError as e:
        return _fail(f"{name}: solver failed: {e}", 3)
    except KeyboardInterrupt:
        return _fail(f"{name}: interrupted (SIGINT); no partial output left", 130)
    except Terminated:
        return _fail(f"{name}: terminated (SIGTERM); no partial output left", 143)
    except BrokenPipeError:  # the reader of stdout went away (| head): nothing more to say
        with contextlib.suppress(OSError, ValueError):
            sys.stdout = open(os.devnull, "w")  # the interpreter's final flush must not fail
        return 141
    except OSError as e:
        return _fail(f"{name}: error: cannot write output: {e}", 1)
    except MemoryError:
        return _fail(f"{name}: error: out of memory; ask for fewer points (a shorter --length, a larger step)", 1)
    except Exception as e:  # a bug: one line for the user, the traceback on request
        if os.environ.get("TENDRIL_TRACEBACK"):
            raise
        return _fail(f"{name}: internal error: {type(e).__name__}: {e} (a bug in tendril, please report it; "
                     "TENDRIL_TRACEBACK=1 shows the traceback)", INTERNAL_ERROR)


def _fail(line: str, code: int) -> int:
    """Print ``line`` as one line on stderr; return ``code``."""
    with contextlib.suppress(OSError, ValueError):
        print(" ".join(line.split()), file=sys.stderr)
    return code
