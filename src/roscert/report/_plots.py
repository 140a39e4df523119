"""Trajectory/envelope and position-vs-time plots (matplotlib, Agg, PNG bytes).

Drawing only: every number drawn was computed elsewhere (``verify`` for boxes, ``sim`` for
trajectories) and arrives as the plain types of :mod:`roscert.report._model`. The figure is made
with ``matplotlib.figure.Figure`` and the Agg canvas directly, so no global pyplot state is touched
and the PNG is exactly ``width × height`` pixels.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

from roscert.errors import InputError
from roscert.report._density import PositionDensity
from roscert.report._format import fmt_interval
from roscert.report._model import Interval, Number, NumberRow, PlotBox, Polyline, as_float

_STYLE: dict[str, dict[str, Any]] = {
    "nominal": {"color": "#212121", "lw": 2.0, "alpha": 1.0, "zorder": 5, "label": "nominal run"},
    "adversarial": {"color": "#ef6c00", "lw": 0.8, "alpha": 0.55, "zorder": 3,
                    "label": "adversarial runs"},
    "random": {"color": "#78909c", "lw": 0.6, "alpha": 0.45, "zorder": 2, "label": "random runs"},
    "run": {"color": "#1565c0", "lw": 1.4, "alpha": 0.9, "zorder": 4, "label": "run"},
    "counterexample": {"color": "#c62828", "lw": 2.0, "alpha": 1.0, "zorder": 6,
                       "label": "counterexample"},
}
_INSTANT_COLOURS = {"rest": "#2e7d32", "mt3": "#d81b60"}
_OTHER_COLOURS = ("#6a1b9a", "#00838f", "#5d4037", "#283593")


def _mpl(text: str) -> str:
    """User text for matplotlib: ``$`` would start mathtext, so it is escaped."""
    return text.replace("$", r"\$")


def _check_size(width: int, height: int, dpi: int) -> None:
    for name, value, lo in (("width", width, 200), ("height", height, 150), ("dpi", dpi, 50)):
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= 8000:
            raise InputError(f"{name} must be an integer in [{lo}, 8000], got {value!r}",
                             field=name, allowed=f"integer in [{lo}, 8000] (pixels)")


def _new_figure(width: int, height: int, dpi: int) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _legend_below(fig: Any, ax: Any, extra: Sequence[tuple[Any, str]] = ()) -> int:
    """Draw ``ax``'s legend (plus ``extra`` ``(handle, label)`` proxies) below the axes (so it
    never hides a curve, e.g. near a wall), three (or two) entries a row; the number of legend rows (the
    caller leaves that much bottom margin)."""
    handles, labels = ax.get_legend_handles_labels()
    handles += [h for h, _ in extra]
    labels += [lab for _, lab in extra]
    if not handles:
        return 0
    # three columns fit entries of up to ~45 characters at 1,000 px; longer ones take two
    cols = min(3 if max(len(t) for t in labels) <= 45 else 2, len(labels))
    fig.legend(handles, labels, loc="lower center", ncol=cols, fontsize=8, frameon=False)
    return (len(labels) + cols - 1) // cols


def _png(fig: Any, dpi: int) -> bytes:
    buf = io.BytesIO()
    # no bbox_inches="tight": the image keeps exactly the requested pixel size
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def _draw_polylines(ax: Any, polylines: Sequence[Polyline]) -> None:
    labelled: set[str] = set()
    for p in polylines:
        if not p.points:
            continue
        st = _STYLE[p.kind]
        label = p.name or st["label"]
        # one legend entry per kind (campaigns draw hundreds of runs), unless a run is named
        if p.name or p.kind not in labelled:
            labelled.add(p.kind)
        else:
            label = "_nolegend_"
        xs, ys = zip(*p.points, strict=True)
        ax.plot(xs, ys, color=st["color"], lw=st["lw"], alpha=st["alpha"], zorder=st["zorder"],
                label=_mpl(label))


def _box_colour(box: PlotBox, index: int) -> str:
    return _INSTANT_COLOURS.get(box.instant, _OTHER_COLOURS[index % len(_OTHER_COLOURS)])


# Boxes are outlines only (no fill can hide another box or the runs beneath), each instant with
# its own colour and dash pattern; rest and mt3 share three faces to within millimetres, so mt3's
# dashes are drawn over rest's solid line, and the detail panel shows the corner where they part.
_INSTANT_STYLE: dict[str, tuple[Any, float, int]] = {
    "rest": ("-", 2.4, 8), "mt3": ((0, (5, 3)), 1.6, 9)}
_OTHER_STYLE: tuple[Any, float, int] = ((0, (1, 2)), 1.6, 9)
_PAPER_STYLE = {"edgecolor": "#616161", "lw": 1.4, "ls": (0, (8, 3, 2, 3)), "zorder": 8}


def _box_legend(box: PlotBox) -> str:
    frame = "target frame X′,Y′" if box.frame == "target" else "world x,y"
    who = f"; {box.source}" if box.source else ""
    name = box.name or "box"
    when = "" if box.instant in name else f" at {box.instant}"
    return _mpl(f"{name}{when} [{box.label}] ({frame}{who})")


def _draw_boxes(ax: Any, boxes: Sequence[PlotBox], paper_box: PlotBox | None,
                legend: bool) -> list[tuple[float, float]]:
    from matplotlib.patches import Polygon

    corners_all: list[tuple[float, float]] = []
    for i, box in enumerate(boxes):
        c = box.corners()
        corners_all += c
        ls, lw, z = _INSTANT_STYLE.get(box.instant, _OTHER_STYLE)
        ax.add_patch(Polygon(c, closed=True, fill=False, edgecolor=_box_colour(box, i), lw=lw,
                             ls=ls, zorder=z, gid=f"box:{i}",
                             label=_box_legend(box) if legend else "_nolegend_"))
    if paper_box is not None:
        c = paper_box.corners()
        corners_all += c
        ax.add_patch(Polygon(c, closed=True, fill=False, gid="box:paper", **_PAPER_STYLE,
                             label=_box_legend(paper_box) if legend else "_nolegend_"))
    return corners_all


def _draw_densities(ax: Any, densities: Sequence[PositionDensity]) -> list[tuple[Any, str]]:
    """Shade each density on ``ax``; legend proxies ``(patch, text)`` for them."""
    import numpy as np
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Patch

    proxies = []
    for i, d in enumerate(densities):
        if not d.counts.any():
            continue
        xs, ys = d.cell_corners()
        cmap = _DENSITY_MAPS[i % len(_DENSITY_MAPS)]
        # log scale: the few runs at the faces matter as much as the crowd in the middle
        ax.pcolormesh(xs, ys, np.ma.masked_equal(d.counts, 0), cmap=cmap, shading="flat",
                      norm=LogNorm(vmin=1, vmax=max(2, int(d.counts.max()))), alpha=0.85,
                      zorder=1.5, rasterized=True, gid=f"density:{i}")
        out = f", {d.outside} outside the shaded area" if d.outside else ""
        proxies.append((Patch(color=_DENSITY_SWATCH[cmap], alpha=0.85),
                        _mpl(f"{d.name} (darker: more runs{out})")))
    return proxies


_DENSITY_MAPS = ("Purples", "Greys")
_DENSITY_SWATCH = {"Purples": "#6a51a3", "Greys": "#636363"}


def _detail_window(boxes: Sequence[PlotBox]) -> tuple[float, float, float, float] | None:
    """``(x0, x1, y0, y1)`` around the corner where the ``boxes`` differ most (their outlines
    nearly coincide elsewhere), or ``None`` with fewer than two boxes or identical ones."""
    if len(boxes) < 2:
        return None
    corners = [b.corners() for b in boxes]
    best, spread = 0, 0.0
    for k in range(4):
        pts = [c[k] for c in corners]
        d = max(math.dist(p, q) for p in pts for q in pts)
        if d > spread:
            best, spread = k, d
    if spread <= 0:
        return None
    pts = [c[best] for c in corners]
    cx, cy = sum(p[0] for p in pts) / len(pts), sum(p[1] for p in pts) / len(pts)
    half = spread * 1.5
    return cx - half, cx + half, cy - half, cy + half


def trajectory_figure(trajectories: Sequence[Polyline] = (), boxes: Sequence[PlotBox] = (), *,
                      paper_box: PlotBox | None = None,
                      target: tuple[Number, Number] | None = None,
                      start: tuple[Number, Number] = (0, 0), title: str | None = None,
                      zoom: bool = True, densities: Sequence[PositionDensity] = (),
                      width: int = 1100, height: int = 520, dpi: int = 100) -> Any:
    """The matplotlib ``Figure`` that :func:`trajectory_png` renders (same arguments), for
    callers and tests that inspect what is drawn. Each box is a ``Polygon`` whose ``gid`` is
    ``box:<index>`` (``box:paper`` for the paper's box), each density a mesh ``density:<index>``."""
    _check_size(width, height, dpi)
    trajectories = [p if isinstance(p, Polyline) else Polyline(tuple(p)) for p in trajectories]
    fig = _new_figure(width, height, dpi)
    detail = _detail_window(boxes) if zoom else None
    n = 1 + (zoom and (bool(boxes) or paper_box is not None)) + (detail is not None)
    axes = list(fig.subplots(1, n)) if n > 1 else [fig.subplots(1, 1)]
    sx, sy = as_float(start[0]), as_float(start[1])
    tgt = (as_float(target[0]), as_float(target[1])) if target is not None else None
    proxies: list[tuple[Any, str]] = []
    for k, ax in enumerate(axes):
        if k < 2:  # the detail panel is finer than the grid's cells: boxes only there
            shaded = _draw_densities(ax, densities)
            proxies = proxies or shaded
        _draw_polylines(ax, trajectories)
        corners = _draw_boxes(ax, boxes, paper_box, legend=(k == 0))
        ax.plot([sx], [sy], marker="o", color="#212121", ms=7, ls="none", zorder=9,
                label="start" if k == 0 else "_nolegend_")
        if tgt is not None:
            ax.plot([tgt[0]], [tgt[1]], marker="*", color="#c62828", ms=14, ls="none",
                    zorder=9, label="target" if k == 0 else "_nolegend_")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, lw=0.4, alpha=0.5)
        if k == 1 and corners:
            xs = [c[0] for c in corners]
            ys = [c[1] for c in corners]
            if tgt is not None:
                xs.append(tgt[0])
                ys.append(tgt[1])
            cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
            half = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9) * 0.65
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(cy - half, cy + half)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title("near the target (zoomed)", fontsize=10)
            if detail is not None:
                from matplotlib.patches import Rectangle

                x0, x1, y0, y1 = detail
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=0.9,
                                       edgecolor="#212121", zorder=10, gid="detail-window"))
        elif k == 2 and detail is not None:
            x0, x1, y0, y1 = detail
            ax.set_xlim(x0, x1)
            ax.set_ylim(y0, y1)
            ax.set_aspect("equal", adjustable="box")
            ax.set_title(f"detail □: corners up to {_span(x1 - x0)} apart", fontsize=10)
            ax.ticklabel_format(useOffset=False)
        else:
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title("whole run", fontsize=10)
    rows = _legend_below(fig, axes[0], proxies)
    if title:
        fig.suptitle(_mpl(title), fontsize=12)
    fig.subplots_adjust(left=0.075, right=0.985, top=0.88 if title else 0.93,
                        bottom=min(0.12 + 0.045 * rows * (520 / height), 0.5),
                        wspace=0.38 if n > 2 else 0.25)
    return fig


def _span(width: float) -> str:
    """A window width in words: the corners are at most ``width / 3`` apart."""
    d = width / 3
    return f"{d * 100:.2g} cm" if d >= 0.001 else f"{d * 1000:.2g} mm"


def trajectory_png(trajectories: Sequence[Polyline] = (), boxes: Sequence[PlotBox] = (), *,
                   paper_box: PlotBox | None = None,
                   target: tuple[Number, Number] | None = None,
                   start: tuple[Number, Number] = (0, 0), title: str | None = None,
                   zoom: bool = True, densities: Sequence[PositionDensity] = (),
                   width: int = 1100, height: int = 520, dpi: int = 100) -> bytes:
    """A planar trajectory and envelope plot as PNG bytes (``width × height`` pixels).

    Draws the ``trajectories`` (``(x, y)`` in metres; style by ``Polyline.kind``), the
    ``densities`` (where the runs of a vectorised campaign ended: :class:`PositionDensity`,
    shaded on a log scale), the ``boxes`` as outlines (e.g. the proved final-pose boxes at rest
    and at ``mt3``; target-frame boxes as rotated rectangles), the ``paper_box`` dash-dotted, the
    ``target`` and the ``start``. With ``zoom`` and at least one box, a second panel magnifies
    the boxes (they are centimetres on a metre-scale path), and with two or more boxes a third
    panel magnifies the corner where they differ most, so that boxes sharing faces to within
    millimetres (rest and ``mt3``) are told apart. Every legend entry of a box names its label and
    the instant it holds at.
    """
    fig = trajectory_figure(trajectories, boxes, paper_box=paper_box, target=target, start=start,
                            title=title, zoom=zoom, densities=densities, width=width,
                            height=height, dpi=dpi)
    return _png(fig, dpi)


def position_time_png(series: Sequence[Polyline], *, walls: Sequence[Number] = (),
                      alert_zones: Sequence[Interval | Sequence[Number]] = (),
                      bounds: Sequence[NumberRow] = (), title: str | None = None,
                      ylabel: str = "position (m)", width: int = 1000, height: int = 420,
                      dpi: int = 100) -> bytes:
    """Position against time for a 1-D system (e.g. the train, spec §3) as PNG bytes.

    ``series`` are ``(t, position)`` polylines (seconds, metres); ``walls`` are drawn as thick
    horizontal lines, ``alert_zones`` (position intervals, e.g. where a proximity sensor fires) as
    shaded bands, and each one-coordinate ``bounds`` row (e.g. the proved ``|posX| ≤ 95``) as a pair
    of dashed lines whose legend names its label and instant.
    """
    _check_size(width, height, dpi)
    fig = _new_figure(width, height, dpi)
    ax = fig.subplots(1, 1)
    for i, zone in enumerate(alert_zones):
        iv = Interval.of(zone, f"alert_zones[{i}]")
        ax.axhspan(as_float(iv.lo), as_float(iv.hi), color="#fbc02d", alpha=0.22, zorder=1,
                   label="alert zone" if i == 0 else "_nolegend_")
    for i, wall in enumerate(walls):
        ax.axhline(as_float(wall), color="#3e2723", lw=3.5, zorder=2,
                   label="wall" if i == 0 else "_nolegend_")
    _draw_polylines(ax, series)
    for i, row in enumerate(bounds):
        if len(row.coords) != 1:
            raise InputError(f"bounds[{i}] must have one coordinate, got {len(row.coords)}",
                             field=f"bounds[{i}]", allowed="a NumberRow with one coordinate")
        name, iv = row.coords[0]
        colour = _OTHER_COLOURS[i % len(_OTHER_COLOURS)] if row.label != "proved" else "#2e7d32"
        text = f"{row.name}: {name} ∈ {fmt_interval(iv.lo, iv.hi)} — {row.label}, {row.instant}"
        ax.axhline(as_float(iv.lo), color=colour, lw=1.3, ls="--", zorder=3, label=_mpl(text))
        ax.axhline(as_float(iv.hi), color=colour, lw=1.3, ls="--", zorder=3)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(_mpl(ylabel))
    ax.grid(True, lw=0.4, alpha=0.5)
    rows = _legend_below(fig, ax)
    if title:
        ax.set_title(_mpl(title), fontsize=12)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.9 if title else 0.95,
                        bottom=min(0.13 + 0.05 * rows * (420 / height), 0.5))
    return _png(fig, dpi)
