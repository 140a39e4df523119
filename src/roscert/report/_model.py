"""The plain data the report renders. Other packages build these; the report never computes them.

Numbers are ``int``/``Fraction`` (exact) or ``float``; rational strings such as ``"7071/500"``
(how certificates serialise exact numbers) are accepted too. A claim labelled **proved** must
carry exact numbers only: a float in a proved row is refused, so a picture-grade number can never
be presented under the proved label (design §3).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal, TypeAlias

from roscert.errors import InputError
from roscert.report._format import to_exact

Number: TypeAlias = int | Fraction | float | str
"""An exact number (``int``, ``Fraction``, rational string) or a float (pictures, observations)."""

LABELS: tuple[str, ...] = ("proved", "checked", "tested", "refuted", "vacuous")
"""The labels a claim can carry (design §3 plus the two negative outcomes):
**proved** — for all behaviours allowed by the specs, exact/validated arithmetic or SMT ``unsat``;
**checked** — one concrete run satisfied the specs and the property;
**tested** — a campaign of N runs found no violation;
**refuted** — a counterexample (a run that meets the specs and breaks the property) exists;
**vacuous** — the assumptions admit no execution at all, so the claim says nothing."""

REFERENCE_LABEL = "paper"
"""The marker of a *cited* number, not a roscert claim: the paper's closed-form bounds (spec §2.5,
proved in Coq at ``mt3``), evaluated by roscert with outward rounding for comparison. Allowed on
number rows, boxes and compared intervals, never as a page's result."""


UNKNOWN_LABEL = "unknown"
"""A page's result when nothing was established either way (e.g. a solver answered ``unknown``
or a budget ran out, or a kernel proof has no passing witness): the claim says nothing.
Allowed as a page's result and on the rows and boxes of such a proof."""


def normalize_label(label: object, field: str = "label", *, reference: bool = False,
                    unknown: bool = False) -> str:
    """One of :data:`LABELS` (plus :data:`REFERENCE_LABEL` when ``reference``, and
    :data:`UNKNOWN_LABEL` when ``unknown``) from a string or an enum member whose ``value`` is such
    a string (e.g. a verifier's own label enum); anything else is an :class:`InputError`."""
    allowed = (LABELS + ((REFERENCE_LABEL,) if reference else ())
               + ((UNKNOWN_LABEL,) if unknown else ()))
    raw = getattr(label, "value", label)
    if isinstance(raw, str) and raw.strip().lower() in allowed:
        return raw.strip().lower()
    raise InputError(f"{field} must be a claim label, got {label!r}", field=field,
                     allowed="one of " + ", ".join(allowed))


def _check_number(value: object, field: str) -> int | Fraction | float:
    """``value`` as an exact rational (strings parsed) or a finite float."""
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"{field} must be finite, got {value!r}", field=field,
                             allowed="finite number")
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    exact = to_exact(value, field)
    assert exact is not None  # floats were handled above
    return exact


def as_float(value: Number) -> float:
    """``value`` as a float, for drawing only."""
    return float(_check_number(value, "value"))


@dataclass(frozen=True, slots=True)
class Interval:
    """A closed interval ``[lo, hi]`` (``lo <= hi``), in the unit of its coordinate."""

    lo: Number
    hi: Number

    def __post_init__(self) -> None:
        lo = _check_number(self.lo, "interval.lo")
        hi = _check_number(self.hi, "interval.hi")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        # exact ends compare exactly; a float end (observations) compares as a float
        bad = lo > hi if self.is_exact else float(lo) > float(hi)
        if bad:
            raise InputError(f"interval needs lo <= hi, got [{lo}, {hi}]", field="interval",
                             allowed="lo <= hi")

    @classmethod
    def of(cls, value: Interval | Sequence[Number], field: str = "interval") -> Interval:
        """An ``Interval`` from itself, from any object with ``lo`` and ``hi`` (e.g.
        ``roscert.agents.QInterval``), or from a ``[lo, hi]`` pair (the certificate JSON form)."""
        if isinstance(value, Interval):
            return value
        if hasattr(value, "lo") and hasattr(value, "hi"):
            return cls(value.lo, value.hi)
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
            raise InputError(f"{field} must be [lo, hi], got {value!r}", field=field,
                             allowed="a pair [lo, hi] with lo <= hi")
        try:
            return cls(value[0], value[1])
        except InputError as exc:
            raise InputError(f"{field}: {exc}", field=field, allowed="[lo, hi] with lo <= hi") from exc

    @property
    def is_exact(self) -> bool:
        """Whether both ends are exact rationals (a requirement for a proved claim)."""
        return not isinstance(self.lo, float) and not isinstance(self.hi, float)


Frame = Literal["world", "target"]


@dataclass(frozen=True, slots=True)
class PlotBox:
    """A planar box to draw, with the instant it holds at (a picture of e.g. one instant of a
    ``roscert.verify.PoseBox``; see :func:`roscert.report.plot_boxes_from_pose_box`).

    ``frame="world"``: ``u`` is world ``x`` and ``v`` world ``y`` (metres).
    ``frame="target"``: ``u`` is ``X'`` and ``v`` is ``Y'`` of the target-aligned frame of spec §2.5
    (``rotateOriginTowardsF``: origin at the start, ``X'`` axis along ``target``, the iCreate's
    target or any non-zero reference vector); the box is drawn as the rotated rectangle. ``instant`` names when it holds, e.g. ``"mt3"`` (receipt
    of the last stop command) or ``"rest"`` (after the last reaction time). ``source`` says where
    the numbers come from (e.g. ``"roscert verify"``, ``"paper §2.5"``).
    """

    u: Interval
    v: Interval
    instant: str
    label: str = "proved"
    frame: Frame = "world"
    target: tuple[Number, Number] | None = None
    name: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "u", Interval.of(self.u, "box.u"))
        object.__setattr__(self, "v", Interval.of(self.v, "box.v"))
        object.__setattr__(self, "label", normalize_label(self.label, "box.label", reference=True,
                                                          unknown=True))
        if self.frame not in ("world", "target"):
            raise InputError(f"box.frame must be 'world' or 'target', got {self.frame!r}",
                             field="box.frame", allowed="'world' or 'target'")
        if self.frame == "target":
            if self.target is None:
                raise InputError("a target-frame box needs its target", field="box.target",
                                 allowed="(x, y) with (x, y) != (0, 0)")
            tx, ty = (as_float(_check_number(c, "box.target")) for c in self.target)
            if tx == 0 and ty == 0:
                raise InputError("the target frame is undefined for target (0, 0)",
                                 field="box.target", allowed="(x, y) != (0, 0)")
        if self.label == "proved" and not (self.u.is_exact and self.v.is_exact):
            raise InputError("a proved box must have exact (rational) ends, not floats",
                             field="box.u/v", allowed="int, Fraction or 'p/q' strings")

    @property
    def axis_names(self) -> tuple[str, str]:
        """The coordinate names, ``("x", "y")`` or ``("X'", "Y'")``."""
        return ("x", "y") if self.frame == "world" else ("X'", "Y'")

    def corners(self) -> list[tuple[float, float]]:
        """The four corners in world coordinates (floats, for drawing), counter-clockwise."""
        u0, u1, v0, v1 = (as_float(c) for c in (self.u.lo, self.u.hi, self.v.lo, self.v.hi))
        local = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
        if self.frame == "world":
            return local
        assert self.target is not None
        tx, ty = (as_float(c) for c in self.target)
        r = (tx * tx + ty * ty) ** 0.5
        cx, cy = tx / r, ty / r
        # inverse of X' = cx·x + cy·y, Y' = cx·y − cy·x (spec §2.5)
        return [(cx * a - cy * b, cy * a + cx * b) for a, b in local]

    def as_row(self, extra: Mapping[str, Interval | Sequence[Number]] | None = None) -> NumberRow:
        """This box as a row of the numbers table (plus e.g. a heading interval in ``extra``)."""
        coords = [(self.axis_names[0], self.u), (self.axis_names[1], self.v)]
        coords += [(k, Interval.of(v, k)) for k, v in (extra or {}).items()]
        return NumberRow(name=self.name or f"box at {self.instant}", instant=self.instant,
                         label=self.label, frame=self.frame, coords=tuple(coords),
                         source=self.source)


PolylineKind = Literal["nominal", "adversarial", "random", "run", "counterexample"]


@dataclass(frozen=True, slots=True)
class Polyline:
    """A drawn curve: ``points`` are ``(x, y)`` positions (metres) for a planar trajectory, or
    ``(t, position)`` pairs (seconds, metres) for a 1-D system. Floats are fine: pictures only.
    ``kind`` picks the style (``nominal`` bold, ``adversarial``/``random`` thin, ``counterexample``
    red)."""

    points: tuple[tuple[float, float], ...]
    kind: PolylineKind = "nominal"
    name: str = ""

    def __post_init__(self) -> None:
        pts: list[tuple[float, float]] = []
        for i, p in enumerate(self.points):
            if len(p) != 2:
                raise InputError(f"polyline point {i} must be a pair, got {p!r}",
                                 field=f"points[{i}]", allowed="(x, y) pairs")
            pts.append((as_float(_check_number(p[0], f"points[{i}]")),
                        as_float(_check_number(p[1], f"points[{i}]"))))
        object.__setattr__(self, "points", tuple(pts))
        if self.kind not in ("nominal", "adversarial", "random", "run", "counterexample"):
            raise InputError(f"polyline.kind {self.kind!r} is unknown", field="polyline.kind",
                             allowed="nominal, adversarial, random, run, counterexample")

    @classmethod
    def from_xy(cls, xs: Iterable[Number], ys: Iterable[Number], kind: PolylineKind = "nominal",
                name: str = "") -> Polyline:
        """A polyline from separate coordinate sequences of equal length."""
        xl, yl = list(xs), list(ys)
        if len(xl) != len(yl):
            raise InputError(f"xs and ys differ in length ({len(xl)} vs {len(yl)})",
                             field="ys", allowed="as many values as xs")
        return cls(tuple(zip(xl, yl, strict=True)), kind, name)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True)
class NumberRow:
    """One claimed number set in the numbers table: a box (intervals per coordinate, e.g.
    ``x``, ``y``, ``θ`` or ``X'``, ``Y'``, ``φ``) at one ``instant``, with the ``label`` of the claim
    it belongs to. ``time`` is the interval (seconds) the instant itself lies in, when known;
    ``source`` says who computed it (e.g. ``"paper §2.5 formulas"``)."""

    name: str
    instant: str
    label: str
    coords: tuple[tuple[str, Interval], ...]
    frame: str = "world"
    source: str = ""
    time: Interval | None = None

    def __post_init__(self) -> None:
        if self.time is not None:
            object.__setattr__(self, "time", Interval.of(self.time, f"numbers[{self.name}].time"))
        object.__setattr__(self, "label", normalize_label(self.label, f"numbers[{self.name}].label",
                                                          reference=True, unknown=True))
        coords = tuple((str(k), Interval.of(v, f"numbers[{self.name}].{k}")) for k, v in self.coords)
        if not coords:
            raise InputError(f"number row {self.name!r} has no coordinates",
                             field=f"numbers[{self.name}].coords", allowed="at least one")
        object.__setattr__(self, "coords", coords)
        if self.label == "proved":
            for k, iv in coords:
                if not iv.is_exact:
                    raise InputError(f"proved number {self.name}.{k} must be exact, got a float",
                                     field=f"numbers[{self.name}].{k}",
                                     allowed="int, Fraction or 'p/q' strings for a proved claim")


@dataclass(frozen=True, slots=True)
class Spread:
    """One coordinate of a campaign: the ``observed`` range over its runs, the ``proved`` interval
    it is compared with (optional; ``proved_label`` is that interval's own label), and
    ``tightness`` = proved width / observed width as the campaign computed it (optional; ``1``
    means the proof is as tight as the adversary)."""

    coordinate: str
    observed: Interval
    proved: Interval | None = None
    tightness: Number | None = None
    proved_label: str = "proved"

    def __post_init__(self) -> None:
        object.__setattr__(self, "observed", Interval.of(self.observed, f"{self.coordinate}.observed"))
        object.__setattr__(self, "proved_label",
                           normalize_label(self.proved_label, f"{self.coordinate}.proved_label",
                                           reference=True))
        if self.proved is not None:
            object.__setattr__(self, "proved", Interval.of(self.proved, f"{self.coordinate}.proved"))
        if self.tightness is not None:
            object.__setattr__(self, "tightness",
                               _check_number(self.tightness, f"{self.coordinate}.tightness"))


@dataclass(frozen=True, slots=True)
class CampaignSummary:
    """A campaign of ``runs`` sampled or adversarial runs (``plant`` names the strategy, e.g.
    ``"adversarial (bang-bang corners)"``, ``"random within spec"``): its observed spread per
    coordinate and how many runs violated the property. Its label is **tested** when none did and
    **refuted** otherwise — never proved."""

    runs: int
    plant: str
    spreads: tuple[Spread, ...] = ()
    violations: int = 0
    seed: int | None = None
    seconds: float | None = None

    def __post_init__(self) -> None:
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise InputError(f"campaign.runs must be a positive integer, got {self.runs!r}",
                             field="campaign.runs", allowed="integer >= 1")
        if isinstance(self.violations, bool) or not isinstance(self.violations, int) or not (
                0 <= self.violations <= self.runs):
            raise InputError(f"campaign.violations must be in [0, runs], got {self.violations!r}",
                             field="campaign.violations", allowed=f"integer in [0, {self.runs}]")
        object.__setattr__(self, "spreads", tuple(self.spreads))

    @property
    def label(self) -> str:
        return "refuted" if self.violations else "tested"


@dataclass(frozen=True, slots=True)
class Picture:
    """A figure for the page: ``data`` is PNG bytes (``kind="png"``) or SVG text (``kind="svg"``)."""

    caption: str
    data: bytes | str
    kind: Literal["png", "svg"] = "png"

    def __post_init__(self) -> None:
        if self.kind == "png":
            if not isinstance(self.data, bytes) or not self.data.startswith(b"\x89PNG\r\n\x1a\n"):
                raise InputError("a png picture needs PNG bytes", field="picture.data",
                                 allowed="bytes starting with the PNG signature")
        elif self.kind == "svg":
            if not isinstance(self.data, str):
                raise InputError("an svg picture needs SVG text", field="picture.data",
                                 allowed="str")
        else:
            raise InputError(f"picture.kind {self.kind!r} is unknown", field="picture.kind",
                             allowed="'png' or 'svg'")


@dataclass(frozen=True, slots=True)
class Table:
    """An extra table for the page (e.g. the program's exact commands): a ``title``, column
    ``header`` and ``rows`` of cells; exact numbers are shown exactly, everything else as text."""

    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "header", tuple(str(h) for h in self.header))
        rows = tuple(tuple(r) for r in self.rows)
        for i, r in enumerate(rows):
            if len(r) != len(self.header):
                raise InputError(f"table {self.title!r} row {i} has {len(r)} cells",
                                 field=f"tables[{self.title}].rows[{i}]",
                                 allowed=f"{len(self.header)} cells, one per header")
        object.__setattr__(self, "rows", rows)


@dataclass(frozen=True)
class PageData:
    """Everything one certificate page shows (see :func:`roscert.report.write_report`).

    * ``title``; ``label`` — the overall result's label; ``property`` — the claim in words;
    * ``program_name``, ``program_sha256`` — what the certificate is for (sha256 of the program's
      source; ``None`` when the certificate does not record it, which the page flags), and
      ``params_sha256`` — of the canonical parameters, when recorded separately;
    * ``params`` — parameter name → value (exact values shown exactly); ``assumptions`` — in words;
    * ``numbers`` — the claimed boxes, each with its instant and its own label;
    * ``versions`` — solver/library name → version; ``seconds`` — time the result took;
    * ``pictures`` — plots (PNG) and sequence diagrams (SVG); ``campaigns`` — campaign summaries;
    * ``tables`` — further tables (:class:`Table`), e.g. the exact commands or solver answers;
    * ``notes`` — remarks a reader must see (e.g. "the paper's box holds at mt3, not at rest");
    * ``created`` — ISO 8601 time; ``certificate`` — the certificate JSON object, written next to
      the page as ``certificate.json`` and shown in full at the bottom.
    """

    title: str
    label: str
    property: str
    program_name: str
    program_sha256: str | None
    params: Mapping[str, Any] = field(default_factory=dict)
    assumptions: Sequence[str] = ()
    numbers: Sequence[NumberRow] = ()
    versions: Mapping[str, str] = field(default_factory=dict)
    seconds: float | Fraction | None = None
    pictures: Sequence[Picture] = ()
    campaigns: Sequence[CampaignSummary] = ()
    notes: Sequence[str] = ()
    created: str | None = None
    certificate: Mapping[str, Any] | None = None
    params_sha256: str | None = None
    tables: Sequence[Table] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "label", normalize_label(self.label, "page.label", unknown=True))
        for name in ("program_sha256", "params_sha256"):
            sha = getattr(self, name)
            if sha is not None and not (isinstance(sha, str) and len(sha) == 64
                                        and all(c in "0123456789abcdef" for c in sha)):
                raise InputError(f"{name} must be 64 lowercase hex digits, got {sha!r}",
                                 field=name, allowed="64 hex digits [0-9a-f], or None")
        for name in ("numbers", "pictures", "campaigns", "assumptions", "notes", "tables"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        for i, row in enumerate(self.numbers):
            if not isinstance(row, NumberRow):
                raise InputError(f"numbers[{i}] must be a NumberRow, got {type(row).__name__}",
                                 field=f"numbers[{i}]", allowed="NumberRow")
        if self.seconds is not None and (isinstance(self.seconds, bool) or self.seconds < 0):
            raise InputError(f"seconds must be >= 0, got {self.seconds!r}", field="seconds",
                             allowed="number >= 0")
