"""Output folders checked before any work: a user mistake (a folder that
cannot be made or written) is found at once, not after the computation."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hsa import _core


def writable_folder(path: str | os.PathLike[str], what: str = "output folder") -> Path:
    """``path`` as a folder that exists (made if needed) and can be written,
    else ``hsa.FileError`` naming it."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".hsa-write-test-"):
            pass
    except OSError as err:
        raise _core.FileError(f"{what} {str(folder)!r} cannot be written: {err.strerror or err}") from None
    return folder
