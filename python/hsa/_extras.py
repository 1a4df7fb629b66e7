"""The optional extras: progress bars (tqdm) and figures (matplotlib).

Everything that needs only numpy works without them: a missing progress-bar
package gives plain progress lines, a missing plotting package a clear
``MissingExtraError`` (or, in ``hsa reproduce``, one line saying which
figure was not written).
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from types import ModuleType
from typing import Any

from hsa import _core


class MissingExtraError(_core.HsaError, ImportError):
    """An optional package is not installed; the message names the extra
    that installs it (``pip install 'hsa[plot]'``)."""


# the extra that installs each optional package
EXTRAS = {"matplotlib": "plot", "tqdm": "progress", "pandas": "pandas", "dask": "dask", "dask.dataframe": "dask", "sqlalchemy": "history"}


def require(package: str, what: str) -> ModuleType:
    """``package`` imported, or a MissingExtraError saying that ``what``
    needs it and which extra installs it."""
    try:
        return importlib.import_module(package)
    except ImportError:
        extra = EXTRAS[package]
        raise MissingExtraError(
            f"{what} needs {package}: install it with pip install 'hsa[{extra}]'"
        ) from None


def pyplot() -> Any:
    """matplotlib.pyplot on the file-only Agg backend, or a MissingExtraError."""
    matplotlib = require("matplotlib", "plotting")
    matplotlib.use("Agg")
    return importlib.import_module("matplotlib.pyplot")


def check_figure_path(path: Any) -> None:
    """Before any work: a MissingExtraError without matplotlib, a
    ParameterError when ``path``'s extension is not a format matplotlib
    writes (no extension: png)."""
    pyplot()
    from matplotlib.backend_bases import FigureCanvasBase

    extension = os.path.splitext(os.fspath(path))[1][1:].lower()
    formats = FigureCanvasBase.get_supported_filetypes()
    if extension and extension not in formats:
        raise _core.ParameterError(
            f"cannot write a figure to {os.fspath(path)!r}: .{extension} is not a figure format "
            f"(one of {', '.join(sorted(formats))})"
        )


def progress(total: int, desc: str, unit: str, enabled: bool = True) -> Any:
    """A progress bar with ``update(n)`` and ``close()``: tqdm's if it is
    installed, else plain lines on stderr; nothing if not ``enabled``."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _Lines(total, desc, unit, enabled)
    return tqdm(total=total, desc=desc, unit=unit, disable=not enabled)


class _Lines:
    """tqdm's update/close as one line per update on stderr (at most one a
    second, and the last)."""

    def __init__(self, total: int, desc: str, unit: str, enabled: bool) -> None:
        self.total, self.desc, self.unit, self.enabled = total, desc, unit, enabled
        self.n = 0
        self._start = self._last = time.monotonic()

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.monotonic()
        if self.enabled and (now - self._last >= 1.0 or self.n >= self.total):
            self._last = now
            print(
                f"{self.desc}: {self.n}/{self.total} {self.unit} ({now - self._start:.0f} s)",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        pass
