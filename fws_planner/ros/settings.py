"""The parameters of the planner node and the mock climber: schema, shipped values, checks.

``robot.*`` (:data:`ROBOT_DEFAULTS`, documented in :data:`ROBOT_DOC`) is shared by the
planner and the mock climber; :data:`NODE_DEFAULTS` holds the planner's own parameters
(the mock's are in :mod:`fws_planner.ros.mock_climber`). The shipped
config/fws_planner.yaml gives the same values; :func:`config_defaults` reads it and
:func:`declare_parameters` declares its values as the defaults, so that ``--ros-args -p``
and a user's ``--params-file`` still override them. :func:`settings_from` validates a full
set of values into a frozen :class:`Settings`.

Examples
--------
>>> s = settings_from(default_values())
>>> s.limbs, s.depth, s.weight, s.robot.W
(('limb1', 'limb2', 'limb3'), 8, 'margin', 37.81)
>>> settings_from({**default_values(), "depth": 99})
Traceback (most recent call last):
...
fws_planner.exceptions.ParameterError: parameter depth=99 refused: must be an integer in 0..12
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node

from fws_planner.core.params import ClimberParams, config_dir, flag, load_yaml_file
from fws_planner.core.tree import MAX_DEPTH
from fws_planner.exceptions import ParameterError
from fws_planner.planning import planner
from fws_planner.planning.cache import (
    DEFAULT_MAX_DISK_BYTES,
    DEFAULT_MAX_DISK_FILES,
    DEFAULT_MAX_FILE_BYTES,
)
from fws_planner.planning.chart_path import TimeLaw
from fws_planner.planning.climb import ClimbOptions
from fws_planner.planning.stance import LIMBS

#: The shipped parameter file (``fws_planner: ros__parameters:`` and the mock's section).
CONFIG_FILE = "fws_planner.yaml"

_T1 = ClimberParams.from_name("table1")
_FULL = (-math.pi, -math.pi, -math.pi), (math.pi, math.pi, math.pi)

#: Robot parameters (``robot.<key>``), shared with the mock climber; h comes from the stance.
ROBOT_DEFAULTS: dict[str, Any] = {
    "W": _T1.W, "a": _T1.a, "b": _T1.b, "L": _T1.L,
    "mu_left": _T1.mu_left, "mu_right": _T1.mu_right,
    "tau_max": list(_T1.tau_max), "tau_min": list(_T1.tau_min),
    "joint_min": list(_FULL[0]), "joint_max": list(_FULL[1]),
    "solid_walls": _T1.solid_walls, "link_radius": _T1.link_radius,
    "limbs_share_plane": _T1.limbs_share_plane,
}
#: The robot parameters that are booleans (true or false, nothing else).
ROBOT_FLAGS = ("solid_walls", "limbs_share_plane")
ROBOT_DOC = {
    "W": "body weight (N); the default load is (0, -W)",
    "a": "length of each limb's link at the wall (m)",
    "b": "length of each limb's link at the body (m)",
    "L": "wall separation (m): walls at x = 0 and x = L in world",
    "mu_left": "friction coefficient of the left wall (-)",
    "mu_right": "friction coefficient of the right wall (-)",
    "tau_max": "upper torque limits of joints 1, 2, 3 (N m)",
    "tau_min": "lower torque limits of joints 1, 2, 3 (N m)",
    "joint_min": "lower joint limits of joints 1, 2, 3 (rad, relative angles; -pi = none)",
    "joint_max": "upper joint limits of joints 1, 2, 3 (rad, relative angles; pi = none)",
    "solid_walls": "the walls are solid: knees and body stay in the gap, at least "
                   "link_radius from each wall (false: the source paper's world)",
    "link_radius": "radius of the links, capsules about their axes (m); walls and obstacles "
                   "keep this far from the link axes",
    "limbs_share_plane": "the two limbs in contact move in one plane, so their links may not "
                         "cross or touch",
}

#: The planner's other parameters: name -> (default, description).
NODE_DEFAULTS: dict[str, tuple[Any, str]] = {
    "limbs": (list(LIMBS), "names of the robot's limbs (stance joint_names)"),
    "pose": (1, "pose P of the right limb (1 elbow-down, 2 elbow-up) assumed for a new "
                "stance until joint_states show it"),
    "left_elbow": ("down", "branch of the left limb for body-position goals: down or up"),
    "depth": (8, "finest level of the FW's 2^n-tree"),
    "test": ("default", "force cell test: default (rigorous) or paper"),
    "weight": ("margin", "edge weight of the search: distance, margin or bottleneck"),
    "alpha": (5.0, "exponent of the margin weight (-)"),
    "spacing": (planner.DEFAULT_SPACING, "largest joint-space step between waypoints (rad)"),
    "wall_tolerance": (0.005, "largest distance of a contact from its wall (m)"),
    "plane_tolerance": (0.005, "largest distance from world's x-z plane (|y|, m) of a contact, "
                               "a hold, a goal or a start; farther is refused"),
    "loop_tolerance": (0.002, "largest loop-closure error of joint_states angles (m)"),
    "build_timeout": (10.0, "how long a request waits for the FW being built (s)"),
    "map_resolution": (0.005, "cell size of ~/force_workspace and ~/get_force_workspace (m)"),
    "verify_samples": (32, "samples per segment when a plan is re-verified before sending"),
    "body_speed": (0.05, "largest body speed of a trajectory (m/s)"),
    "joint_speed": (0.5, "largest speed of a joint coordinate in a trajectory (rad/s)"),
    "trajectory_effort": (False, "add the planned joint torques as effort to every "
                                 "~/joint_trajectory point (for a controller with an effort "
                                 "command interface); false: positions and velocities only"),
    "autostart": (True, "configure and activate the lifecycle node at start (false: wait for "
                        "a lifecycle manager on ~/change_state)"),
    "transfer_duration": (1.0, "time to place a limb at a stance transfer (s)"),
    "diagnostics_period": (1.0, "period of /diagnostics (s)"),
    "cache.capacity": (16, "FWs kept in memory (LRU)"),
    "cache.directory": ("~/.cache/fws_planner", "directory of the disk cache ('' = none)"),
    "cache.max_files": (DEFAULT_MAX_DISK_FILES, "files kept in the disk cache (least recently "
                                                "used removed past it)"),
    "cache.max_bytes": (DEFAULT_MAX_DISK_BYTES, "bytes kept in the disk cache (least recently "
                                                "used files removed past it)"),
    "cache.max_file_bytes": (DEFAULT_MAX_FILE_BYTES, "largest size a disk cache file may "
                                                     "decompress to (bytes); larger are ignored"),
    "cache.memo_bytes": (32 << 20, "memory budget of the climb data kept beside the FWs "
                                   "(bytes; least recently used first out)"),
    "stance_tolerance": (1e-3, "a contact within this of the held stance's is the same stance "
                               "(m); a reading within it of a recently held stance returns "
                               "to that one"),
    "stance_hysteresis": (5e-4, "a contact must move stance_tolerance + this from the held "
                                "stance to make a new stance (m)"),
    "load_tolerance_force": (0.5, "a load whose Fx, Fy are within this of the held load's is "
                                  "the same load (N)"),
    "load_tolerance_moment": (0.05, "a load whose Mz is within this of the held load's is "
                                    "the same load (N m)"),
    "climb.depth": (0, "tree depth of the FWs of a climb (0 = depth)"),
    "climb.foothold_spacing": (0.05, "distance between candidate foothold heights (m)"),
    "climb.resolution": (0.01, "body-space raster of the transfer regions (m)"),
    "climb.min_margin": (0.5, "min(d*)/W a transfer needs for a higher foothold to win (-)"),
    "climb.max_rise": (5.0, "largest body rise of one ~/plan_climb request (m); a goal higher "
                            "above the body is refused"),
}

#: Integer parameters and their ranges, positive parameters, and parameters with choices.
INT_RANGES = {"pose": (1, 2), "depth": (0, MAX_DEPTH), "verify_samples": (1, 1000),
              "cache.capacity": (1, 1024), "climb.depth": (0, MAX_DEPTH),
              "cache.max_files": (1, 1_000_000), "cache.max_bytes": (1 << 20, 1 << 40),
              "cache.max_file_bytes": (1 << 16, 1 << 34), "cache.memo_bytes": (1 << 20, 1 << 34)}
POSITIVE = ("build_timeout", "map_resolution", "body_speed", "joint_speed", "spacing",
            "wall_tolerance", "plane_tolerance", "loop_tolerance", "diagnostics_period",
            "climb.foothold_spacing", "climb.resolution", "climb.max_rise")
#: Lower bounds of the size-like parameters (the work they make grows as 1/value or
#: 1/value^2): joint-space step (rad), raster cells and foothold spacing (m), period (s).
MIN_VALUES = {"spacing": 1e-3, "map_resolution": 1e-3, "climb.resolution": 1e-3,
              "climb.foothold_spacing": 1e-3, "diagnostics_period": 0.01}
#: Largest ``climb.max_rise / climb.foothold_spacing``: candidate footholds of one climb.
MAX_FOOTHOLDS = 1000
#: Largest stance and load tolerances (m, m, N, N m): past them different stances merge.
MAX_TOLERANCES = {"stance_tolerance": 0.05, "stance_hysteresis": 0.05,
                  "load_tolerance_force": 1e3, "load_tolerance_moment": 1e2}
CHOICES = {"left_elbow": ("down", "up"), "test": ("default", "paper"),
           "weight": planner.WEIGHTS}
#: Parameters fixed for the node's life (``ros2 param set`` refuses them): the limb names
#: name every stance and joint the node holds; autostart acts only at start.
READ_ONLY = ("limbs", "autostart")


# ----------------------------------------------------------------- validated values
@dataclass(frozen=True)
class Settings:
    """A validated snapshot of the node's parameters (units as in :data:`NODE_DEFAULTS`)."""

    robot: ClimberParams
    limbs: tuple[str, ...]
    pose: int
    left_elbow: str
    depth: int
    test: str
    weight: str
    alpha: float
    spacing: float
    wall_tolerance: float
    loop_tolerance: float
    build_timeout: float
    map_resolution: float
    verify_samples: int
    law: TimeLaw
    diagnostics_period: float
    cache_capacity: int
    cache_directory: str
    climb_depth: int
    climb_foothold_spacing: float
    climb_resolution: float
    climb_min_margin: float
    climb_max_rise: float
    cache_max_files: int = DEFAULT_MAX_DISK_FILES
    cache_max_bytes: int = DEFAULT_MAX_DISK_BYTES
    cache_max_file_bytes: int = DEFAULT_MAX_FILE_BYTES
    cache_memo_bytes: int = 32 << 20
    stance_tolerance: float = 1e-3
    stance_hysteresis: float = 5e-4
    load_tolerance_force: float = 0.5
    load_tolerance_moment: float = 0.05
    plane_tolerance: float = 0.005
    trajectory_effort: bool = False
    autostart: bool = True

    @property
    def cache_key(self) -> tuple:
        """What the FW cache object depends on."""
        return (self.cache_capacity, self.cache_directory, self.cache_max_files,
                self.cache_max_bytes, self.cache_max_file_bytes, self.cache_memo_bytes)

    @property
    def fw_key(self) -> tuple:
        """What a FW depends on besides stance and load."""
        return (self.robot.key(), self.pose, self.depth, self.test)

    def climb_options(self) -> ClimbOptions:
        """The options of :func:`fws_planner.planning.climb.climb_path` these settings give."""
        return ClimbOptions(
            limbs=self.limbs, depth=self.climb_depth or self.depth, spacing=self.spacing,
            weight=self.weight, alpha=self.alpha, left_elbow=self.left_elbow,
            foothold_spacing=self.climb_foothold_spacing, resolution=self.climb_resolution,
            min_margin=self.climb_min_margin, max_rise=self.climb_max_rise, law=self.law)


def robot_params(values: Mapping[str, Any]) -> ClimberParams:
    """The robot of ``robot.*`` values (h = 0); full joint ranges mean no joint limits.

    Parameters
    ----------
    values : mapping
        ``W`` (N), ``a``, ``b``, ``L`` (m), ``mu_left``, ``mu_right`` (-), ``tau_max``,
        ``tau_min`` (N m, one or three each), ``joint_min``, ``joint_max`` (rad, one or
        three each), ``solid_walls``, ``limbs_share_plane`` (true or false; absent: the
        defaults) and ``link_radius`` (m; absent: 0), keyed without the ``robot.`` prefix.

    Returns
    -------
    ClimberParams
        The robot, without obstacles (they come from ``~/obstacles``); ParameterError if a
        value is refused.

    Examples
    --------
    >>> robot_params(ROBOT_DEFAULTS).joint_min is None
    True
    >>> robot_params({**ROBOT_DEFAULTS, "solid_walls": 1})
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.ParameterError: parameter robot.solid_walls=1 refused: must be \
true or false
    """
    data = {k: values[k] for k in ("W", "a", "b", "L", "mu_left", "mu_right")}
    for key in ROBOT_FLAGS:
        if key in values:
            data[key] = _flag(values, key, f"robot.{key}")
    if "link_radius" in values:
        data["link_radius"] = values["link_radius"]
    data["tau_max"] = tuple(values["tau_max"])
    data["tau_min"] = tuple(values["tau_min"])
    jmin, jmax = tuple(values["joint_min"]), tuple(values["joint_max"])
    for key, v in (("tau_max", data["tau_max"]), ("tau_min", data["tau_min"]),
                   ("joint_min", jmin), ("joint_max", jmax)):
        if len(v) not in (1, 3):
            raise ParameterError(f"robot.{key}", list(v), "give one or three numbers")
    full = all(lo <= -math.pi + 1e-9 for lo in jmin) and all(hi >= math.pi - 1e-9 for hi in jmax)
    if not full:
        data["joint_min"], data["joint_max"] = jmin, jmax
    return ClimberParams(**data)


def _check_numbers(values: Mapping[str, Any]) -> None:
    """ParameterError for an integer out of range, a number not positive or not finite."""
    for name, (lo, hi) in INT_RANGES.items():
        if not lo <= int(values[name]) <= hi:
            raise ParameterError(name, values[name], f"must be an integer in {lo}..{hi}")
    for name in POSITIVE:
        v = float(values[name])
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(name, v, "must be a positive finite number")
    if not math.isfinite(float(values["climb.min_margin"])):
        raise ParameterError("climb.min_margin", values["climb.min_margin"], "must be finite")
    for name in ("alpha", "transfer_duration", *MAX_TOLERANCES):
        v = float(values[name])
        if not (math.isfinite(v) and v >= 0):
            raise ParameterError(name, v, "must be a finite number >= 0")
    _check_sizes(values)


def _check_sizes(values: Mapping[str, Any]) -> None:
    """ParameterError for a size-like value that would make unbounded work: below its
    :data:`MIN_VALUES` bound, a tolerance past :data:`MAX_TOLERANCES`, or more than
    :data:`MAX_FOOTHOLDS` candidate footholds in one climb."""
    for name, lo in MIN_VALUES.items():
        v = float(values[name])
        if v < lo:
            raise ParameterError(name, v, f"must be at least {lo:g} (limit MIN_VALUES[{name!r}])")
    for name, hi in MAX_TOLERANCES.items():
        v = float(values[name])
        if v > hi:
            raise ParameterError(name, v, f"must be at most {hi:g} (limit "
                                          f"MAX_TOLERANCES[{name!r}])")
    n = float(values["climb.max_rise"]) / float(values["climb.foothold_spacing"])
    if n > MAX_FOOTHOLDS:
        raise ParameterError("climb.foothold_spacing", values["climb.foothold_spacing"],
                             f"climb.max_rise / climb.foothold_spacing = {n:.4g} candidate "
                             f"footholds; the limit is MAX_FOOTHOLDS = {MAX_FOOTHOLDS}")


def _check_names(values: Mapping[str, Any]) -> tuple[str, ...]:
    """The limb names; ParameterError for a choice not offered or bad limb names."""
    for name, choices in CHOICES.items():
        if values[name] not in choices:
            raise ParameterError(name, values[name], f"choose one of {tuple(choices)}")
    limbs = tuple(str(v) for v in values["limbs"])
    if len(limbs) < 2 or len(set(limbs)) != len(limbs) or any(
            not n or "-" in n or "/" in n for n in limbs):
        raise ParameterError("limbs", list(limbs), "need at least two distinct names "
                             "without '-' or '/'")
    return limbs


def settings_from(values: Mapping[str, Any]) -> Settings:
    """Validate a full mapping of parameter values (names as declared).

    Parameters
    ----------
    values : mapping
        Every name of :func:`default_values`, with its value (units as documented).

    Returns
    -------
    Settings
        The validated settings; ParameterError names the first value refused.
    """
    robot = robot_params({k: values[f"robot.{k}"] for k in ROBOT_DEFAULTS})
    _check_numbers(values)
    limbs = _check_names(values)
    law = TimeLaw(float(values["body_speed"]), float(values["joint_speed"]),
                  float(values["transfer_duration"]))
    return Settings(
        robot=robot, limbs=limbs, pose=int(values["pose"]), left_elbow=values["left_elbow"],
        depth=int(values["depth"]), test=values["test"], weight=values["weight"],
        alpha=float(values["alpha"]), spacing=float(values["spacing"]),
        wall_tolerance=float(values["wall_tolerance"]),
        loop_tolerance=float(values["loop_tolerance"]),
        build_timeout=float(values["build_timeout"]),
        map_resolution=float(values["map_resolution"]),
        verify_samples=int(values["verify_samples"]), law=law,
        diagnostics_period=float(values["diagnostics_period"]),
        cache_capacity=int(values["cache.capacity"]),
        cache_directory=str(values["cache.directory"]),
        climb_depth=int(values["climb.depth"]),
        climb_foothold_spacing=float(values["climb.foothold_spacing"]),
        climb_resolution=float(values["climb.resolution"]),
        climb_min_margin=float(values["climb.min_margin"]),
        climb_max_rise=float(values["climb.max_rise"]),
        cache_max_files=int(values["cache.max_files"]),
        cache_max_bytes=int(values["cache.max_bytes"]),
        cache_max_file_bytes=int(values["cache.max_file_bytes"]),
        cache_memo_bytes=int(values["cache.memo_bytes"]),
        stance_tolerance=float(values["stance_tolerance"]),
        stance_hysteresis=float(values["stance_hysteresis"]),
        load_tolerance_force=float(values["load_tolerance_force"]),
        load_tolerance_moment=float(values["load_tolerance_moment"]),
        plane_tolerance=float(values["plane_tolerance"]),
        trajectory_effort=_flag(values, "trajectory_effort"),
        autostart=_flag(values, "autostart"),
    )


def _flag(values: Mapping[str, Any], name: str, key: str | None = None) -> bool:
    """The boolean parameter ``name`` (refusals name it ``key``, if given);
    ParameterError for anything but true or false."""
    v = values[name]
    if not isinstance(v, bool):
        raise ParameterError(key or name, v, "must be true or false")
    return v


def default_values() -> dict[str, Any]:
    """Every parameter's built-in default (before config/fws_planner.yaml), by name."""
    out = {f"robot.{k}": v for k, v in ROBOT_DEFAULTS.items()}
    out.update({k: v for k, (v, _doc) in NODE_DEFAULTS.items()})
    return out


def parameter_table() -> list[tuple[str, str, str]]:
    """(name, default, meaning) of every parameter, for the docs."""
    rows = [(f"robot.{k}", repr(v), ROBOT_DOC[k]) for k, v in ROBOT_DEFAULTS.items()]
    rows += [(k, repr(v), doc) for k, (v, doc) in NODE_DEFAULTS.items()]
    return rows


# ----------------------------------------------------------------- shipped values
def config_defaults(node_name: str, path: str | Path | None = None) -> dict[str, Any]:
    """Parameter values for ``node_name`` in config/fws_planner.yaml (its ``/**`` section,
    then its own), flattened to dotted names; {} if the file is missing.

    They become the declared defaults, so that ``--ros-args -p`` and a user's own
    ``--params-file`` still override them (rcl lets a node-specific file entry beat a
    ``-p`` override, so the shipped file must not be passed as an argument).

    Parameters
    ----------
    node_name : str
        The node's section of the file (``fws_planner``, ``fws_mock_climber``).
    path : path, optional
        Another file than the shipped one.

    Returns
    -------
    dict
        Dotted parameter name -> value as written in the file.

    Raises
    ------
    ParameterError
        If the file is larger than :data:`fws_planner.core.params.MAX_FILE_BYTES`, not
        valid YAML, or gives a key twice (:func:`fws_planner.core.params.load_yaml_file`).
    """
    f = Path(path) if path is not None else config_dir() / CONFIG_FILE
    if not f.is_file():
        return {}
    doc = load_yaml_file(f, what=str(f))
    if not isinstance(doc, dict):
        return {}
    out: dict[str, Any] = {}
    for section in ("/**", node_name, f"/{node_name}"):
        params = (doc.get(section) or {}).get("ros__parameters") or {}
        out.update(_flatten(params))
    return out


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings as one mapping of dotted names."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def typed_like(value: Any, builtin: Any) -> Any:
    """``value`` (from YAML) in the type of the built-in default (so 0 stays a double).

    Examples
    --------
    >>> typed_like(0, 0.5), typed_like([1, 2], [0.5]), typed_like("false", True)
    (0.0, [1.0, 2.0], False)
    """
    if isinstance(builtin, bool):  # true/false, yes/no, on/off, 1/0; else left as it is
        try:
            return flag("value", value)
        except ParameterError:
            return value
    if isinstance(builtin, float):
        return float(value)
    if isinstance(builtin, int):
        return int(value)
    if isinstance(builtin, str):
        return str(value)
    if isinstance(builtin, list) and isinstance(value, list) and builtin:
        return [typed_like(v, builtin[0]) for v in value]
    return value


# ----------------------------------------------------------------- declaring them
def plain_descriptor(name: str, doc: str) -> ParameterDescriptor:
    """A descriptor with the description only."""
    return ParameterDescriptor(description=doc)


def node_descriptor(name: str, doc: str) -> ParameterDescriptor:
    """The planner's descriptor of ``name``: its description, range and choices."""
    d = ParameterDescriptor(description=doc)
    if name in INT_RANGES:
        lo, hi = INT_RANGES[name]
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
    elif name in POSITIVE:
        d.floating_point_range = [FloatingPointRange(from_value=1e-9, to_value=1e9)]
    if name in CHOICES:
        d.additional_constraints = f"one of {list(CHOICES[name])}"
    d.read_only = name in READ_ONLY
    return d


def declared_refusal(name: str, value: Any, builtin: Any) -> str:
    """Why ``value`` given for parameter ``name`` (built-in default ``builtin``) was refused
    when it was declared: the rule of :func:`settings_from` it breaks, or its type.

    Examples
    --------
    >>> declared_refusal("depth", 99, 6)
    'must be an integer in 0..12'
    >>> declared_refusal("alpha", "x", 5.0)
    "must be a float (got 'x')"
    """
    kind = type(builtin).__name__
    if isinstance(builtin, list):
        kind = f"list of {type(builtin[0]).__name__}" if builtin else "list"
    if type(value) is not type(builtin) and not (isinstance(builtin, float)
                                                 and type(value) is int):
        return f"must be a {kind} (got {value!r})"
    if name in INT_RANGES:
        lo, hi = INT_RANGES[name]
        return f"must be an integer in {lo}..{hi}"
    if name in POSITIVE:
        return "must be a positive finite number"
    return f"refused by its descriptor (a {kind})"


def declare_parameters(node: Node, node_name: str, defaults: Mapping[str, tuple[Any, str]],
                       descriptor: Callable[[str, str], ParameterDescriptor] = plain_descriptor,
                       ) -> None:
    """Declare ``robot.*`` and ``defaults`` on ``node``, the shipped values as defaults.

    Parameters
    ----------
    node : rclpy.node.Node
        The node to declare them on. A value from the command line that its descriptor
        refuses (``-p depth:=99``) raises ParameterError, one line naming it.
    node_name : str
        Its section of config/fws_planner.yaml.
    defaults : mapping
        Its own parameters: name -> (built-in default, description).
    descriptor : callable
        ``descriptor(name, description)`` -> the parameter's descriptor.
    """
    shipped = config_defaults(node_name)
    schema = {f"robot.{k}": (v, ROBOT_DOC[k]) for k, v in ROBOT_DEFAULTS.items()}
    schema.update(defaults)
    for name, (default, doc) in schema.items():
        try:
            node.declare_parameter(name, typed_like(shipped.get(name, default), default),
                                   descriptor(name, doc))
        except (InvalidParameterTypeException, InvalidParameterValueException):
            given = node._parameter_overrides.get(name)  # the value the command line gave
            value = given.value if given is not None else shipped.get(name, default)
            raise ParameterError(name, value, declared_refusal(name, value, default)) from None
