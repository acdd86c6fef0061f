"""The one progress bar of the package: tqdm on stderr, or nothing.

Long work (a deep FW build, a climb, a sweep, the benchmark suite) reports progress through
:func:`progress_bar`; tqdm is imported only when a bar is asked for, so that importing the
package stays lean.

Examples
--------
>>> progress_bar(10, enabled=False) is None
True
"""

from __future__ import annotations

import sys
from typing import Any


def progress_bar(total: float, *, enabled: bool = True, desc: str | None = None,
                 unit: str = "it", **options: Any) -> Any:
    """A tqdm bar of ``total`` steps on stderr, or None when ``enabled`` is false.

    Parameters
    ----------
    total : float
        Number of steps (in ``unit``).
    enabled : bool
        False returns None (callers then skip their updates).
    desc : str, optional
        Label shown before the bar.
    unit : str
        Name of one step (for example ``"level"``, ``"FW"``, ``"m"``).
    **options
        Further tqdm options (``delay``, ``initial``, ``bar_format``, ...).

    Returns
    -------
    tqdm.tqdm or None
        The bar (close it when done), or None.
    """
    if not enabled:
        return None
    from tqdm import tqdm

    options.setdefault("leave", False)
    options.setdefault("file", sys.stderr)
    return tqdm(total=total, desc=desc, unit=unit, **options)
