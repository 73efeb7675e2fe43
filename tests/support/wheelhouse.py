"""One wheelhouse per test run: every file of both locks, downloaded once, that the setup tests install from.

The tests that make a venv (``scripts/setup.sh`` on a stock Python, a student's venv from the
release's requirements, ``.venv-range``) would each look up 160 packages on the index. Instead the
first of them downloads both locks' files, hash-checked, into a folder named by the locks' digest
(several downloads side by side, as they wait on the network, not on a core); the others wait for
it under a file lock and install with ``PIP_NO_INDEX`` and ``PIP_FIND_LINKS``, which pip reads from
the environment, so the scripts under test run unchanged.
"""

from __future__ import annotations

import fcntl
import hashlib
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from helpers import REPO

LOCKS = ("environment.lock", "environment.range.lock")
PARALLEL = 8  # downloads at once


def _requirements(lock: Path) -> list[str]:
    """The lock's requirements, one string each with its ``--hash`` options (continuation lines joined)."""
    text = re.sub(r"\\\n\s*", " ", lock.read_text(encoding="utf-8"))
    return [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def _download(requirements: list[str], folder: Path) -> None:
    """Download ``requirements`` (pinned, hashed) into ``folder`` with this interpreter's pip."""
    listing = folder / f".part-{hashlib.sha256(''.join(requirements).encode()).hexdigest()[:12]}.txt"
    listing.write_text("\n".join(requirements) + "\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--disable-pip-version-check", "--no-deps",
                           "--require-hashes", "-r", str(listing), "-d", str(folder)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, f"the wheelhouse could not be downloaded:\n{proc.stderr[-3000:]}"


def wheelhouse() -> Path:
    """The folder holding every file of both locks, downloaded by the first caller of this run."""
    digest = hashlib.sha256(b"".join((REPO / name).read_bytes() for name in LOCKS)).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / f"grasplab-wheelhouse-{digest}"
    folder.mkdir(exist_ok=True)
    with open(folder.with_suffix(".lock"), "w") as guard:
        fcntl.flock(guard, fcntl.LOCK_EX)  # held until the folder is whole; pytest-xdist's other worker waits
        done = folder / ".complete"
        if not done.is_file():
            wanted = sorted({r for name in LOCKS for r in _requirements(REPO / name)})
            slices = [wanted[i::PARALLEL] for i in range(PARALLEL)]
            with ThreadPoolExecutor(PARALLEL) as pool:
                list(pool.map(lambda part: _download(part, folder), slices))
            done.touch()
    folder.chmod(0o755)
    for path in folder.iterdir():
        path.chmod(0o644)
    return folder


def offline(env: dict[str, str]) -> dict[str, str]:
    """``env`` with pip sent to the wheelhouse only: no index, no other links."""
    return {**env, "PIP_NO_INDEX": "1", "PIP_FIND_LINKS": str(wheelhouse()), "PIP_DISABLE_PIP_VERSION_CHECK": "1"}

