"""Atomic file output: write to a temporary name in the target folder, then rename."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "write_text_atomic"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    Nothing is left behind half-written: on any exception, KeyboardInterrupt (SIGINT) and the
    CLI's SIGTERM exception included, the temporary file is removed.  (A process killed without
    running Python code, SIGKILL, can leave its hidden ``.NAME.XXXX`` temporary.)
    """
    target = Path(path)
    if not os.fspath(path) or not target.name:
        raise IsADirectoryError(f"{os.fspath(path)!r} names no file")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_temporary(target, suffix or target.suffix or ".tmp")
    try:
        yield tmp
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _new_temporary(target: Path, suffix: str) -> Path:
    """Create an empty file with a fresh name beside ``target``, mode 0666 less the umask (as an
    ordinary file; mkstemp would make it 0600).  An exception (also an interrupt) that arrives after
    the file was made removes it before it propagates."""
    for _ in range(100):
        tmp = target.parent / f".{target.name}.{secrets.token_hex(6)}{suffix}"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:
            continue
        except BaseException:
            with contextlib.suppress(OSError):
                if tmp.exists():
                    os.unlink(tmp)
            raise
    raise FileExistsError(f"could not create a temporary file beside {target}")


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically and return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)
