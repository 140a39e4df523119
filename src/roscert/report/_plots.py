"""Trajectory/envelope and position-vs-time plots (matplotlib, Agg, PNG bytes).

Drawing only: every number drawn was computed elsewhere (``verify`` for boxes, ``sim`` for
trajectories) and arrives as the plain types of :mod:`roscert.report._model`. The figure is made
with ``matplotlib.figure.Figure`` and the Agg canvas directly, so no global pyplot state is touched
and the PNG is exactly ``width × height`` pixels.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

from roscert.errors import InputError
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
_INSTANT_COLOURS = {"rest": "#2e7d32", "mt3": "#1565c0"}
_OTHER_COLOURS = ("#6a1b9a", "#00838f", "#ad1457", "#4e342e")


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


def _legend_below(fig: Any, ax: Any) -> int:
    """Draw ``ax``'s legend below the axes (so it never hides a curve, e.g. near a wall), three
    entries a row; the number of legend rows (the caller leaves that much bottom margin)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return 0
    fig.legend(handles, labels, loc="lower center", ncol=min(3, len(labels)), fontsize=8,
               frameon=False)
    return (len(labels) + 2) // 3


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


_INSTANT_STYLE = {"rest": ("-", 2.2), "mt3": ("-.", 1.4)}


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
        colour = _box_colour(box, i)
        ax.add_patch(Polygon(c, closed=True, facecolor=colour, alpha=0.14, zorder=7,
                             edgecolor="none"))
        # rest and mt3 boxes nearly coincide: distinct line styles keep both visible
        ls, lw = _INSTANT_STYLE.get(box.instant, (":", 1.6))
        ax.add_patch(Polygon(c, closed=True, fill=False, edgecolor=colour, lw=lw, ls=ls,
                             zorder=8, label=_box_legend(box) if legend else "_nolegend_"))
    if paper_box is not None:
        c = paper_box.corners()
        corners_all += c
        ax.add_patch(Polygon(c, closed=True, fill=False, edgecolor="#616161", lw=1.4, ls="--",
                             zorder=8, label=_box_legend(paper_box) if legend else "_nolegend_"))
    return corners_all


def trajectory_png(trajectories: Sequence[Polyline] = (), boxes: Sequence[PlotBox] = (), *,
                   paper_box: PlotBox | None = None,
                   target: tuple[Number, Number] | None = None,
                   start: tuple[Number, Number] = (0, 0), title: str | None = None,
                   zoom: bool = True, width: int = 1100, height: int = 520,
                   dpi: int = 100) -> bytes:
    """A planar trajectory and envelope plot as PNG bytes (``width × height`` pixels).

    Draws the ``trajectories`` (``(x, y)`` in metres; style by ``Polyline.kind``), the ``boxes``
    (e.g. the proved final-pose boxes at rest and at ``mt3``; target-frame boxes as rotated
    rectangles), the ``paper_box`` dashed, the ``target`` and the ``start``. With ``zoom`` and at
    least one box, a second panel magnifies the boxes (they are centimetres on a metre-scale path).
    Every legend entry of a box names its label and the instant it holds at.
    """
    _check_size(width, height, dpi)
    trajectories = [p if isinstance(p, Polyline) else Polyline(tuple(p)) for p in trajectories]
    fig = _new_figure(width, height, dpi)
    two = zoom and (bool(boxes) or paper_box is not None)
    axes = fig.subplots(1, 2) if two else [fig.subplots(1, 1)]
    sx, sy = as_float(start[0]), as_float(start[1])
    tgt = (as_float(target[0]), as_float(target[1])) if target is not None else None
    for k, ax in enumerate(axes):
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
        else:
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title("whole run", fontsize=10)
    rows = _legend_below(fig, axes[0])
    if title:
        fig.suptitle(_mpl(title), fontsize=12)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.88 if title else 0.93,
                        bottom=min(0.12 + 0.045 * rows * (520 / height), 0.5), wspace=0.25)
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
