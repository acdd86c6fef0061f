"""Writing output files whole or not at all (a temporary file, fsync, then a rename).

Every file the package writes goes through :func:`atomic_write`: the JSON documents of
``fws map``, ``plan``, ``gait``, ``sweep`` and ``bench`` (:func:`write_json`) and every
figure. A reader sees the old file or the new one, never half of one, and a failed write
leaves no partial file behind.

Examples
--------
>>> import json, tempfile
>>> from pathlib import Path
>>> out = Path(tempfile.mkdtemp()) / "sub" / "doc.json"
>>> write_json(out, {"a": 1})
>>> json.loads(out.read_text())
{'a': 1}
>>> write_json(out.parent, {"a": 1})
Traceback (most recent call last):
...
fws_planner.exceptions.InputError: cannot write .../sub: it is a directory
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from fws_planner.exceptions import InputError


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN), recursively
    through dicts, lists and tuples (tuples become lists); numpy scalars become floats.

    Examples
    --------
    >>> json_safe({"a": float("nan"), "b": [1.5, float("inf")], "c": "x"})
    {'a': None, 'b': [1.5, None], 'c': 'x'}
    """
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` and rename it onto ``path`` when the block
    ends without an error (after fsync); on any error the temporary file is removed and
    ``path`` is untouched. Parent folders are created.

    The one way this package writes a file: JSON documents (:func:`write_json`), figures
    (``fws_planner.viz.figure_file.save_figure``) and the executive's map PNG.

    Parameters
    ----------
    path : str or pathlib.Path
        The output file.
    mode : {"w", "wb"}
        Text or binary.

    Yields
    ------
    file object
        The temporary file, open for writing.

    Raises
    ------
    InputError
        If ``path`` is a directory or cannot be written (permissions, a full disk).

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "note.txt"
    >>> with atomic_write(out) as fh:
    ...     _ = fh.write("whole or nothing")
    >>> out.read_text()
    'whole or nothing'
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write mode {mode!r}: must be 'w' or 'wb'")
    path = Path(path)
    if path.is_dir():
        raise InputError(f"cannot write {path}: it is a directory")
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def write_json(path: str | Path, document: Mapping[str, Any], indent: int | None = None) -> None:
    """Write ``document`` as JSON to ``path`` atomically (parent folders are created).

    Parameters
    ----------
    path : str or pathlib.Path
        The output file.
    document : mapping
        A JSON-serialisable document.
    indent : int, optional
        JSON indentation (None: compact).

    Raises
    ------
    InputError
        If ``path`` is a directory or cannot be written (permissions, a full disk); no
        partial file is left.
    """
    with atomic_write(path) as fh:
        json.dump(document, fh, indent=indent)
        fh.write("\n")
