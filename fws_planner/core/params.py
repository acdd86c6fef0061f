"""Parameters of the planar two-wall climber, with validation.

Units: W in newtons (N), lengths in metres (m), torques in newton-metres (N m),
friction coefficients and angles dimensionless / radians.

Example
-------
>>> p = ClimberParams.from_name("table1")
>>> p.W, p.a, p.L
(37.81, 0.152, 0.304)
>>> q = p.with_overrides({"tau_max": "6", "tau_min": "-6"})
>>> q.tau_max
(6.0, 6.0, 6.0)
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from fws_planner.core.obstacles import Obstacle, obstacles_from_list
from fws_planner.exceptions import ParameterError

#: Names of the shipped parameter sets (files ``config/<name>.yaml``).
NAMED_SETS = ("table1", "table2", "table3")

#: Keys accepted by :meth:`ClimberParams.with_overrides` and parameter files.
OVERRIDE_KEYS = (
    "W", "a", "b", "L", "h", "mu_left", "mu_right", "mu", "tau_max", "tau_min",
    "joint_min", "joint_max", "load", "solid_walls", "link_radius", "limbs_share_plane",
)
#: Keys of the world the robot lives in (:class:`ClimberParams`): boolean ones and the rest.
WORLD_FLAGS = ("solid_walls", "limbs_share_plane")

Triple = tuple[float, float, float]

#: Largest magnitude accepted for any robot number (SI units): far beyond any robot, and
#: far below where squares and products overflow a float.
MAX_MAGNITUDE = 1e9
#: Largest parameter file read (bytes): a robot description is a few hundred bytes.
MAX_FILE_BYTES = 1 << 20
#: Keys that hold three numbers (joints 1, 2, 3, or a wrench Fx, Fy, Mz).
VECTOR_KEYS = ("tau_max", "tau_min", "joint_min", "joint_max", "load")
#: Keys that may be null (absent) in a file.
OPTIONAL_KEYS = ("joint_min", "joint_max", "load")


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader that refuses a key given twice in one mapping."""


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    keys = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in keys:
            line = key_node.start_mark.line + 1
            raise ParameterError(str(key), None, f"given twice (line {line})")
        keys.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _unique_mapping)


def load_yaml_file(path: str | Path, what: str = "params",
                   max_bytes: int = MAX_FILE_BYTES) -> Any:
    r"""Parse a YAML (or JSON) file with a size limit and no duplicate keys.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        The key named in refusals (the flag or parameter that gave the file).
    max_bytes : int
        Largest file accepted (checked before reading).

    Returns
    -------
    object
        The parsed document.

    Raises
    ------
    ParameterError
        If the file is missing, larger than ``max_bytes``, not valid YAML, or gives a key
        twice in one mapping.

    Examples
    --------
    >>> import tempfile
    >>> f = Path(tempfile.mkdtemp()) / "p.yaml"
    >>> _ = f.write_text("W: 1\nW: 2\n")
    >>> load_yaml_file(f)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.ParameterError: parameter W=None refused: given twice (line 2)
    """
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError:
        raise ParameterError(what, str(path), "no such file") from None
    if size > max_bytes:
        raise ParameterError(what, str(path), f"file of {size} bytes is larger than the limit "
                                              f"of {max_bytes} bytes")
    try:
        return yaml.load(p.read_text(), Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        raise ParameterError(what, str(path), f"not valid YAML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(what, str(path), f"cannot be read: {exc}") from None


def config_dir() -> Path:
    """Directory holding the shipped YAML files (source tree, or ``share/fws_planner/config``).

    >>> (config_dir() / "table1.yaml").is_file()
    True
    """
    import sys

    here = Path(__file__).resolve().parent
    share = Path(sys.prefix) / "share" / "fws_planner" / "config"
    # an install space: <prefix>/lib/pythonX.Y/site-packages/fws_planner/core -> <prefix>
    installed = [p / "share" / "fws_planner" / "config" for p in here.parents[4:5]]
    candidates = [here.parents[1] / "config", share, *installed]
    try:  # a colcon install on a ROS machine
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("fws_planner")) / "config")
    except Exception:
        pass
    for c in candidates:
        if (c / "table1.yaml").is_file():
            return c
    raise FileNotFoundError(f"fws_planner config directory not found in {candidates}")


def finite_number(key: str, value: object, limit: float | None = None) -> float:
    """``value`` as a finite float, or a ParameterError naming ``key``.

    Booleans are refused (``true`` is not a number); with ``limit``, so is any magnitude
    above it.

    Examples
    --------
    >>> finite_number("W", "37.81")
    37.81
    >>> finite_number("W", True)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.ParameterError: parameter W=True refused: a boolean, not a number
    """
    if isinstance(value, bool):
        raise ParameterError(key, value, "a boolean, not a number")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(key, value, "not a number") from None
    if not math.isfinite(x):
        raise ParameterError(key, value, "must be a finite number")
    if limit is not None and abs(x) > limit:
        raise ParameterError(key, value, f"magnitude above the limit of {limit:g} (SI units)")
    return x


def _triple(key: str, value: object) -> Triple:
    """One number for all three joints, or three numbers (list or comma-separated string)."""
    if isinstance(value, str):
        parts = [p for p in value.split(",") if p.strip()]
    elif isinstance(value, (list, tuple)):
        parts = list(value)
    else:
        parts = [value]
    if len(parts) == 1:
        x = finite_number(key, parts[0], MAX_MAGNITUDE)
        return (x, x, x)
    if len(parts) != 3:
        raise ParameterError(key, value, "give one number for all three joints or three numbers")
    return tuple(finite_number(key, p, MAX_MAGNITUDE) for p in parts)  # type: ignore[return-value]


def flag(key: str, value: object) -> bool:
    """A boolean parameter from a bool or the strings true/false, yes/no, on/off, 1/0.

    >>> flag("solid_walls", "false"), flag("solid_walls", True)
    (False, True)
    """
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("true", "yes", "on", "1"):
        return True
    if text in ("false", "no", "off", "0"):
        return False
    raise ParameterError(key, value, "must be true or false")


@dataclass(frozen=True)
class ClimberParams:
    """The planar climber of the design note, section 2.

    Attributes
    ----------
    W: body weight (N), applied at joint 2 as (0, -W) unless ``load`` is given.
    a: length of the link touching the wall, both limbs (m).
    b: length of the link at the body, both limbs (m).
    L: wall separation (m).
    h: height of the right contact above the left one (m).
    mu_left, mu_right: Coulomb friction coefficients of the walls (-).
    tau_max, tau_min: actuator torque limits of joints 1, 2, 3 (N m).
    joint_min, joint_max: optional joint ranges of joints 1, 2, 3 (rad), relative angles.
    load: optional external wrench on the body (Fx N, Fy N, Mz N m) in ``world``.
    solid_walls: the walls are solid half-planes x <= 0 and x >= L (default): every knee
        and the body lie in the gap, at least ``link_radius`` from each wall. False is the
        source paper's world, in which links may pass through the walls.
    link_radius: radius of the links (m), which are capsules about their axes.
    limbs_share_plane: the two limbs in contact move in one plane, so their links may not
        cross or touch each other.
    obstacles: simple polygons the links of the limbs in contact may not touch, in the
        frame of these parameters (the stance frame of a model: x from the left wall,
        y up from the left contact) (m).

    Examples
    --------
    >>> p = ClimberParams.from_name("table1").with_overrides({"tau_max": "6", "tau_min": "-6"})
    >>> p.W, p.tau_max
    (37.81, (6.0, 6.0, 6.0))
    """

    W: float
    a: float
    b: float
    L: float
    h: float = 0.0
    mu_left: float = 0.8
    mu_right: float = 0.8
    tau_max: Triple = (5.74, 5.74, 5.74)
    tau_min: Triple = (-5.74, -5.74, -5.74)
    joint_min: Triple | None = None
    joint_max: Triple | None = None
    load: Triple | None = field(default=None)
    solid_walls: bool = True
    link_radius: float = 0.0
    limbs_share_plane: bool = False
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        for key in ("W", "a", "b", "L", "h", "mu_left", "mu_right"):
            value = finite_number(key, getattr(self, key), MAX_MAGNITUDE)
            object.__setattr__(self, key, value)
        for key in ("tau_max", "tau_min"):
            if getattr(self, key) is None:
                raise ParameterError(key, None, "null: give three torque limits (N m)")
        for key in ("W", "a", "b", "L"):
            if getattr(self, key) <= 0.0:
                raise ParameterError(key, getattr(self, key), "must be positive")
        for key in ("mu_left", "mu_right"):
            if getattr(self, key) < 0.0:
                raise ParameterError(key, getattr(self, key), "friction cannot be negative")
        for key in ("tau_max", "tau_min", "joint_min", "joint_max", "load"):
            v = getattr(self, key)
            if v is not None:
                object.__setattr__(self, key, _triple(key, v))
        for key in WORLD_FLAGS:
            object.__setattr__(self, key, flag(key, getattr(self, key)))
        r = finite_number("link_radius", self.link_radius, MAX_MAGNITUDE)
        if r < 0.0:
            raise ParameterError("link_radius", r, "a radius cannot be negative")
        if self.solid_walls and 2 * r >= self.L:
            raise ParameterError("link_radius", r, f"links of that radius do not fit in the "
                                                   f"gap of L = {self.L:g} m")
        object.__setattr__(self, "link_radius", r)
        object.__setattr__(self, "obstacles", obstacles_from_list(self.obstacles))
        self._check_ranges()

    def _check_ranges(self) -> None:
        """Torque limits ordered; joint ranges given together, ordered, within ±π."""
        for i in range(3):
            if self.tau_min[i] > self.tau_max[i]:
                raise ParameterError(
                    "tau_min", self.tau_min, f"joint {i + 1}: tau_min > tau_max {self.tau_max[i]}"
                )
        if (self.joint_min is None) != (self.joint_max is None):
            raise ParameterError("joint_min", self.joint_min, "give joint_min and joint_max")
        if self.joint_min is not None and self.joint_max is not None:
            for i in range(3):
                lo, hi = self.joint_min[i], self.joint_max[i]
                if not (-math.pi <= lo < hi <= math.pi):
                    raise ParameterError(
                        "joint_min", (lo, hi), f"joint {i + 1}: need -pi <= min < max <= pi"
                    )

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "parameters") -> ClimberParams:
        """Build from a mapping of keys to values; unknown keys are refused."""
        known = {f.name for f in fields(cls)}
        data = dict(data)
        if "mu" in data:
            mu = data.pop("mu")
            data.setdefault("mu_left", mu)
            data.setdefault("mu_right", mu)
        for k in data:
            if k not in known:
                raise ParameterError(
                    k, data[k], f"unknown key in {source}; known: {sorted(known)}"
                )
        for k in ("W", "a", "b", "L"):
            if k not in data:
                raise ParameterError(k, None, f"missing from {source}")
        for k in VECTOR_KEYS:  # a file gives vectors whole: [j1, j2, j3] or [Fx, Fy, Mz]
            v = data.get(k)
            if v is None and k in OPTIONAL_KEYS:
                continue
            if k in data and (not isinstance(v, (list, tuple)) or len(v) != 3):
                raise ParameterError(k, v, f"in {source} give a list of three numbers")
        return cls(**data)

    @classmethod
    def from_name(cls, name: str) -> ClimberParams:
        """One of the shipped sets ``table1``, ``table2``, ``table3``."""
        if name not in NAMED_SETS:
            raise ParameterError("params", name, f"unknown set; choose one of {NAMED_SETS}")
        return cls.from_file(config_dir() / f"{name}.yaml")

    @classmethod
    def from_file(cls, path: str | Path) -> ClimberParams:
        """A YAML (or JSON) file of keys as in ``config/table1.yaml``."""
        p = Path(path)
        if not p.is_file():
            raise ParameterError("params", str(path), "no such file and not a named set")
        data = load_yaml_file(p, "params")
        if not isinstance(data, dict):
            raise ParameterError("params", str(path), "file must hold a mapping of keys")
        if "params" in data and isinstance(data["params"], dict):  # a map/plan JSON output
            data = data["params"]
        return cls.from_mapping(data, source=str(path))

    @classmethod
    def resolve(cls, name_or_file: str) -> ClimberParams:
        """A named set or a file path."""
        if name_or_file in NAMED_SETS:
            return cls.from_name(name_or_file)
        return cls.from_file(name_or_file)

    def with_overrides(self, overrides: Mapping[str, Any]) -> ClimberParams:
        """A copy with ``KEY=VALUE`` overrides applied (values may be strings).

        >>> ClimberParams.from_name("table1").with_overrides({"mu": "0.5"}).mu_right
        0.5
        """
        changes: dict[str, Any] = {}
        for key, value in overrides.items():
            if key not in OVERRIDE_KEYS:
                raise ParameterError(key, value, f"unknown key; known: {', '.join(OVERRIDE_KEYS)}")
            if key == "mu":
                changes["mu_left"] = changes["mu_right"] = finite_number(key, value)
            elif key in ("tau_max", "tau_min", "joint_min", "joint_max", "load"):
                changes[key] = _triple(key, value)
            elif key in WORLD_FLAGS:
                changes[key] = flag(key, value)
            else:
                changes[key] = finite_number(key, value)
        return replace(self, **changes)

    # ----------------------------------------------------------------- derived values
    @property
    def force(self) -> Triple:
        """The load wrench on the body (Fx N, Fy N, Mz N m); by default the weight."""
        return self.load if self.load is not None else (0.0, -self.W, 0.0)

    def paper_world(self) -> ClimberParams:
        """The same robot in the source paper's world: no solid walls, no obstacles.

        >>> ClimberParams.from_name("table1").paper_world().solid_walls
        False
        """
        return replace(self, solid_walls=False, obstacles=(), limbs_share_plane=False)

    @property
    def has_geometry(self) -> bool:
        """Whether any geometric limit applies (solid walls, obstacles, limbs in one plane)."""
        return bool(self.solid_walls or self.obstacles or self.limbs_share_plane)

    def world_dict(self) -> dict[str, Any]:
        """The world of these parameters for a JSON output: ``solid_walls``, ``link_radius``
        (m), ``limbs_share_plane`` and the obstacle names."""
        return {"solid_walls": self.solid_walls, "link_radius": self.link_radius,
                "limbs_share_plane": self.limbs_share_plane,
                "obstacles": [o.name for o in self.obstacles]}

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (tuples become lists, obstacles ``{name, points}``)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["obstacles"] = [o.to_dict() for o in self.obstacles]
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}

    def key(self) -> str:
        """A stable hex digest of every value, for cache keys."""
        blob = json.dumps(self.to_dict(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def parse_set_args(items: list[str] | None) -> dict[str, str]:
    """Parse repeated ``KEY=VALUE`` strings (the CLI's ``--set``) into a dict.

    >>> parse_set_args(["W=10", "tau_max=1,2,3"])
    {'W': '10', 'tau_max': '1,2,3'}
    """
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(item, None, "expected KEY=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
