"""Figures of design studies: the paper's Figure 9 as small multiples, and design charts.

* :func:`plot_small_multiples` - one body-space FW per design (the colours and the robot
  of :func:`fws_planner.viz.maps.plot_body_space`), each constraint obstacle labelled at a
  point inside it with the constraint that binds there (``actuator 1`` ...), as the
  paper labels its obstacles A, B and C.
* :func:`plot_design_chart` - for a sweep over two keys, a heat map of a measure
  (``feasible_fraction`` or ``vertical_reach``) over the two parameters, with the table1
  design marked.
* :func:`plot_measure_line` - for one key with many values, the measure against it.
* :func:`figure9`, :func:`demo` - Figure 9 itself: table1, pose 1, both limbs
  elbow-down, i_nd = 0.411, 0.499, 0.587, 0.675, in the paper's world (walls not solid)
  (the demo of :mod:`fws_planner.viz.world_figures` draws the same designs with solid
  walls).

Example
-------
>>> doc = {"varied": ["a_nd", "i_nd"], "vary": {"a_nd": [0.4, 0.5], "i_nd": [0.5]},
...        "points": [{"values": {"a_nd": 0.5, "i_nd": 0.5}, "feasible_fraction": 0.6}]}
>>> xs, ys, Z = chart_matrix(doc, "feasible_fraction")
>>> Z.tolist()
[[nan, 0.6]]
"""

from __future__ import annotations

import textwrap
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
from fws_planner.viz.captions import world_caption
from fws_planner.viz.figure_file import save_figure
from fws_planner.viz.maps import legend_handles, plot_body_space

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fws_planner.core.tree import ForceWorkspace

#: Values of Figure 9 (the source paper): i_nd at a_nd = b_nd = 0.5, h = 0.
FIG9_I_ND = (0.411, 0.499, 0.587, 0.675)
#: Smallest obstacle labelled, as a fraction of the lens area.
LABEL_MIN_FRACTION = 0.004
#: Proven feasible and the bracket above it: the body-space colours of free and mixed.
PROVEN, BAND = palette.CATEGORY_COLOURS[2], palette.CATEGORY_COLOURS[3]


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
                         suptitle: str | None = None,
                         brackets: Sequence[tuple[float, float, float]] | None = None,
                         key: str | None = None) -> Path:
    """Body-space FWs side by side (Figure 9 style), obstacles labelled; writes ``path``.

    With ``brackets`` ((value of ``key``, proven feasible area, upper bound) per design,
    m^2) a strip below the panels draws each design's feasible area as its bracket: the
    proven area and, as an error bar, up to proven + unresolved. The title ends with the
    world of the designs (:func:`~fws_planner.viz.captions.world_caption`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(fws)
    ncols = ncols or (n if n <= 4 else int(np.ceil(np.sqrt(n))))
    nrows = int(np.ceil(n / ncols))
    extra = 1.9 if brackets else 0.0
    width, height = 2.7 * max(ncols, 2), 3.5 * nrows + 0.7 + extra
    fig = plt.figure(figsize=(width, height))
    ratios = [3.5] * nrows + ([extra] if brackets else [])
    gs = fig.add_gridspec(len(ratios), ncols, height_ratios=ratios)
    axes = [fig.add_subplot(gs[i // ncols, i % ncols]) for i in range(nrows * ncols)]
    for ax, fw, title in zip(axes, fws, titles):
        plot_body_space(fw, ax, elbow=elbow, title=title)
        label_obstacles(ax, fw, elbow=elbow)
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_size(8)
        ax.yaxis.label.set_size(8)
        ax.title.set_size(9)
    for ax in axes[n:]:
        ax.axis("off")
    if brackets:
        plot_area_brackets(fig.add_subplot(gs[nrows, :]), brackets, key or "design")
    handles = legend_handles(fws)
    ncol = 4 if width >= 8 else 3
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False, fontsize=8)
    world = world_caption(fws[0].model.params) if fws else ""
    text = f"{suptitle} ({world})" if suptitle else world
    lines = textwrap.wrap(text, int(width * 11))  # about 11 characters per inch at 10 pt
    fig.suptitle("\n".join(lines), fontsize=10)
    rows = -(-len(handles) // ncol)  # legend rows, 0.2 in each
    fig.tight_layout(rect=(0, (0.2 * rows + 0.15) / height, 1,
                           1 - (0.2 * len(lines) + 0.1) / height))
    save_figure(fig, path, dpi=130)
    return path


def plot_area_brackets(ax: Axes, brackets: Sequence[tuple[float, float, float]], key: str,
                       truth: Sequence[float] | None = None) -> None:
    """Feasible area (cm^2) per design value: the proven area with an error bar up to the
    upper bound (proven + unresolved), and the truth where given."""
    x = np.array([b[0] for b in brackets], dtype=float)
    lo = np.array([b[1] for b in brackets]) * 1e4
    hi = np.array([b[2] for b in brackets]) * 1e4
    ax.errorbar(x, lo, yerr=[np.zeros_like(lo), hi - lo], fmt="o", color=PROVEN, mec="k",
                ecolor=BAND, elinewidth=6, capsize=0, ms=5,
                label="proven feasible (bar: up to proven + unresolved)")
    if truth is not None:
        ax.plot(x, np.asarray(truth) * 1e4, "k_", ms=14, mew=1.5, label="truth (dense)")
    for xi, a, b in zip(x, lo, hi):
        ax.annotate(f"{a:.0f}-{b:.0f}", (xi, b), textcoords="offset points", xytext=(0, 3),
                    ha="center", fontsize=7)
    ax.set_xlabel(key, fontsize=8)
    ax.set_ylabel("feasible area (cm^2)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", frameon=False)
    pad = 0.06 * (x.max() - x.min() if x.size > 1 else 1.0)
    ax.set_xlim(x.min() - pad, x.max() + pad)
    ax.set_ylim(0, hi.max() * 1.25 if hi.size else 1)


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


#: Lower and upper bound of a bracketed chart measure in a sweep point.
BRACKETS = {"feasible_fraction": "feasible_fraction_bounds",
            "feasible_area": "feasible_area_bounds"}


def _bounds_matrix(doc: Mapping[str, Any], measure: str) -> np.ndarray | None:
    """Upper bounds (ny, nx) of a bracketed measure, from the points' bounds or, in older
    files, from ``unresolved_area``; None for a measure without a bracket."""
    if measure not in BRACKETS:
        return None
    kx, ky = doc["varied"][:2]
    upper = {"varied": [kx, ky], "vary": doc["vary"], "points": []}
    for pt in doc["points"]:
        if BRACKETS[measure] in pt:
            hi = pt[BRACKETS[measure]][1]
        elif "unresolved_area" in pt and "feasible_area" in pt:
            add = pt["unresolved_area"]
            if measure == "feasible_fraction":
                add = add / pt["reachable_area"] if pt.get("reachable_area") else np.nan
            hi = pt[measure] + add
        else:
            continue
        upper["points"].append({"values": pt["values"], "upper": hi})
    return chart_matrix(upper, "upper")[2]


def plot_design_chart(doc: Mapping[str, Any], path: str | Path,
                      measure: str = "feasible_fraction",
                      mark: ClimberParams | None = None) -> Path:
    """Heat map of ``measure`` over the first two varied keys of a sweep document.

    For a bracketed measure (``feasible_fraction``, ``feasible_area``) the heat map is the
    proven lower bound, each cell reads ``lower-upper``, and a second panel maps the
    bracket's width (upper - lower). The table1 design (or ``mark``) is drawn as a star
    where it lies inside the chart.
    """
    if measure not in CHART_MEASURES:
        raise ValueError(f"measure must be one of {tuple(CHART_MEASURES)}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kx, ky = doc["varied"][:2]
    xs, ys, Z = chart_matrix(doc, measure)
    U = _bounds_matrix(doc, measure)
    fig, axes = plt.subplots(1, 2 if U is not None else 1, squeeze=False,
                             figsize=(11.8 if U is not None else 6.6, 5.4))
    ax = axes[0, 0]
    mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(Z), cmap="viridis",
                         shading="flat")
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label(CHART_MEASURES[measure] + (" (proven)" if U is not None else ""))
    if Z.size <= 144:
        _cell_text(ax, xs, ys, Z, U)
    note = _mark(ax, doc, mark, kx, ky, xs, ys)
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    src = doc.get("params_source") or "params"
    ax.set_title(f"Design chart: {measure}, {src} P = {doc.get('pose')}, depth "
                 f"{doc.get('depth')}{note}", fontsize=9)
    if U is not None:
        bx = axes[0, 1]
        width = np.ma.masked_invalid(U - Z)
        m2 = bx.pcolormesh(_edges(xs), _edges(ys), width, cmap="Oranges", shading="flat")
        fig.colorbar(m2, ax=bx).set_label("bracket width: unresolved (upper - proven)")
        bx.set_xlabel(kx)
        bx.set_ylabel(ky)
        bx.set_title(f"the truth lies in [proven, proven + unresolved] (depth "
                     f"{doc.get('depth')})", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    return path


def _cell_text(ax: Axes, xs: np.ndarray, ys: np.ndarray, Z: np.ndarray,
               U: np.ndarray | None) -> None:
    """Each cell's value (``lower-upper`` with a bracket), light or dark by the colour."""
    finite = np.isfinite(Z)
    lo, hi = (np.nanmin(Z), np.nanmax(Z)) if finite.any() else (0.0, 1.0)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if not finite[i, j]:
                continue
            light = (Z[i, j] - lo) > 0.6 * (hi - lo)
            text = f"{Z[i, j]:.2f}"
            if U is not None and np.isfinite(U[i, j]):
                text += f"\n-{U[i, j]:.2f}"
            ax.text(x, y, text, ha="center", va="center", fontsize=5.5,
                    color="k" if light else "w")


def _mark(ax: Axes, doc: Mapping[str, Any], mark: ClimberParams | None, kx: str, ky: str,
          xs: np.ndarray, ys: np.ndarray) -> str:
    """Star the reference design if it lies in the chart; else a note for the title."""
    ref = mark or ClimberParams.from_name("table1")
    name = "table1" if mark is None else "design"
    mx, my = design.value_of(ref, kx), design.value_of(ref, ky)
    ex, ey = _edges(xs), _edges(ys)
    if min(ex) <= mx <= max(ex) and min(ey) <= my <= max(ey):
        ax.plot([mx], [my], marker="*", ms=22, mfc="none", mec=palette.REFERENCE, mew=1.8,
                ls="none", label=f"{name} ({kx} = {mx:.3g}, {ky} = {my:.3g})")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, frameon=False)
        return ""
    return f"\n({name} at {kx} = {mx:.3g}, {ky} = {my:.3g} lies outside the chart)"


def plot_measure_line(doc: Mapping[str, Any], path: str | Path,
                      measure: str = "feasible_fraction") -> Path:
    """The measure against the one varied key of a sweep document; a bracketed measure is
    drawn as its proven value with a band up to its upper bound."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    key = doc["varied"][0]
    pts = sorted((float(p["values"][key]), float(p[measure]),
                  float(p[BRACKETS[measure]][1]) if measure in BRACKETS
                  and BRACKETS[measure] in p else np.nan) for p in doc["points"])
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    if pts:
        x, y, hi = (np.array(v) for v in zip(*pts))
        ax.plot(x, y, "-o", ms=4, label="proven" if np.isfinite(hi).any() else None)
        if np.isfinite(hi).any():
            ax.fill_between(x, y, hi, color=BAND, alpha=0.8,
                            label="bracket: up to proven + unresolved")
    ref = design.value_of(ClimberParams.from_name("table1"), key)
    ax.axvline(ref, color=palette.REFERENCE, ls="--", label=f"table1 ({key} = {ref:.3g})")
    ax.legend(fontsize=8)
    ax.set_xlabel(key)
    ax.set_ylabel(CHART_MEASURES.get(measure, measure))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    return path


def bracket_by_depth(tables: Sequence[str] = ("table1", "table2", "table3"),
                     depths: Sequence[int] = (5, 6, 7, 8, 9)) -> list[dict[str, Any]]:
    """Per table and depth: proven feasible area, upper bound and the truth on the same
    body-space raster (m^2; elbow down, raster L/150), for :func:`plot_bracket_by_depth`."""
    out = []
    for table in tables:
        model = PlanarClimber(ClimberParams.from_name(table))
        res = design.default_resolution(model.params)
        truth = None
        for depth in depths:
            fw = build_force_workspace(model, depth=depth)
            bm = body_map(fw, resolution=res)
            m = design.measure(fw, resolution=res, bm=bm)
            if truth is None:
                truth = design.true_feasible_area(model, bm)
            lo, hi = m.feasible_area_bounds
            out.append({"table": table, "depth": depth, "feasible_area": lo, "upper": hi,
                        "true_area": truth})
    return out


def plot_bracket_by_depth(rows: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """The bracket [proven, proven + unresolved] of the feasible area narrowing with the
    depth, one panel per table, with the truth on the same raster."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tables = list(dict.fromkeys(r["table"] for r in rows))
    fig, axes = plt.subplots(1, len(tables), figsize=(3.6 * len(tables), 3.4), squeeze=False)
    for ax, table in zip(axes[0], tables):
        sel = [r for r in rows if r["table"] == table]
        d = np.array([r["depth"] for r in sel])
        lo = np.array([r["feasible_area"] for r in sel]) * 1e4
        hi = np.array([r["upper"] for r in sel]) * 1e4
        ax.fill_between(d, lo, hi, color=BAND, alpha=0.9, label="bracket (unresolved)")
        ax.plot(d, lo, "-o", color="k", mfc=PROVEN, ms=4, lw=1, label="proven feasible")
        ax.plot(d, hi, "-", color="k", lw=0.6)
        ax.axhline(sel[0]["true_area"] * 1e4, color="k", ls="--", lw=1, label="truth")
        for di, a, b in zip(d, lo, hi):
            ax.annotate(f"{(b - a) / a:.0%}", (di, b), textcoords="offset points",
                        xytext=(0, 3), ha="center", fontsize=7)
        ax.set_title(f"{table}, P = 1, elbow down", fontsize=9)
        ax.set_xlabel("depth", fontsize=8)
        ax.set_ylabel("feasible body-space area (cm^2)", fontsize=8)
        ax.set_xticks(d)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.suptitle("Design areas with bounds: the bracket narrows with depth (percent: "
                 "unresolved / proven)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    return path


def figure9(base: ClimberParams, out_dir: Path, suffix: str = "",
            what: str = "paper, Figure 9", depth: int = 7) -> list[str]:
    """The designs of Figure 9 (``base`` with i_nd = 0.411 ... 0.675, P = 1, both elbows
    down) as small multiples in ``out_dir/fig9_i_nd<suffix>.png``, titled with ``what``
    and the world of ``base``; returns lines to print (area and obstacles per design).
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    fws = build_designs(base, "i_nd", FIG9_I_ND, pose=1, depth=depth)
    lines = [f"Figure 9 ({world_caption(base)}): table1 (a_nd = b_nd = 0.5, h = 0), P = 1, "
             f"left elbow down, depth {depth}"]
    titles = []
    brackets = []
    for v, fw in zip(FIG9_I_ND, fws):
        m = design.measure(fw)
        titles.append(f"i_nd = {v}" + ("  (table1)" if v == 0.499 else ""))
        brackets.append((v, *m.feasible_area_bounds))
        obst = ", ".join(f"{k} {a * 1e4:.1f}" for k, a in m.obstacles.items() if a > 0)
        lines.append(f"  i_nd = {v:.3f}: feasible {m.feasible_area * 1e4:6.1f} cm^2 "
                     f"(at most {m.feasible_area_bounds[1] * 1e4:6.1f}; "
                     f"{m.feasible_fraction:.1%} of the lens), vertical reach "
                     f"{m.vertical_reach:.3f} m; obstacles (cm^2): {obst or 'none'}")
    path = plot_small_multiples(
        fws, titles, out_dir / f"fig9_i_nd{suffix}.png", elbow="down",
        suptitle=f"FW in body space as the torque limits grow ({what})",
        brackets=brackets, key="i_nd")
    lines.append(f"wrote {path} in {time.perf_counter() - t0:.1f} s")
    return lines


def demo(out_dir: Path) -> list[str]:
    """Figure 9 of the paper in the paper's world (walls not solid): table1, P = 1, both
    elbows down, i_nd = 0.411 ... 0.675.

    Writes ``out_dir/fig9_i_nd.png`` and returns lines to print (area and obstacles per
    design); the same designs with solid walls are
    :func:`fws_planner.viz.world_figures.demo`'s.
    """
    return figure9(ClimberParams.from_name("table1").paper_world(), out_dir)
