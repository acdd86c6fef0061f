"""``/diagnostics``: diagnostic_msgs/DiagnosticArray <-> Diagnostic records.

Example
-------
>>> d = Diagnostic("fws_planner: force workspace", OK, "ready", {"cache_hits": "3"})
>>> diagnostics_from_msg(diagnostics_to_msg([d])) == [d]
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

#: Levels of DiagnosticStatus.
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class Diagnostic:
    """One status: ``name``, ``level`` (OK/WARN/ERROR/STALE), ``message``, string ``values``."""

    name: str
    level: int
    message: str
    values: Mapping[str, str] = field(default_factory=dict)
    hardware_id: str = ""


def diagnostics_to_msg(items: Sequence[Diagnostic], header: Header | None = None
                       ) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header = header if header is not None else Header()
    for d in items:
        st = DiagnosticStatus()
        st.level = bytes([int(d.level)])
        st.name = d.name
        st.message = d.message
        st.hardware_id = d.hardware_id
        st.values = [KeyValue(key=str(k), value=str(v)) for k, v in d.values.items()]
        msg.status.append(st)
    return msg


def diagnostics_from_msg(msg: DiagnosticArray) -> list[Diagnostic]:
    out = []
    for st in msg.status:
        level = st.level[0] if isinstance(st.level, (bytes, bytearray)) else int(st.level)
        out.append(Diagnostic(st.name, int(level), st.message,
                              {kv.key: kv.value for kv in st.values}, st.hardware_id))
    return out
