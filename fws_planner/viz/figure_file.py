"""Saving a matplotlib figure whole or not at all.

Every figure the package draws (``fws map --png``, ``fws plan --png``, the demo's and the
design charts, ``fws ros map``) is saved by :func:`save_figure`, through
:func:`fws_planner.core.files.atomic_write`: an existing file is replaced only by a
complete PNG, and a failed write (a directory, no permission, a full disk) leaves no
partial file and raises one :class:`~fws_planner.exceptions.InputError`.

Examples
--------
>>> import tempfile
>>> from pathlib import Path
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> fig = plt.figure(figsize=(1, 1))
>>> out = save_figure(fig, Path(tempfile.mkdtemp()) / "f.png", dpi=50)
>>> out.read_bytes()[:4] == b"\\x89PNG"
True
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fws_planner.core.files import atomic_write


def save_figure(fig: Any, path: str | Path, dpi: int,
                metadata: Mapping[str, str] | None = None) -> Path:
    """Save ``fig`` as a PNG to ``path`` atomically, then close it (also when saving
    fails, so that a refused path leaks no figure).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (closed on return).
    path : str or pathlib.Path
        The output file; parent folders are created.
    dpi : int
        Resolution (dots per inch).
    metadata : mapping, optional
        PNG text chunks (for example ``{"Title": ...}``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    InputError
        If ``path`` is a directory or cannot be written.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    try:
        with atomic_write(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=dpi, metadata=dict(metadata or {}))
    finally:
        plt.close(fig)
    return path
