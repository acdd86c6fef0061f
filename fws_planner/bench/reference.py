"""The dense reference: a uniform grid finer than the finest cells, its labels and its
connected components, and the accuracy of tree or grid labels measured against it.

The reference label of a point is :func:`fws_planner.core.margin.feasible` (reach, joint
ranges, d* > 0); the grid has :data:`REFERENCE_FACTOR` points per finest cell and axis.

Examples
--------
>>> from fws_planner.bench.config import model_of
>>> ref = reference_grid(model_of("table1"), 2)
>>> ref.per_axis, ref.points.shape, bool(ref.feasible.any())
(16, (256, 2), True)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core import margin
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED
from fws_planner.core.tree import linear_index
from fws_planner.planning.graph import grid_components

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.tree import ForceWorkspace

#: The reference grid has this many points per finest cell and axis.
REFERENCE_FACTOR = 4
#: Reference points evaluated per numpy call (bounds the memory of the closed form).
CHUNK = 1 << 17


def grid_points(model: PlanarClimber, per_axis: int) -> np.ndarray:
    """Centres of a uniform grid of ``per_axis`` cells per axis over the model's box.

    Parameters
    ----------
    model : PlanarClimber
        Any model with ``lower``, ``upper`` (rad) and ``dim``.
    per_axis : int
        Cells per axis.

    Returns
    -------
    numpy.ndarray
        (per_axis^n, n) configurations (rad), row-major: the index of a point is its
        integer coordinates read as digits in base ``per_axis``.
    """
    axes = [model.lower[j] + (np.arange(per_axis) + 0.5) * (model.upper[j] - model.lower[j])
            / per_axis for j in range(model.dim)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack(mesh, axis=-1).reshape(-1, model.dim)


def grid_keys(model: PlanarClimber, q: np.ndarray, per_axis: int) -> np.ndarray:
    """Row-major index (as in :func:`grid_points`) of the grid cell containing each q (rad)."""
    idx = np.floor((q - model.lower) / (model.upper - model.lower) * per_axis).astype(np.int64)
    return linear_index(np.clip(idx, 0, per_axis - 1), per_axis)


def feasible_chunked(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """:func:`margin.feasible` at q (M, n) (rad) in chunks of :data:`CHUNK` points (bounded
    memory)."""
    out = np.empty(q.shape[0], dtype=bool)
    for s in range(0, q.shape[0], CHUNK):
        out[s:s + CHUNK] = margin.feasible(model, q[s:s + CHUNK])
    return out


@dataclass(frozen=True)
class Reference:
    """Dense reference labels.

    Attributes
    ----------
    per_axis : int
        Points per axis.
    points : numpy.ndarray
        (M, n) grid points (rad), as :func:`grid_points`.
    feasible : numpy.ndarray
        (M,) reference labels.
    point_area : float
        C-space area per point (rad^n).
    """

    per_axis: int
    points: np.ndarray
    feasible: np.ndarray
    point_area: float


def reference_grid(model: PlanarClimber, depth: int, factor: int = REFERENCE_FACTOR) -> Reference:
    """Reference grid ``factor`` times finer than the finest cells of ``depth``."""
    per_axis = factor * (1 << depth)
    pts = grid_points(model, per_axis)
    area = float(np.prod(model.upper - model.lower)) / pts.shape[0]
    return Reference(per_axis, pts, feasible_chunked(model, pts), area)


def reference_components(model: PlanarClimber, ref: Reference) -> np.ndarray:
    """Connected components of the feasible reference points, (M,) like ``ref``: the
    benchmark's ground truth of which start/goal pairs have a feasible connection (by
    :func:`fws_planner.planning.graph.grid_components` on the dense grid, not the FW's own
    leaf components, which the planner under test answers from)."""
    shape = (ref.per_axis,) * model.dim
    return grid_components(ref.feasible.reshape(shape), model.periodic).reshape(-1)


@dataclass(frozen=True)
class Accuracy:
    """Labels against the reference (see :class:`fws_planner.bench.results.BuildRow`).

    Attributes
    ----------
    misclassified_area : float
        Area (rad^2) of reference points labelled the wrong way (mixed cells excluded).
    unresolved_area : float
        Area (rad^2) of reference points in mixed cells.
    false_feasible_cells : int
        Cells labelled feasible containing an infeasible reference point.
    uniform_mixed_area : float
        Area (rad^2) of mixed cells whose reference points all carry one label.
    coverage : float or None
        Tree only: feasible reference points in feasible leaves / feasible reference
        points, the share of the true feasible area the labels prove.
    coverage_bound : float or None
        Tree only: the coverage a perfect test would reach on the same leaves (mixed
        leaves feasible at every point of a dense per-leaf check counted as feasible).
    coverage_bound_points : float or None
        Tree only: the same bound when a mixed leaf counts as feasible as soon as its
        reference points are (:data:`REFERENCE_FACTOR`^n per finest leaf). Looser than
        ``coverage_bound``: it also counts leaves with an infeasible corner between the
        reference points, which no sound test may label feasible; kept to compare with
        bounds measured that way.
    decidable_mixed_area : float or None
        Tree only: area (rad^2) of mixed leaves that one label fits at every point of a
        dense per-leaf check (:data:`DENSE_CHECK` points per axis, faces and corners
        included): what a sound test could still decide. ``uniform_mixed_area`` uses the
        reference grid's points only, and counts leaves whose infeasible corner it misses.
    false_infeasible_cells : int
        Cells labelled infeasible containing a feasible reference point.
    """

    misclassified_area: float
    unresolved_area: float
    false_feasible_cells: int
    uniform_mixed_area: float
    coverage: float | None = None
    coverage_bound: float | None = None
    decidable_mixed_area: float | None = None
    coverage_bound_points: float | None = None
    false_infeasible_cells: int = 0


#: Points per axis of the dense per-leaf check of mixed leaves (faces and corners included).
DENSE_CHECK = 17


def _mixed_counts(cell_of_point: np.ndarray, label_of_cell: np.ndarray,
                  ref: Reference) -> tuple[np.ndarray, np.ndarray]:
    """Per cell: its feasible reference points and all its reference points, counted in
    mixed cells only (zeros elsewhere)."""
    mixed = label_of_cell[cell_of_point] == MIXED
    n_cells = label_of_cell.shape[0]
    n_feas = np.bincount(cell_of_point[mixed], weights=ref.feasible[mixed], minlength=n_cells)
    return n_feas, np.bincount(cell_of_point[mixed], minlength=n_cells)


def _accuracy(cell_of_point: np.ndarray, label_of_cell: np.ndarray, ref: Reference,
              counts: tuple[np.ndarray, np.ndarray] | None = None) -> Accuracy:
    lab = label_of_cell[cell_of_point]
    wrong = ((lab == FEASIBLE) & ~ref.feasible) | ((lab == INFEASIBLE) & ref.feasible)
    false_feas = np.unique(cell_of_point[(lab == FEASIBLE) & ~ref.feasible]).size
    false_infeas = np.unique(cell_of_point[(lab == INFEASIBLE) & ref.feasible]).size
    mixed = lab == MIXED
    n_feas, n_all = counts if counts is not None else _mixed_counts(cell_of_point,
                                                                     label_of_cell, ref)
    uniform = (n_all > 0) & ((n_feas == 0) | (n_feas == n_all))
    return Accuracy(float(wrong.sum()) * ref.point_area,
                    float(mixed.sum()) * ref.point_area, int(false_feas),
                    float(n_all[uniform].sum()) * ref.point_area,
                    false_infeasible_cells=int(false_infeas))


def dense_reduce(fw: ForceWorkspace, rows: np.ndarray, codes: Callable[[np.ndarray], np.ndarray],
                 per_axis: int = DENSE_CHECK) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A dense check of the leaves ``rows``: ``codes`` at a grid of ``per_axis`` points per
    axis over each closed box, reduced per leaf.

    Parameters
    ----------
    fw : ForceWorkspace
        The leaves' FW.
    rows : numpy.ndarray
        Leaf indices (K,).
    codes : callable
        ``codes(q)`` for q (B, P, n) (rad): (B, P) non-negative ints, 0 where feasible,
        otherwise bit flags of what is violated.
    per_axis : int
        Points per axis and leaf (faces and corners included).

    Returns
    -------
    tuple of numpy.ndarray
        (K,) each: every point feasible, no point feasible, the bitwise or of the codes.
    """
    u = np.linspace(0.0, 1.0, per_axis)
    frac = np.stack(np.meshgrid(*[u] * fw.model.dim, indexing="ij"), axis=-1)
    frac = frac.reshape(-1, fw.model.dim)
    all_f = np.zeros(rows.size, dtype=bool)
    all_i = np.zeros(rows.size, dtype=bool)
    seen = np.zeros(rows.size, dtype=np.int64)
    lo, hi = fw.lo[rows], fw.hi[rows]
    batch = max(1, CHUNK // frac.shape[0])
    for s in range(0, rows.size, batch):
        q = lo[s:s + batch, None, :] + frac[None] * (hi - lo)[s:s + batch, None, :]
        c = np.asarray(codes(q), dtype=np.int64)
        all_f[s:s + batch] = (c == 0).all(axis=1)
        all_i[s:s + batch] = (c != 0).all(axis=1)
        seen[s:s + batch] = np.bitwise_or.reduce(c, axis=1)
    return all_f, all_i, seen


def dense_uniform(fw: ForceWorkspace, rows: np.ndarray,
                  per_axis: int = DENSE_CHECK) -> tuple[np.ndarray, np.ndarray]:
    """Which leaves ``rows`` are feasible / infeasible at every point of a dense check: a
    grid of ``per_axis`` points per axis over each closed box (label
    :func:`margin.feasible`). Two (len(rows),) bools."""
    all_f, all_i, _ = dense_reduce(
        fw, rows, lambda q: ~margin.feasible(fw.model, q), per_axis)
    return all_f, all_i


def tree_accuracy(fw: ForceWorkspace, ref: Reference,
                  dense: tuple[np.ndarray, np.ndarray] | None = None) -> Accuracy:
    """Accuracy of an FW's leaf labels against the reference, with its coverage of the true
    feasible area and the mixed area a sound test could still decide.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW.
    ref : Reference
        Its dense reference.
    dense : tuple of numpy.ndarray, optional
        The dense check of the mixed leaves (in leaf order), every point feasible and no
        point feasible, as :func:`dense_uniform` (which runs if not given) returns them;
        given where the truth is not :func:`margin.feasible` (the world benchmark).

    Returns
    -------
    Accuracy
        Every measure, coverage and bounds included.
    """
    leaf = np.concatenate([fw.locate(ref.points[s:s + CHUNK])
                           for s in range(0, ref.points.shape[0], CHUNK)])
    n_feas, n_all = _mixed_counts(leaf, fw.label, ref)
    acc = _accuracy(leaf, fw.label, ref, (n_feas, n_all))
    total = int(ref.feasible.sum())
    proven = int((ref.feasible & (fw.label[leaf] == FEASIBLE)).sum())
    mixed = np.nonzero(fw.label == MIXED)[0]
    all_f, all_i = dense if dense is not None else dense_uniform(fw, mixed)
    vol = np.prod(fw.side(fw.level[mixed]), axis=-1)
    in_f = np.zeros(fw.n_leaves, dtype=bool)
    in_f[mixed[all_f]] = True
    more = int((ref.feasible & in_f[leaf]).sum())
    by_points = mixed[n_feas[mixed] == n_all[mixed]]
    more_points = int(n_feas[by_points].sum())
    return replace(acc, coverage=proven / total if total else None,
                   coverage_bound=(proven + more) / total if total else None,
                   decidable_mixed_area=float(vol[all_f | all_i].sum()),
                   coverage_bound_points=(proven + more_points) / total if total else None)


def grid_accuracy(model: PlanarClimber, per_axis: int, feasible: np.ndarray,
                  ref: Reference) -> Accuracy:
    """Accuracy of grid labels (each of the ``per_axis``^n grid cells labelled by its
    centre point, ``feasible`` in :func:`grid_points` order)."""
    labels = np.where(feasible, FEASIBLE, INFEASIBLE).astype(np.int8)
    return _accuracy(grid_keys(model, ref.points, per_axis), labels, ref)
