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
from roscert.report._model import Polyline, PolylineKind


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
