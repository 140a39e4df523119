"""Turn what the simulator and the physics produce into :class:`Polyline`s to draw.

Duck-typed on purpose (the report depends on no back end): a planar path is anything with
``at_float(ts) -> (xs, ys)`` and ``sample_times()`` (``roscert.physics.PlanarPath``), a 1-D signal
anything with ``at_float(ts)`` and ``knots`` (``roscert.physics.PiecewisePolynomial``), and an
execution anything with ``physics`` and ``trace`` (``roscert.cps.Execution``): an ``ICreate``
record (``position``) gives a planar trajectory, a ``Train`` record (``pos_x``) a position series.
The sampled floats are for pictures only.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any, Protocol

from roscert.errors import InputError
from roscert.report._model import (
    Interval,
    NumberRow,
    PlotBox,
    Polyline,
    PolylineKind,
    normalize_label,
)


class SampledPlanarPath(Protocol):
    """A planar position signal that can be sampled in floats (``roscert.physics.PlanarPath``)."""

    def at_float(self, ts: Any) -> tuple[Any, Any]: ...

    def sample_times(self) -> Sequence[Fraction]: ...


class SampledSignal(Protocol):
    """A scalar signal that can be sampled in floats (``roscert.physics.PiecewisePolynomial``)."""

    knots: Sequence[Fraction]

    def at_float(self, ts: Any) -> Any: ...


def _times(knots: Sequence[Fraction], until: float, samples: int) -> list[float]:
    if samples < 2:
        raise InputError(f"samples must be >= 2, got {samples}", field="samples",
                         allowed="integer >= 2")
    if until <= 0:
        raise InputError(f"until must be > 0 s, got {until}", field="until",
                         allowed="a positive time (seconds)")
    grid = {until * i / (samples - 1) for i in range(samples)}
    # the knots are where the motion changes character (command phases): always sample them
    grid |= {float(k) for k in knots if 0 <= k <= until}
    return sorted(grid)


def _end(knots: Sequence[Fraction], until: Fraction | float | None) -> float:
    if until is not None:
        return float(until)
    last = max((float(k) for k in knots), default=0.0)
    return last * 1.05 if last > 0 else 1.0


def trajectory_from_path(path: SampledPlanarPath, *, until: Fraction | float | None = None,
                         samples: int = 400, kind: PolylineKind = "nominal",
                         name: str = "") -> Polyline:
    """``(x(t), y(t))`` sampled on ``[0, until]`` (default: a little past the path's last knot,
    where the robot is at rest) at ``samples`` uniform times plus every knot."""
    ts = _times(path.sample_times(), _end(path.sample_times(), until), samples)
    xs, ys = path.at_float(ts)
    return Polyline(tuple(zip((float(x) for x in xs), (float(y) for y in ys), strict=True)),
                    kind, name)


def series_from_signal(signal: SampledSignal, *, until: Fraction | float | None = None,
                       samples: int = 400, kind: PolylineKind = "nominal",
                       name: str = "") -> Polyline:
    """``(t, s(t))`` sampled on ``[0, until]`` (default: a little past the last knot)."""
    ts = _times(signal.knots, _end(signal.knots, until), samples)
    vs = signal.at_float(ts)
    return Polyline(tuple(zip(ts, (float(v) for v in vs), strict=True)), kind, name)


def polyline_from_execution(execution: Any, *, until: Fraction | float | None = None,
                            samples: int = 400, kind: PolylineKind = "run",
                            name: str = "") -> Polyline:
    """The drawable curve of one run: planar ``(x, y)`` for an ``ICreate`` physics, ``(t, posX)``
    for a ``Train`` physics. ``until`` defaults to the later of the last event and the physics'
    last knot (so a run is drawn to rest)."""
    phys = getattr(execution, "physics", None)
    trace = getattr(execution, "trace", None)
    last_event = max((float(e.time) for e in trace), default=0.0) if trace is not None else 0.0
    path = getattr(phys, "position", None)
    if path is not None and hasattr(path, "at_float"):
        end = until if until is not None else max(_end(path.sample_times(), None), last_event)
        return trajectory_from_path(path, until=end, samples=samples, kind=kind, name=name)
    pos = getattr(phys, "pos_x", None)
    if pos is not None and hasattr(pos, "at_float"):
        end = until if until is not None else max(_end(pos.knots, None), last_event)
        return series_from_signal(pos, until=end, samples=samples, kind=kind, name=name)
    raise InputError(f"cannot draw physics of type {type(phys).__name__}",
                     field="execution.physics",
                     allowed="a record with .position (planar path) or .pos_x (1-D signal)")


# -- proved boxes from roscert.verify ------------------------------------------------------------

_WORLD = (("x", "x"), ("y", "y"), ("theta", "θ"))
_TARGET = (("xp", "X'"), ("yp", "Y'"), ("phi", "φ"))


def _unwrap(result: Any, label: str | None) -> tuple[Any, str]:
    """``(claim, label)`` from a ``verify.Proved`` (its own label wins: a caller cannot promote a
    vacuous proof) or from a bare claim plus an explicit ``label``."""
    if hasattr(result, "claim") and hasattr(result, "label"):
        # a kernel proof without a passing witness is "unknown" (issue 12)
        own = normalize_label(result.label, "result.label", unknown=True)
        if label is not None and normalize_label(label, unknown=True) != own:
            raise InputError(f"label {label!r} contradicts the result's own label {own!r}",
                             field="label", allowed=f"{own!r} or None")
        return result.claim, own
    if label is None:
        raise InputError("a bare claim needs its label", field="label",
                         allowed="one of proved, checked, tested, refuted, vacuous")
    return result, normalize_label(label)


def rows_from_pose_box(box: Any, *, label: str, name: str = "", source: str = "") -> list[NumberRow]:
    """Numbers-table rows for one ``roscert.verify.PoseBox`` (``instant``, ``time``, world
    ``x``/``y``/``theta`` and, when present, target-frame ``xp``/``yp``/``phi``): one row per frame."""
    rows = []
    for frame, coords in (("world", _WORLD), ("target", _TARGET)):
        present = [(shown, Interval.of(getattr(box, attr), shown)) for attr, shown in coords
                   if getattr(box, attr, None) is not None]
        if present:
            rows.append(NumberRow(name=name or f"pose at {box.instant}", instant=box.instant,
                                  label=label, coords=tuple(present), frame=frame, source=source,
                                  time=getattr(box, "time", None)))
    return rows


def plot_box_from_pose_box(box: Any, *, label: str, frame: str = "target",
                           reference: tuple[Any, Any] | None = None, name: str = "",
                           source: str = "") -> PlotBox:
    """The drawable rectangle of one ``roscert.verify.PoseBox``: world ``x``/``y``, or the
    target-frame ``xp``/``yp`` rotated along ``reference`` (the schedule's reference vector)."""
    if frame == "world":
        return PlotBox(box.x, box.y, instant=box.instant, label=label, name=name, source=source)
    if getattr(box, "xp", None) is None or getattr(box, "yp", None) is None:
        raise InputError(f"box at {box.instant} has no target-frame coordinates", field="frame",
                         allowed="'world' for a schedule without a reference")
    return PlotBox(box.xp, box.yp, instant=box.instant, label=label, frame="target",
                   target=reference, name=name, source=source)


def rows_from_reach(result: Any, *, label: str | None = None,
                    source: str = "roscert verify") -> list[NumberRow]:
    """All numbers-table rows of a reachability result: a ``verify.Proved`` whose claim has
    ``boxes`` (instant → ``PoseBox``), e.g. ``UnicycleReach``; the label is the result's own."""
    claim, lab = _unwrap(result, label)
    rows: list[NumberRow] = []
    for box in claim.boxes.values():
        rows += rows_from_pose_box(box, label=lab, source=source)
    return rows


def plot_boxes_from_reach(result: Any, *, label: str | None = None, frame: str = "target",
                          source: str = "roscert verify") -> list[PlotBox]:
    """One drawable box per instant of a reachability result (see :func:`rows_from_reach`);
    ``frame="target"`` uses the schedule's ``reference`` vector, ``"world"`` the x/y box."""
    claim, lab = _unwrap(result, label)
    schedule = getattr(claim, "schedule", None)
    reference = getattr(schedule, "reference", None)
    if frame == "target" and reference is None:
        frame = "world"  # no target frame was proved: draw what was
    return [plot_box_from_pose_box(b, label=lab, frame=frame, reference=reference,
                                   name=f"proved box at {b.instant}", source=source)
            for b in claim.boxes.values()]
