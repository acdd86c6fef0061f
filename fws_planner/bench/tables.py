"""Table text: one number format, fixed-width text tables and markdown tables.

Examples
--------
>>> [fmt_value(v) for v in (None, True, 0.0, 1234.5, 12.34, 0.5, 1e-4, 7)]
['-', 'yes', '0', '1,234', '12.3', '0.500', '1.00e-04', '7']
>>> print(markdown_table(["a", "b"], [[1, 0.5]]))
| a | b |
|---|---|
| 1 | 0.500 |
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np


def fmt_value(v: Any) -> str:
    """One cell: ``-`` for None, yes/no, numbers to about three significant digits."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return str(v)
        if v == 0:
            return "0"
        if abs(v) >= 1000:
            return f"{v:,.0f}"
        if abs(v) >= 10:
            return f"{v:.1f}"
        if abs(v) >= 0.01:
            return f"{v:.3f}"
        return f"{v:.2e}"
    return str(v)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Fixed-width text table; columns of numbers right-aligned.

    >>> print(format_table(["a", "bb"], [[1, "x"], [22.5, "yy"]]))
       a  bb
    ----  --
       1  x
    22.5  yy
    """
    cells = [[fmt_value(v) for v in r] for r in rows]
    width = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]
    num = [all(_is_num(r[i]) for r in rows) and rows for i in range(len(headers))]

    def line(vals: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if n else v.ljust(w)
                         for v, w, n in zip(vals, width, num)).rstrip()

    out = [line(list(headers)), line(["-" * w for w in width])]
    out.extend(line(r) for r in cells)
    return "\n".join(out)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table, cells formatted by :func:`fmt_value`."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out.extend("| " + " | ".join(fmt_value(v) for v in r) + " |" for r in rows)
    return "\n".join(out)


def outcome_counts(counts: dict[str, int]) -> str:
    """``outcome: count`` pairs, sorted by outcome, comma-separated (``""`` if none)."""
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))
