"""``~/status``: std_msgs/String <-> one human-readable line.

Example
-------
>>> status_from_msg(status_to_msg("FW ready"))
'FW ready'
"""

from __future__ import annotations

from std_msgs.msg import String


def status_to_msg(line: str) -> String:
    """A status message (newlines become spaces: one line per event)."""
    return String(data=" ".join(str(line).split("\n")))


def status_from_msg(msg: String) -> str:
    return str(msg.data)
