"""Message-sequence diagrams of a ``loe.Trace`` as hand-written SVG (no external service).

One vertical lifeline per location; time runs downward on a linear scale, so every event sits at
its exact time (the exact rational is in the event's tooltip); each receive whose ``cause`` is a
send in the trace (ROSCoq ``causedBy``, spec §1.4/§1.7) gets an arrow from that send, labelled with
the topic and the abbreviated payload. Events named by ``loe.Violation``s are drawn in red and the
violations are listed under the diagram.

Payloads are labelled in ROS words: a velocity command (ROSCoq ``Polar2D``, fields ``rad`` and
``θ``; roscert sends a ``Polar2D`` only as a velocity command, ``geometry_msgs/Twist``
``linear.x``/``angular.z``) reads ``linear=0.1 m/s, angular=0 rad/s``, a position (ROSCoq
``Cart2D``, e.g. ``TARGETPOS``) ``x=1 m, y=1 m``. An exact value with a short decimal form is
shown as that decimal (equal to it, as a ROS user types it: ``0.1``, not ``1/10``); others as
``p/q`` or ``≈`` a decimal, as everywhere in the report.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from decimal import Decimal
from fractions import Fraction
from typing import Any

from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Event, EventRef, Loc, Trace, Violation
from roscert.report._format import abbreviate, esc, fmt_exact, fmt_number, fmt_value

_LANE = (230, 340)  # px between lifelines: as much as the longest arrow label needs, within this
_LEFT = 84  # px for the time axis
_TOP = 56  # px for the location headers
_BOTTOM = 28
_MIN_STEP = 16  # px wanted between consecutive distinct event times
_RED = "#c62828"
_INK = "#263238"
_BLUE = "#1565c0"
_CHAR_PX = 6.1  # approximate advance of one 10 px DejaVu Sans character


def _ros_number(value: Any) -> str:
    """A payload number as a ROS user writes it: ``0.1`` for ``1/10`` (an exact rational whose
    decimal expansion ends within 8 significant digits), else :func:`fmt_number` (``1/3``,
    ``≈0.333333``)."""
    if isinstance(value, (int, Fraction)) and not isinstance(value, bool):
        q = Fraction(value)
        d = q.denominator
        while d % 2 == 0:
            d //= 2
        while d % 5 == 0:
            d //= 5
        if d == 1:
            text = format(Decimal(q.numerator) / Decimal(q.denominator), "f")
            if len(text.replace("-", "").replace(".", "").lstrip("0")) <= 8:
                return text
    return fmt_number(value)


def payload_text(payload: Any, max_len: int = 400) -> str:
    """A message payload in ROS words (see the module notes), at most ``max_len`` characters:
    ``Polar2D(rad, θ)`` → ``linear=… m/s, angular=… rad/s``; ``Cart2D(x, y)`` → ``x=… m, y=… m``;
    anything else as :func:`roscert.report._format.fmt_value`."""
    if isinstance(payload, Polar2D):
        text = (f"linear={_ros_number(payload.rad)} m/s, "
                f"angular={_ros_number(payload.theta)} rad/s")
    elif isinstance(payload, Cart2D):
        text = f"x={_ros_number(payload.x)} m, y={_ros_number(payload.y)} m"
    else:
        return fmt_value(payload, max_len)
    return abbreviate(text, max_len)


def _arrow_label(e: Event, chars: int) -> str:
    """``topic: payload`` in at most ``chars`` characters; the payload is cut first."""
    topic = e.message.topic.name
    room = max(chars - len(topic) - 2, 8)
    return abbreviate(f"{topic}: {payload_text(e.message.payload, room)}", max(chars, 12))


def _nice_step(span: float, target_ticks: int = 8) -> float:
    raw = span / target_ticks
    mag = 10.0 ** _floor_log10_float(raw)
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * mag >= raw:
            return m * mag
    return 10.0 * mag


def _floor_log10_float(x: float) -> int:
    e = 0
    while 10.0 ** e > x:
        e -= 1
    while 10.0 ** (e + 1) <= x:
        e += 1
    return e


def _fmt_tick(t: float) -> str:
    return f"{t:.6g}"


def sequence_svg(trace: Trace, *, violations: Iterable[Violation] = (),
                 locations: Sequence[Loc] | None = None, title: str | None = None,
                 payload_chars: int = 30, max_height: int = 1100) -> str:
    """The message-sequence diagram of ``trace`` as an SVG document (a ``str``, valid XML).

    * ``violations`` — ``loe.Violation``s whose events are highlighted and which are listed below;
    * ``locations`` — lifeline order (default: the trace's order); every location of the trace
      gets exactly one lifeline, and a listed location without events gets an empty one;
    * ``payload_chars`` — payload text longer than this is cut with ``…`` (full text in tooltips);
    * ``max_height`` — pixels for the time axis at most; the scale is linear (seconds → pixels).

    Element classes for tools and tests: ``lifeline`` (one per location, ``data-loc``), ``event``
    (one per event, ``data-ref="loc#index"``), ``msg`` (one per matched send→receive), ``stub``
    (a send with no receive in the trace, or a receive whose send is not in it), ``violation``.
    """
    if payload_chars < 4:
        raise InputError(f"payload_chars must be >= 4, got {payload_chars}",
                         field="payload_chars", allowed="integer >= 4")
    if max_height < 100:
        raise InputError(f"max_height must be >= 100, got {max_height}", field="max_height",
                         allowed="integer >= 100 (pixels)")
    viols = list(violations)
    lanes: list[Loc] = list(locations) if locations is not None else []
    for loc in trace.locations:
        if loc not in lanes:
            lanes.append(loc)
    if len({str(loc) for loc in lanes}) != len(lanes):
        raise InputError("two locations have the same printed name", field="locations",
                         allowed="locations whose str() differ")
    events = trace.by_time()
    # lanes wide enough for the longest label (e.g. "VELOCITY: linear=0.1 m/s, angular=0 rad/s",
    # 41 characters), so that a message is not cut; beyond the upper bound labels are abbreviated
    longest = max((len(f"{e.message.topic.name}: {payload_text(e.message.payload)}")
                   for e in events if e.is_receive), default=0)
    lane = int(min(max(longest * _CHAR_PX + 24, _LANE[0]), _LANE[1]))
    lane_x = {loc: _LEFT + lane // 2 + i * lane for i, loc in enumerate(lanes)}
    bad_refs: set[EventRef] = {r for v in viols for r in v.events}

    times = sorted({e.time for e in events})
    t_lo: Fraction = times[0] if times else Fraction(0)
    t_hi: Fraction = times[-1] if times else Fraction(1)
    if t_lo <= (t_hi - t_lo) / 10:
        t_lo = Fraction(0)  # a run that starts near 0 is drawn from 0, so the origin is visible
    if t_hi == t_lo:
        t_hi = t_lo + 1
    span = float(t_hi - t_lo)
    gaps = [float(b - a) for a, b in zip(times, times[1:], strict=False)]
    scale = _MIN_STEP / min(gaps) if gaps else 100.0  # px per second
    scale = max(min(scale, max_height / span), 120.0 / span)
    axis_h = span * scale

    def y_of(t: Fraction) -> float:
        return _TOP + 20 + float(t - t_lo) * scale

    width = _LEFT + lane * max(len(lanes), 1) + 20
    legend_lines = [str(v) for v in viols]
    height = int(_TOP + 20 + axis_h + _BOTTOM + 18 * len(legend_lines) + (24 if viols else 0))
    digest = hashlib.sha256(
        "|".join(f"{e.loc}#{e.index}@{e.time}" for e in events).encode()).hexdigest()[:10]
    arrow_id, bad_arrow_id = f"rs{digest}a", f"rs{digest}b"

    out: list[str] = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif" '
        f'font-size="11" role="img">',
        f"<title>{esc(title or 'message sequence diagram')}</title>",
        "<defs>",
        f'<marker id="{arrow_id}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" '
        f'markerHeight="7" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" '
        f'fill="{_BLUE}"/></marker>',
        f'<marker id="{bad_arrow_id}" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" '
        f'markerHeight="7" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" '
        f'fill="{_RED}"/></marker>',
        "</defs>",
        f'<rect x="0" y="0" width="{width}" height="{height}" fill="white"/>',
    ]
    if title:
        out.append(f'<text x="8" y="16" font-size="13" font-weight="bold" fill="{_INK}">'
                   f"{esc(title)}</text>")

    # time axis with ticks (labels in seconds; the exact times are in each event's tooltip)
    out.append(f'<line x1="{_LEFT - 10}" y1="{y_of(t_lo):.2f}" x2="{_LEFT - 10}" '
               f'y2="{y_of(t_hi):.2f}" stroke="#90a4ae"/>')
    out.append(f'<text x="6" y="{_TOP + 8}" fill="#546e7a">t (s)</text>')
    step = _nice_step(span)
    k = int(float(t_lo) // step)
    while k * step <= float(t_hi) + 1e-12:
        t = k * step
        if t >= float(t_lo) - 1e-12:
            y = _TOP + 20 + (t - float(t_lo)) * scale
            out.append(f'<line x1="{_LEFT - 14}" y1="{y:.2f}" x2="{_LEFT - 10}" y2="{y:.2f}" '
                       f'stroke="#90a4ae"/>')
            out.append(f'<text x="{_LEFT - 17}" y="{y + 4:.2f}" text-anchor="end" '
                       f'fill="#546e7a">{esc(_fmt_tick(t))}</text>')
        k += 1

    # lifelines with their headers
    for loc in lanes:
        x = lane_x[loc]
        name = abbreviate(str(loc), 27)
        out.append(f'<rect x="{x - 90}" y="{_TOP - 26}" width="180" height="22" rx="4" '
                   f'fill="#eceff1" stroke="{_INK}"/>')
        out.append(f'<text x="{x}" y="{_TOP - 11}" text-anchor="middle" font-weight="bold" '
                   f'fill="{_INK}"><title>{esc(loc)}</title>{esc(name)}</text>')
        out.append(f'<line class="lifeline" data-loc="{esc(loc)}" x1="{x}" y1="{_TOP - 4}" '
                   f'x2="{x}" y2="{y_of(t_hi) + 14:.2f}" stroke="#90a4ae" '
                   f'stroke-dasharray="5,4"/>')

    # messages: one arrow per receive whose cause is a send in this trace
    delivered: set[EventRef] = set()
    for r in events:
        if not r.is_receive:
            continue
        s = trace.get(r.cause) if r.cause is not None else None
        text = f"{r.message.topic.name}: {payload_text(r.message.payload)}"
        if s is None or not s.is_send:
            # the sender is outside the trace (e.g. an external agent): a stub from the axis side
            x2, y2 = lane_x[r.loc], y_of(r.time)
            bad = r.ref in bad_refs
            colour, marker = (_RED, bad_arrow_id) if bad else (_BLUE, arrow_id)
            out.append(f'<line class="stub{" violation" if bad else ""}" x1="{x2 - 60}" '
                       f'y1="{y2:.2f}" x2="{x2 - 6}" y2="{y2:.2f}" stroke="{colour}" '
                       f'stroke-dasharray="3,3" marker-end="url(#{marker})">'
                       f"<title>{esc(text)} (sender not in trace)</title></line>")
            continue
        delivered.add(s.ref)
        bad = r.ref in bad_refs or s.ref in bad_refs
        colour, marker = (_RED, bad_arrow_id) if bad else (_BLUE, arrow_id)
        x1, y1, x2, y2 = lane_x[s.loc], y_of(s.time), lane_x[r.loc], y_of(r.time)
        label = _arrow_label(r, max(payload_chars, int(abs(x2 - x1) / _CHAR_PX)))
        tip = (f"{text}\nsent {s.loc}#{s.index} at t={fmt_exact(s.time)} s, "
               f"received {r.loc}#{r.index} at t={fmt_exact(r.time)} s, "
               f"delay {fmt_exact(r.time - s.time)} s")
        cls = "msg violation" if bad else "msg"
        if x1 == x2:  # a location messaging itself: a loop to the right
            d = (f"M{x1 + 5},{y1:.2f} C{x1 + 60},{y1:.2f} {x2 + 60},{y2:.2f} "
                 f"{x2 + 6},{y2:.2f}")
            out.append(f'<path class="{cls}" d="{d}" fill="none" stroke="{colour}" '
                       f'stroke-width="1.4" marker-end="url(#{marker})"><title>{esc(tip)}</title>'
                       f"</path>")
            lx, ly = x1 + 48.0, (y1 + y2) / 2
        else:
            sx = 5 if x2 > x1 else -5
            out.append(f'<line class="{cls}" x1="{x1 + sx}" y1="{y1:.2f}" x2="{x2 - sx}" '
                       f'y2="{y2:.2f}" stroke="{colour}" stroke-width="1.4" '
                       f'marker-end="url(#{marker})"><title>{esc(tip)}</title></line>')
            lx, ly = (x1 + x2) / 2, (y1 + y2) / 2 - 4
        out.append(f'<text x="{lx:.2f}" y="{ly:.2f}" text-anchor="middle" font-size="10" '
                   f'fill="{colour}" stroke="white" stroke-width="3" paint-order="stroke">{esc(label)}</text>')

    for s in events:
        if s.is_send and s.ref not in delivered:
            x1, y1 = lane_x[s.loc], y_of(s.time)
            bad = s.ref in bad_refs
            colour = _RED if bad else "#78909c"
            text = f"{s.message.topic.name}: {payload_text(s.message.payload)}"
            out.append(f'<line class="stub{" violation" if bad else ""}" x1="{x1 + 6}" '
                       f'y1="{y1:.2f}" x2="{x1 + 50}" y2="{y1:.2f}" stroke="{colour}" '
                       f'stroke-dasharray="3,3"><title>{esc(text)} (no receive in trace)'
                       f"</title></line>")
            out.append(f'<text x="{x1 + 54}" y="{y1 + 4:.2f}" font-size="10" fill="{colour}">'
                       f"{esc(_arrow_label(s, payload_chars))} ✗</text>")

    for e in events:
        out.append(_event_mark(e, lane_x[e.loc], y_of(e.time), e.ref in bad_refs))

    if viols:
        y = int(_TOP + 20 + axis_h + _BOTTOM + 8)
        out.append(f'<text x="8" y="{y}" font-weight="bold" fill="{_RED}">'
                   f"{len(viols)} violation{'s' if len(viols) != 1 else ''}:</text>")
        for i, line in enumerate(legend_lines):
            out.append(f'<text class="violation" x="16" y="{y + 18 * (i + 1)}" fill="{_RED}">'
                       f"{esc(abbreviate(line, 160))}<title>{esc(line)}</title></text>")
    out.append("</svg>")
    return "\n".join(out) + "\n"


def _event_mark(e: Event, x: float, y: float, bad: bool) -> str:
    colour = _RED if bad else _INK
    fill = colour if e.is_send else "white"
    extra = f", start index {e.start_index}" if e.is_send else ""
    cause = f", cause {e.cause.loc}#{e.cause.index}" if e.cause is not None else ""
    tip = (f"{e.loc}#{e.index} {e.kind.value} at t={fmt_exact(e.time)} s{extra}{cause}\n"
           f"{e.message.topic.name}: {payload_text(e.message.payload)}")
    cls = "event violation" if bad else "event"
    r = 5 if bad else 4
    return (f'<circle class="{cls}" data-ref="{esc(e.loc)}#{e.index}" cx="{x}" cy="{y:.2f}" '
            f'r="{r}" fill="{fill}" stroke="{colour}" stroke-width="1.5">'
            f"<title>{esc(tip)}</title></circle>")
