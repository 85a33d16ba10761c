"""What produced a result: package versions, git commit and host, recorded in every run folder.

Kept free of torch and of the other crowdplan layers so any layer may call it; versions are read
from package metadata, so nothing heavy is imported to record them.
"""

from __future__ import annotations

import platform
import socket
import subprocess
from importlib import metadata
from pathlib import Path

# Packages whose versions change results: the learning stack and the ORCA binding.
TRACKED_PACKAGES = ("torch", "numpy", "pyrvo", "gymnasium")


def crowdplan_version() -> str:
    """The installed distribution's version; the source tree's when run from a checkout."""
    try:
        return metadata.version("crowdplan")
    except metadata.PackageNotFoundError:
        from crowdplan import __version__

        return __version__


def package_version(name: str) -> str | None:
    """A distribution's version, or None when it is not installed."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def git_commit(path: str | Path | None = None) -> str | None:
    """``git rev-parse HEAD`` of the repository holding ``path`` (default: this package's source).

    Returns None outside a repository, without git, or if git fails: provenance must never stop a run.
    """
    where = Path(path) if path is not None else Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, timeout=10, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if out.returncode == 0 and commit else None


def provenance() -> dict:
    """Versions, commit and host, as one JSON-ready dict for ``run.json``."""
    return {
        "crowdplan_version": crowdplan_version(),
        "git_commit": git_commit(),
        "versions": {name: package_version(name) for name in TRACKED_PACKAGES},
        "python": platform.python_version(),
        "host": socket.gethostname(),
        "platform": platform.platform(),
    }
