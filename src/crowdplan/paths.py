"""The one place that checks an output path before any work starts.

Why: an evaluation or a rendering can take minutes; finding out only at the
end that ``--csv`` points into a read-only folder, at a folder, or below a
file throws that work away. Every command checks each path it will write with
:func:`check_output_file` or :func:`check_output_dir` first; nothing is created
by the check (a missing parent folder is created when the file is written), so
a refused command leaves no stub behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from crowdplan.errors import CrowdplanError

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
ANIMATION_SUFFIXES = (".gif", ".mp4")


class OutputPathError(CrowdplanError):
    """An output path cannot be written; the message names the path and the fix."""


def _nearest_existing(path: Path) -> Path:
    """``path`` itself or its closest ancestor that exists (the folder a missing parent would be made in)."""
    probe = path.absolute()
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def _check_writable_folder(folder: Path, target: Path, what: str) -> None:
    if not folder.is_dir():
        raise OutputPathError(f"cannot write {what} {str(target)!r}: {str(folder)!r} is a file, not a folder")
    try:  # a real probe: access() says yes to root on a read-only mount, and cannot see a full quota
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise OutputPathError(
            f"cannot write {what} {str(target)!r}: folder {str(folder)!r} is not writable "
            f"({err.strerror or type(err).__name__}); choose another location"
        ) from None


def check_output_file(path: str | os.PathLike, what: str = "output file", suffixes: Iterable[str] = ()) -> Path:
    """Return ``path`` as a Path if a file can be written there, else raise a one-line :class:`OutputPathError`.

    Args:
        path: the file the command will write (it may exist; it will be replaced).
        what: how the message names it, e.g. ``"--csv file"``.
        suffixes: allowed extensions (lower case, with the dot); empty allows any.
    """
    p = Path(path)
    allowed = tuple(suffixes)
    if not str(path).strip():
        raise OutputPathError(f"{what}: the path is empty; give a file name")
    if p.is_dir():
        raise OutputPathError(f"{what} {str(p)!r} is a folder; give a file name inside it")
    if allowed and p.suffix.lower() not in allowed:
        shown = repr(p.suffix) if p.suffix else "no extension"
        raise OutputPathError(f"{what} {str(p)!r} has {shown}; use one of {', '.join(allowed)}")
    if p.exists():
        try:  # append mode writes nothing: it only proves the file may be replaced
            with open(p, "ab"):
                pass
        except OSError as err:
            raise OutputPathError(f"cannot write {what} {str(p)!r}: {err.strerror or type(err).__name__}") from None
    _check_writable_folder(_nearest_existing(p.parent), p, what)
    return p


def check_output_dir(path: str | os.PathLike, what: str = "output folder") -> Path:
    """Return ``path`` as a Path if it is (or can become) a writable folder, else raise :class:`OutputPathError`."""
    p = Path(path)
    if not str(path).strip():
        raise OutputPathError(f"{what}: the path is empty; give a folder name")
    if p.exists() and not p.is_dir():
        raise OutputPathError(f"{what} {str(p)!r} is a file, not a folder; give a folder name")
    _check_writable_folder(_nearest_existing(p), p, what)
    return p
