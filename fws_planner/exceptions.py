"""Exceptions raised by fws_planner.

Every error a user can cause is a :class:`FwsError`; its message says what was wrong,
which value, and why. The CLI turns one into a single line on stderr and exit status 2;
the node turns one into a log line, a ``~/status`` message and an empty answer.

Examples
--------
>>> from fws_planner import ClimberParams, ParameterError
>>> try:
...     ClimberParams.from_name("table1").with_overrides({"W": "-1"})
... except ParameterError as e:
...     print(e.key, isinstance(e, FwsError))
W True
"""

from __future__ import annotations


class FwsError(Exception):
    """Base class of every error fws_planner raises on purpose.

    Examples
    --------
    >>> from fws_planner import FwsError, InputError
    >>> issubclass(InputError, FwsError) and issubclass(InputError, ValueError)
    True
    """


class ParameterError(FwsError, ValueError):
    """A robot or method parameter is physically meaningless or unknown.

    Attributes
    ----------
    key:
        The parameter's name, as the user spelled it.
    value:
        The offending value.
    reason:
        Why the value is refused.

    Examples
    --------
    >>> e = ParameterError("W", -1.0, "must be > 0")
    >>> str(e), e.key
    ('parameter W=-1.0 refused: must be > 0', 'W')
    """

    def __init__(self, key: str, value: object, reason: str) -> None:
        self.key = key
        self.value = value
        self.reason = reason
        super().__init__(f"parameter {key}={value!r} refused: {reason}")


class InputError(FwsError, ValueError):
    """An input (a start, goal, stance or message) cannot be used as given.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace, resolve_body
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=3)
    >>> try:
    ...     resolve_body(fw, (5.0, 0.0))
    ... except InputError as e:
    ...     print(str(e)[:53])
    body position (5, 0) is out of reach of the left limb
    """


class PlanningError(FwsError):
    """No plan can be given; the message says which constraint or why.

    Attributes
    ----------
    reason:
        A short machine-friendly reason, e.g. ``"goal_infeasible"`` or ``"no_connection"``.

    Examples
    --------
    >>> e = PlanningError("no feasible connection at this resolution", "no_connection")
    >>> e.reason
    'no_connection'
    """

    def __init__(self, message: str, reason: str = "planning_failed") -> None:
        self.reason = reason
        super().__init__(message)
