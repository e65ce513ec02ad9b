"""Whether a child process obeys file permissions (tests of read-only installs and caches run as root
in CI, where permissions are not enforced unless capabilities are dropped)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path


def obeys_permissions() -> list[str] | None:
    """The command prefix under which a child process obeys file permissions, or None."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        return None
    prefix = ["setpriv", "--bounding-set=-all", "--inh-caps=-all"]
    probe = Path(os.environ.get("TMPDIR", "/tmp")) / f"tendril-perm-{os.getpid()}"
    probe.mkdir(mode=0o555, exist_ok=True)
    try:
        r = subprocess.run([*prefix, sys.executable, "-c", f"open({str(probe / 'x')!r}, 'w')"],
                           capture_output=True, text=True)
        return prefix if r.returncode != 0 and "Permission" in r.stderr else None
    finally:
        probe.rmdir()
