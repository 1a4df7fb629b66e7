"""Output folders checked before any work: a user mistake (a folder that
cannot be made or written) is found at once, not after the computation."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hsa import _core


def write_file(path: str | os.PathLike[str], data: str | bytes) -> None:
    """Every output of hsa goes through here: ``path`` then holds the old
    file or the whole new one, never a part (a temporary file in the same
    folder, fsync, rename; on a full disk nothing is left behind)."""
    _core.write_atomically(os.fspath(path), data)


def save_figure(fig: object, path: str | os.PathLike[str], dpi: int) -> None:
    """A matplotlib figure written through ``write_file`` (its format from
    the file's extension)."""
    import io

    buffer = io.BytesIO()
    suffix = Path(os.fspath(path)).suffix.lstrip(".").lower() or "png"
    fig.savefig(buffer, format=suffix, dpi=dpi)  # type: ignore[attr-defined]
    write_file(path, buffer.getvalue())


def writable_folder(path: str | os.PathLike[str], what: str = "output folder") -> Path:
    """``path`` as a folder that exists (made if needed) and can be written,
    else ``hsa.FileError`` naming it."""
    folder = Path(path)
    for part in (folder, *folder.parents):
        if part.exists() and not part.is_dir():
            raise _core.FileError(f"{what} {str(folder)!r} cannot be made: {str(part)!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".hsa-write-test-"):
            pass
    except OSError as err:
        raise _core.FileError(f"{what} {str(folder)!r} cannot be written: {err.strerror or err}") from None
    return folder
