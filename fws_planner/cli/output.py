"""Output files of the ``fws`` commands: checked before the work, written atomically.

Every command that writes a JSON document checks its output path first
(:func:`check_output`: not a directory, a writable folder), so that a long build, climb or
benchmark is not lost to a typo, then writes it whole with
:func:`fws_planner.core.files.write_json` and says so on stderr.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from fws_planner.core.files import write_json
from fws_planner.exceptions import InputError


def check_output(path: Path | None, flag: str = "--out") -> None:
    """Refuse an output path that cannot be written, before any work is done.

    Parameters
    ----------
    path : pathlib.Path or None
        The output file (None: nothing to check).
    flag : str
        The flag that named it, for the message.

    Raises
    ------
    InputError
        If ``path`` is a directory, or its nearest existing folder is not a writable
        directory.
    """
    if path is None:
        return
    if path.is_dir():
        raise InputError(f"{flag} {path} is a directory; give a file name")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{flag} {path}: cannot write in {folder}")


def emit(document: Mapping[str, Any], out: Path, summary: str, png: Path | None = None,
         draw: Callable[[Path], None] | None = None, indent: int | None = None) -> None:
    """Write ``document`` to ``out``, print ``summary`` ending in "; wrote OUT", then draw
    the figure to ``png`` if one was asked for.

    Parameters
    ----------
    document : mapping
        The JSON document.
    out : pathlib.Path
        Its file.
    summary : str
        One line for stderr (what was computed).
    png : pathlib.Path, optional
        Figure file.
    draw : callable, optional
        ``draw(png)`` writes the figure (imports matplotlib only when called).
    indent : int, optional
        JSON indentation.
    """
    write_json(out, document, indent=indent)
    print(f"{summary}; wrote {out}", file=sys.stderr)
    if png is not None and draw is not None:
        draw(png)
        print(f"wrote {png}", file=sys.stderr)
