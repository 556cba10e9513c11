"""File checks shared by the demo readers: one wording for missing and empty files."""

from __future__ import annotations

import os
from pathlib import Path

from chain_of_modality.errors import DemoFormatError


def file_label(path: Path) -> str:
    """How error messages name a file: ``folder/name``, enough to tell demos apart in a batch."""
    parent = path.parent.name
    return f"{parent}/{path.name}" if parent else path.name


def require_file(path: Path, fix: str) -> None:
    """Check that ``path`` is a readable, non-empty regular file.

    Args:
        path: the file.
        fix: what the user should do about it, appended to the message.

    Raises:
        DemoFormatError: the file is missing, a folder, unreadable, or empty.
    """
    label = file_label(path)
    if not path.exists():
        raise DemoFormatError(f"{label}: no such file; {fix}")
    if not path.is_file():
        raise DemoFormatError(f"{label}: is a folder, not a file; {fix}")
    if not os.access(path, os.R_OK):
        raise DemoFormatError(f"{label}: not readable (permission denied); fix its permissions")
    if path.stat().st_size == 0:
        raise DemoFormatError(f"{label}: file is empty (0 bytes); {fix}")
