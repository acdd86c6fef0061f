"""Figures of design studies: the paper's Figure 9 as small multiples, and design charts.

* :func:`plot_small_multiples` - one body-space FW per design (the colours and the robot
  of :func:`fws_planner.viz.maps.plot_body_space`), each constraint obstacle labelled at a
  point inside it with the constraint that binds there (``actuator 1`` ...), as the
  paper labels its obstacles A, B and C.
* :func:`plot_design_chart` - for a sweep over two keys, a heat map of a measure
  (``feasible_fraction`` or ``vertical_reach``) over the two parameters, with the table1
  design marked.
* :func:`plot_measure_line` - for one key with many values, the measure against it.
* :func:`demo` - Figure 9 itself: table1, pose 1, both limbs elbow-down, i_nd = 0.411,
  0.499, 0.587, 0.675.

Example
-------
>>> doc = {"varied": ["a_nd", "i_nd"], "vary": {"a_nd": [0.4, 0.5], "i_nd": [0.5]},
...        "points": [{"values": {"a_nd": 0.5, "i_nd": 0.5}, "feasible_fraction": 0.6}]}
>>> xs, ys, Z = chart_matrix(doc, "feasible_fraction")
>>> Z.tolist()
[[nan, 0.6]]
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fws_planner.core.bodyspace import body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import build_force_workspace
from fws_planner.design import measures as design
from fws_planner.design.measures import CHART_MEASURES
from fws_planner.viz import palette
from fws_planner.viz.maps import legend_handles, plot_body_space

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fws_planner.core.tree import ForceWorkspace

#: Values of Figure 9 (the source paper): i_nd at a_nd = b_nd = 0.5, h = 0.
FIG9_I_ND = (0.411, 0.499, 0.587, 0.675)
#: Smallest obstacle labelled, as a fraction of the lens area.
LABEL_MIN_FRACTION = 0.004


def build_designs(base: ClimberParams, key: str, values: Sequence[float], pose: int = 1,
                  depth: int = 7) -> list[ForceWorkspace]:
    """One FW per value of ``key`` (other parameters from ``base``)."""
    return [build_force_workspace(PlanarClimber(design.apply_values(base, {key: v}), pose=pose),
                                  depth=depth) for v in values]


def label_obstacles(ax: Axes, fw: ForceWorkspace, elbow: str = "down",
                    resolution: float | None = None,
                    min_fraction: float = LABEL_MIN_FRACTION) -> list[design.ObstacleRegion]:
    """Write each obstacle's binding constraint at a point inside it; returns the regions."""
    p = fw.model.params
    res = resolution or (p.a + p.b) / 150
    bm = body_map(fw, resolution=res, elbow=elbow)
    lens = float(design.lens_mask(p, bm.x, bm.y).sum()) * res**2
    regions = [r for r in design.obstacle_regions(fw, bm) if r.area >= min_fraction * lens]
    for r in regions:
        ax.annotate(r.binding.replace("_", " "), xy=r.anchor, ha="center", va="center",
                    fontsize=7, color="k",
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": palette.LIMIT,
                          "alpha": 0.85, "lw": 0.6})
    return regions


def plot_small_multiples(fws: Sequence[ForceWorkspace], titles: Sequence[str], path: str | Path,
                         elbow: str = "down", ncols: int | None = None,
                         suptitle: str | None = None) -> Path:
    """Body-space FWs side by side (Figure 9 style), obstacles labelled; writes ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(fws)
    ncols = ncols or (n if n <= 4 else int(np.ceil(np.sqrt(n))))
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.7 * ncols, 3.5 * nrows + 0.7),
                             squeeze=False)
    for ax, fw, title in zip(axes.flat, fws, titles):
        plot_body_space(fw, ax, elbow=elbow, title=title)
        label_obstacles(ax, fw, elbow=elbow)
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_size(8)
        ax.yaxis.label.set_size(8)
        ax.title.set_size(9)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.legend(handles=legend_handles(), loc="lower center", ncol=4, frameon=False, fontsize=8)
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout(rect=(0, 0.09, 1, 0.95 if suptitle else 1))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres ``v`` (midpoints; half a step beyond the ends)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else v[0] * np.array([0.95,
                                                                                     1.05])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def chart_matrix(doc: Mapping[str, Any], measure: str) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """(x values, y values, Z (ny, nx)) of a two-key sweep document; NaN where missing."""
    kx, ky = doc["varied"][:2]
    xs = np.array(sorted(doc["vary"][kx]), dtype=float)
    ys = np.array(sorted(doc["vary"][ky]), dtype=float)
    Z = np.full((ys.size, xs.size), np.nan)
    for pt in doc["points"]:
        v = pt["values"]
        if kx in v and ky in v and measure in pt:
            i = np.searchsorted(ys, float(v[ky]))
            j = np.searchsorted(xs, float(v[kx]))
            if i < ys.size and j < xs.size and ys[i] == v[ky] and xs[j] == v[kx]:
                Z[i, j] = float(pt[measure])
    return xs, ys, Z


def plot_design_chart(doc: Mapping[str, Any], path: str | Path,
                      measure: str = "feasible_fraction",
                      mark: ClimberParams | None = None) -> Path:
    """Heat map of ``measure`` over the first two varied keys of a sweep document.

    The table1 design (or ``mark``) is drawn as a star where it lies inside the chart.
    """
    if measure not in CHART_MEASURES:
        raise ValueError(f"measure must be one of {tuple(CHART_MEASURES)}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kx, ky = doc["varied"][:2]
    xs, ys, Z = chart_matrix(doc, measure)
    fig, ax = plt.subplots(figsize=(6.6, 5.4))
    mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(Z), cmap="viridis",
                         shading="flat")
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label(CHART_MEASURES[measure])
    if Z.size <= 144:
        lo, hi = np.nanmin(Z) if np.isfinite(Z).any() else 0, np.nanmax(Z) if np.isfinite(
            Z).any() else 1
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                if np.isfinite(Z[i, j]):
                    light = (Z[i, j] - lo) > 0.6 * (hi - lo)
                    ax.text(x, y, f"{Z[i, j]:.2f}", ha="center", va="center", fontsize=6,
                            color="k" if light else "w")
    ref = mark or ClimberParams.from_name("table1")
    name = "table1" if mark is None else "design"
    mx, my = design.value_of(ref, kx), design.value_of(ref, ky)
    note = ""
    ex, ey = _edges(xs), _edges(ys)
    if min(ex) <= mx <= max(ex) and min(ey) <= my <= max(ey):
        ax.plot([mx], [my], marker="*", ms=22, mfc="none", mec=palette.REFERENCE, mew=1.8,
                ls="none", label=f"{name} ({kx} = {mx:.3g}, {ky} = {my:.3g})")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, frameon=False)
    else:
        note = f"\n({name} at {kx} = {mx:.3g}, {ky} = {my:.3g} lies outside the chart)"
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    src = doc.get("params_source") or "params"
    ax.set_title(f"Design chart: {measure}, {src} P = {doc.get('pose')}, depth "
                 f"{doc.get('depth')}{note}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_measure_line(doc: Mapping[str, Any], path: str | Path,
                      measure: str = "feasible_fraction") -> Path:
    """The measure against the one varied key of a sweep document."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    key = doc["varied"][0]
    pts = sorted((float(p["values"][key]), float(p[measure])) for p in doc["points"])
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    if pts:
        x, y = zip(*pts)
        ax.plot(x, y, "-o", ms=4)
    ref = design.value_of(ClimberParams.from_name("table1"), key)
    ax.axvline(ref, color=palette.REFERENCE, ls="--", label=f"table1 ({key} = {ref:.3g})")
    ax.legend(fontsize=8)
    ax.set_xlabel(key)
    ax.set_ylabel(CHART_MEASURES.get(measure, measure))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def demo(out_dir: Path) -> list[str]:
    """Figure 9 of the paper: table1, P = 1, both elbows down, i_nd = 0.411 ... 0.675.

    Writes ``out_dir/fig9_i_nd.png`` and returns lines to print (area and obstacles per
    design).
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    base = ClimberParams.from_name("table1")
    depth = 7
    fws = build_designs(base, "i_nd", FIG9_I_ND, pose=1, depth=depth)
    lines = [f"Figure 9: table1 (a_nd = b_nd = 0.5, h = 0), P = 1, left elbow down, "
             f"depth {depth}"]
    titles = []
    for v, fw in zip(FIG9_I_ND, fws):
        m = design.measure(fw)
        titles.append(f"i_nd = {v}" + ("  (table1)" if v == 0.499 else ""))
        obst = ", ".join(f"{k} {a * 1e4:.1f}" for k, a in m.obstacles.items() if a > 0)
        lines.append(f"  i_nd = {v:.3f}: feasible {m.feasible_area * 1e4:6.1f} cm^2 "
                     f"({m.feasible_fraction:.1%} of the lens), vertical reach "
                     f"{m.vertical_reach:.3f} m; obstacles (cm^2): {obst or 'none'}")
    path = plot_small_multiples(
        fws, titles, out_dir / "fig9_i_nd.png", elbow="down",
        suptitle="FW in body space as the torque limits grow (paper, Figure 9)")
    lines.append(f"wrote {path} in {time.perf_counter() - t0:.1f} s")
    return lines
