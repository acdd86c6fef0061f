"""What one benchmark run covers: :class:`BenchConfig` and the parameter sets it names.

Examples
--------
>>> cfg = BenchConfig.quick()
>>> cfg.deepest, cfg.planning_depth, cfg.runs_paper(6), cfg.runs_paper(7)
(7, 7, False, True)
>>> model_of("table1").dim, model_of("table1").params.solid_walls
(2, False)
>>> model_of("table2", world="solid").params.solid_walls
True
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams, config_dir

if TYPE_CHECKING:
    from fws_planner.core.obstacles import Obstacle

#: The worlds a benchmark model can live in: the source paper's (no walls, no obstacles)
#: and the real one (solid walls, and the obstacles given).
WORLDS = ("paper", "solid")
#: The example obstacles (a ledge and a pipe in Table 2's gap), in config/.
EXAMPLE_OBSTACLES = "obstacles_example.yaml"


@dataclass(frozen=True)
class BenchConfig:
    """What one benchmark run covers.

    Attributes
    ----------
    tables : tuple of str
        Parameter sets of the build benchmark.
    depths : tuple of int
        Tree depths of the build benchmark.
    paper_depths : tuple of int or None
        Depths at which the (slow) paper test also runs; None = all ``depths``.
    repeats : int
        Repeats of the fast timings (default build, vectorised grid); median taken.
    slow_repeats : int
        Repeats of the slow timings (paper test, per-point LP grid).
    lp_max_points : int or None
        Per-point LP grid: at most this many grid points are solved (a random subset, time
        extrapolated linearly to the whole grid); None = every point.
    throughput_table : str
        Parameter set of the per-configuration d* benchmark.
    vector_configs : int
        Configurations per call of the vectorised route.
    lp_configs : int
        Configurations solved one by one by each LP route.
    plan_table : str
        Parameter set of the planning benchmark.
    plan_depth : int or None
        FW depth of the planning benchmark; None = the deepest of ``depths``.
    pairs : int
        Start/goal pairs.
    disconnected_pairs : int
        How many of them are drawn from different connected components of the reference
        grid (so that no feasible connection exists).
    time_limit : float
        OMPL time limit per query (s).
    seed : int
        Seed of every random choice (numpy and OMPL).
    memory : bool
        Run the memory benchmark (one subprocess per parameter set).
    optimum_level : int
        The dense grid of the path-quality references has 2^optimum_level points per
        axis (margin optimum; :mod:`fws_planner.bench.optimum`).
    maximin_level : int
        The same for the maximin reference (a binary search over connected components).
    world : bool
        Run the world benchmark (:mod:`fws_planner.bench.world`: coverage with solid walls
        and obstacles, the cost of the geometry, what the walls remove, A -> B in both
        worlds).
    world_depth : int or None
        FW depth of the world benchmark; None = the deepest of ``depths``.
    world_rounds : int
        Alternating rounds of the world benchmark's build-cost comparison.
    name : str
        Name of the run shown in the report (``full``, ``quick``, ``tiny``).
    """

    tables: tuple[str, ...] = ("table1", "table2", "table3")
    depths: tuple[int, ...] = (6, 7, 8)
    paper_depths: tuple[int, ...] | None = None
    repeats: int = 5
    slow_repeats: int = 1
    lp_max_points: int | None = None
    throughput_table: str = "table2"
    vector_configs: int = 100_000
    lp_configs: int = 300
    plan_table: str = "table2"
    plan_depth: int | None = None
    pairs: int = 20
    disconnected_pairs: int = 5
    time_limit: float = 1.0
    seed: int = 20240607
    memory: bool = True
    name: str = "full"
    optimum_level: int = 10
    maximin_level: int = 9
    world: bool = True
    world_depth: int | None = None
    world_rounds: int = 7

    @classmethod
    def full(cls) -> BenchConfig:
        """The full run: three tables, depths 6-8, every grid point solved by an LP."""
        return cls()

    @classmethod
    def quick(cls) -> BenchConfig:
        """``fws bench --quick``: table1 at depths 6 and 7, the paper test at 7 only, the
        LP grid on a random subset (extrapolated), OMPL limited to 0.3 s a query."""
        return cls(tables=("table1",), depths=(6, 7), paper_depths=(7,), repeats=3,
                   lp_max_points=1500, lp_configs=200, time_limit=0.3, name="quick",
                   optimum_level=9, maximin_level=8, world_rounds=3)

    @classmethod
    def tiny(cls) -> BenchConfig:
        """Smallest case (tests, doctests): seconds, not minutes."""
        return cls(tables=("table1",), depths=(3,), repeats=1, lp_max_points=40,
                   vector_configs=2000, lp_configs=5, plan_depth=5, pairs=2,
                   disconnected_pairs=1, time_limit=0.05, memory=False, name="tiny",
                   optimum_level=6, maximin_level=6, world_rounds=1)

    @property
    def deepest(self) -> int:
        """The deepest depth of the build benchmark (where the summary is taken)."""
        return max(self.depths)

    @property
    def planning_depth(self) -> int:
        """FW depth of the planning benchmark (``plan_depth``, else :attr:`deepest`)."""
        return self.plan_depth if self.plan_depth is not None else self.deepest

    @property
    def world_fw_depth(self) -> int:
        """FW depth of the world benchmark (``world_depth``, else :attr:`deepest`)."""
        return self.world_depth if self.world_depth is not None else self.deepest

    def runs_paper(self, depth: int) -> bool:
        """Whether the paper test runs at ``depth``."""
        return self.paper_depths is None or depth in self.paper_depths


def params_of(table: str, world: str = "paper",
              obstacles: Sequence[Obstacle] = ()) -> ClimberParams:
    """The parameters of a named set in one of the :data:`WORLDS`, set explicitly.

    Parameters
    ----------
    table : str
        ``table1``, ``table2`` or ``table3``.
    world : str
        ``paper``: the source paper's world (:meth:`ClimberParams.paper_world`: no walls,
        no obstacles), the world of every benchmark but :mod:`fws_planner.bench.world`;
        ``solid``: solid walls (the set's link radius) and ``obstacles``.
    obstacles : sequence of Obstacle
        ``solid`` only: obstacles in the set's frame (m).

    Returns
    -------
    ClimberParams
        The robot in that world.
    """
    p = ClimberParams.from_name(table)
    if world == "paper":
        if obstacles:
            raise ValueError("the paper's world has no obstacles")
        return p.paper_world()
    if world == "solid":
        return replace(p, solid_walls=True, obstacles=tuple(obstacles))
    raise ValueError(f"world must be one of {WORLDS}, not {world!r}")


def model_of(table: str, pose: int = 1, world: str = "paper",
             obstacles: Sequence[Obstacle] = ()) -> PlanarClimber:
    """The climber of a named parameter set, in the paper's world unless told otherwise.

    Parameters
    ----------
    table : str
        ``table1``, ``table2`` or ``table3``.
    pose : int
        Limb 2 pose (1 elbow-down, 2 elbow-up).
    world, obstacles :
        As in :func:`params_of`.

    Returns
    -------
    PlanarClimber
        The model the benchmarks run on.
    """
    return PlanarClimber(params_of(table, world, obstacles), pose=pose)


def example_obstacles() -> tuple[Obstacle, ...]:
    """The two obstacles of ``config/obstacles_example.yaml`` (a ledge and a pipe in Table
    2's gap; walls' frame = Table 2's stance frame, m)."""
    from fws_planner.core.obstacles import load_obstacles

    return load_obstacles(config_dir() / EXAMPLE_OBSTACLES)
