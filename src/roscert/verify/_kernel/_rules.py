"""KERNEL — the closed set of property rules over all time, and region cover (design §2, §3;
issue 11). TRUSTED (``docs/trusted-base.md``).

Each rule issues a kernel result for the *whole* stated property, so a certificate's **proved**
follows from one :class:`~roscert.verify.Proved` about exactly that property, never from a
verdict computed elsewhere. Users choose and parameterise the rules (``roscert.certify``'s
``StaysBelow``, ``StaysAbove``, ``KeepApart``, ``AllOf``); a property class that is not one of
them gets no rule and so can be tested or refuted, never proved.

Review notes
------------
1. :func:`prove_coordinate_bound` — input a ``Proved[SweptTube]`` (boxes covering every instant
   ``t ≥ 0``, robot frame) and the robot's :class:`Placement`; the world hull over all pieces
   (``SweptTube.extent``: exact rationals) bounds the centre's world coordinate at every time.
   ``StaysBelow``: ``sup + radius ≤ bound``; ``StaysAbove``: ``inf − radius ≥ bound``. Exact
   comparisons; the result is issued only when it holds.
2. :func:`prove_keep_apart` — ``separation_bound`` gives ``|p_a(t) − p_b(t)|² ≥ min_sq`` at every
   time; with ``need = r_a + r_b + clearance`` the bodies keep ``clearance`` iff the centres
   keep ``need``: ``need ≤ 0`` or ``min_sq ≥ need²`` (exact).
3. :func:`prove_all` — the conjunction of kernel results (each checked to be issued).
3a. :func:`prove_within_radius` — rest within a radius: every tube piece that may cover an
   instant ``t ≥ after`` (``forever``, or ``time.hi ≥ after``) is mapped to the world
   (``Placement.box``); the farthest corner of each box from the point, squared, is exact; the
   property holds iff the largest is ``≤ radius²``. With ``after`` at or past the proved rest
   time only the final (forever) piece counts: the pose at rest.
4. :func:`prove_region_cover` — the leaves **tile** the region: checked here by taking the
   region apart along guillotine cuts (module function ``_tiles``). At each step the leaves are
   split by a cut ``c`` on one axis into those with ``hi ≤ c`` (open at ``c`` when ``hi = c``)
   and those with ``lo ≥ c``; the two sub-regions ``[lo, c)`` and ``[c, hi]`` are disjoint and
   their union is the region; a sub-region with one leaf must equal it (ends and open flags).
   So every target of the region lies in exactly one leaf. Only guillotine partitions (what a
   bisecting search makes) are recognised: any other tiling is refused, never accepted
   wrongly. Every leaf with a proof must carry a
   ``Proved[TargetError]`` at rest whose closed target box contains the leaf; the bound is the
   maximum (and the hulls) over **all** of them. Leaves without a proof are named in the claim
   (``unproved``): the claim is about the targets outside them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval
from roscert.errors import SpecError
from roscert.verify._kernel._balls import rational, rational_bounds
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._sweep import Placement, Separation, SweptTube, separation_bound
from roscert.verify._kernel._target import TargetError

__all__ = ["AllClaims", "CoordinateBound", "KeepApartBound", "LeafBox", "RegionCover",
           "WithinRadius", "prove_all", "prove_coordinate_bound", "prove_keep_apart",
           "prove_region_cover", "prove_within_radius"]

Q = Fraction


def _tube(p: Any, name: str) -> Proved[SweptTube]:
    if not isinstance(p, Proved) or not isinstance(p.claim, SweptTube):
        raise SpecError(f"{name} is not a Proved[SweptTube]", field=name,
                        allowed="the result of prove_sweep")
    return p


@dataclass(frozen=True)
class CoordinateBound:
    """For every time ``t ≥ 0`` and every behaviour the specs allow, the world ``axis``
    (``"x"``/``"y"``) coordinate of ``robot``'s centre plus ``radius`` is ``≤ bound``
    (``below``; ``StaysBelow``) or minus ``radius`` is ``≥ bound`` (``StaysAbove``); metres.
    ``extreme`` is the proved sup (below) or inf (above) of the centre coordinate."""

    robot: str
    axis: str
    below: bool
    bound: Fraction
    radius: Fraction
    extreme: Fraction

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """World poses named ``"<robot>@<t>"`` that certainly break the bound."""
        out: list[str] = []
        i = 0 if self.axis == "x" else 1
        for name, pose in witness.poses.items():
            if name.rpartition("@")[0] != self.robot:
                continue
            lo, hi = rational_bounds(pose[i], "witness pose")
            if (self.below and lo + self.radius > self.bound) or (
                    not self.below and hi - self.radius < self.bound):
                out.append(f"{name}: {self.axis} in [{lo}, {hi}] breaks the proved bound")
        return out


def prove_coordinate_bound(tube: Proved[SweptTube], robot: str, placement: Placement,
                           radius: Fraction, axis: str, bound: Fraction, *, below: bool
                           ) -> tuple[Proved[CoordinateBound] | None, Fraction]:
    """Note 1. Returns the proof (``None`` when the tube does not imply the bound) and the
    margin (metres; ``≥ 0`` iff proved)."""
    _tube(tube, "tube")
    if axis not in ("x", "y") or not isinstance(placement, Placement):
        raise SpecError(f"axis {axis!r}", field="axis", allowed="'x' or 'y' with a Placement")
    radius, bound = rational(radius, "radius"), rational(bound, "bound")
    ex, ey = tube.claim.extent(placement)
    iv = ex if axis == "x" else ey
    extreme = iv.hi if below else iv.lo
    margin = bound - (extreme + radius) if below else (extreme - radius) - bound
    if margin < 0:
        return None, margin
    claim = CoordinateBound(str(robot), axis, below, bound, radius, extreme)
    return Proved(claim, "stays-below" if below else "stays-above", _KERNEL_TOKEN), margin


@dataclass(frozen=True)
class KeepApartBound:
    """For every time ``t ≥ 0`` and every behaviour the specs allow, the bodies of robots ``a``
    and ``b`` (radii ``radius_a``, ``radius_b``) are at least ``clearance`` apart (metres):
    ``|p_a(t) − p_b(t)| ≥ radius_a + radius_b + clearance``, from ``separation``."""

    a: str
    b: str
    radius_a: Fraction
    radius_b: Fraction
    clearance: Fraction
    separation: Separation

    def witness_conflicts(self, witness: Witness) -> list[str]:
        return self.separation.witness_conflicts(witness)


def prove_keep_apart(a: str, tube_a: Proved[SweptTube], placement_a: Placement,
                     radius_a: Fraction, b: str, tube_b: Proved[SweptTube],
                     placement_b: Placement, radius_b: Fraction, clearance: Fraction
                     ) -> tuple[Proved[KeepApartBound] | None, Proved[Separation]]:
    """Note 2. Returns the proof (``None`` when the separation does not imply the clearance)
    and the separation proof it rests on."""
    sep = separation_bound(_tube(tube_a, "tube_a"), placement_a, _tube(tube_b, "tube_b"),
                           placement_b)
    ra, rb = rational(radius_a, "radius_a"), rational(radius_b, "radius_b")
    c = rational(clearance, "clearance")
    need = ra + rb + c
    if need > 0 and sep.claim.min_sq < need * need:
        return None, sep
    return Proved(KeepApartBound(str(a), str(b), ra, rb, c, sep.claim), "keep-apart",
                  _KERNEL_TOKEN), sep


@dataclass(frozen=True)
class WithinRadius:
    """For every time ``t ≥ after`` (seconds) and every behaviour the specs allow, ``robot``'s
    centre is within ``radius`` (metres) of the world point ``(x, y)``; ``far_sq`` is the proved
    upper bound of the squared distance (m²)."""

    robot: str
    x: Fraction
    y: Fraction
    radius: Fraction
    after: Fraction
    far_sq: Fraction

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """World poses named ``"<robot>@<t>"`` with ``t ≥ after`` certainly outside the disc."""
        out: list[str] = []
        for name, pose in witness.poses.items():
            who, _, t = name.rpartition("@")
            if who != self.robot or Fraction(t) < self.after:
                continue
            (xl, xh), (yl, yh) = (rational_bounds(v, "witness pose") for v in pose[:2])
            gx = max(Q(0), xl - self.x, self.x - xh)
            gy = max(Q(0), yl - self.y, self.y - yh)
            if gx * gx + gy * gy > self.radius * self.radius:
                out.append(f"{name}: farther than {self.radius} m from ({self.x}, {self.y})")
        return out


def prove_within_radius(tube: Proved[SweptTube], robot: str, placement: Placement,
                        x: Fraction, y: Fraction, radius: Fraction, after: Fraction
                        ) -> tuple[Proved[WithinRadius] | None, Fraction]:
    """Note 3a. Returns the proof (``None`` when the tube does not imply it) and the proved
    upper bound of the squared distance (m²)."""
    _tube(tube, "tube")
    if not isinstance(placement, Placement):
        raise SpecError("placement", field="placement", allowed="a Placement")
    x, y = rational(x, "x"), rational(y, "y")
    radius, after = rational(radius, "radius"), rational(after, "after")
    if radius < 0:
        raise SpecError(f"radius {radius} < 0", field="radius", allowed="metres >= 0")
    far = Q(0)
    for p in tube.claim.pieces:
        if p.forever or p.time.hi >= after:
            bx, by = placement.box(p.x, p.y)
            dx = max(abs(bx.lo - x), abs(bx.hi - x))
            dy = max(abs(by.lo - y), abs(by.hi - y))
            far = max(far, dx * dx + dy * dy)
    if far > radius * radius:
        return None, far
    return Proved(WithinRadius(str(robot), x, y, radius, after, far), "within-radius",
                  _KERNEL_TOKEN), far


@dataclass(frozen=True)
class AllClaims:
    """Every one of ``parts`` holds (each a kernel claim)."""

    parts: tuple[Any, ...]

    def witness_conflicts(self, witness: Witness) -> list[str]:
        return [c for p in self.parts for c in p.witness_conflicts(witness)]


def prove_all(parts: Sequence[Proved[Any]]) -> Proved[AllClaims]:
    """Note 3: the conjunction of kernel results (at least one)."""
    if not parts:
        raise SpecError("a conjunction needs at least one part", field="parts",
                        allowed="one or more kernel results")
    claims = []
    for i, p in enumerate(parts):
        if not isinstance(p, Proved):
            raise SpecError(f"part {i} is a {type(p).__name__}", field=f"parts[{i}]",
                            allowed="a kernel result (Proved)")
        claims.append(p.claim)   # .claim refuses a Proved not issued by the kernel
    return Proved(AllClaims(tuple(claims)), "all", _KERNEL_TOKEN)


# -- region cover ---------------------------------------------------------------------------

Side = tuple[Fraction, Fraction, bool]
"""One axis of a leaf: ``(lo, hi, hi_open)``."""


@dataclass(frozen=True)
class LeafBox:
    """One leaf of a region: ``x`` and ``y`` as :data:`Side` (exact rationals, metres; an open
    upper end belongs to the neighbouring leaf) and its kernel result (``None``: not proved)."""

    x: Side
    y: Side
    proof: Proved[TargetError] | None


@dataclass(frozen=True)
class RegionCover:
    """For every target ``t`` of the closed ``region`` (x, y intervals, metres) outside the
    ``unproved`` leaves and every behaviour the specs allow, the rest pose is within ``distance``
    of ``t``, ``X' − |t| ∈ xp_err`` and ``Y' ∈ yp_err`` (spec §2.5, metres). ``worst`` is the
    leaf claim with the largest distance (the first on ties); ``proved`` every proved leaf with
    its claim; ``leaves`` the number of leaves."""

    region: tuple[QInterval, QInterval]
    distance: Fraction
    xp_err: QInterval
    yp_err: QInterval
    unproved: tuple[tuple[Side, Side], ...]
    worst: TargetError
    proved: tuple[tuple[Side, Side, TargetError], ...]
    leaves: int

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """A witness for one target (pose ``"target"``: its x, y) must lie in the reach boxes of a
        proved leaf containing that target (none contains it: nothing to compare)."""
        t = witness.poses.get("target")
        if t is None:
            return ["the witness names no target (pose 'target')"]
        (xl, xh), (yl, yh) = (rational_bounds(v, "witness target") for v in t[:2])
        found = [c.witness_conflicts(witness) for bx, by, c in self.proved
                 if bx[0] <= xl and xh <= bx[1] and by[0] <= yl and yh <= by[1]]
        if not found or any(not f for f in found):
            return []
        return found[0]


def _side(v: Any, name: str) -> Side:
    if not (isinstance(v, tuple) and len(v) == 3 and isinstance(v[2], bool)):
        raise SpecError(f"{name} is {v!r}", field=name, allowed="(lo, hi, hi_open: bool)")
    lo, hi, op = rational(v[0], f"{name}.lo"), rational(v[1], f"{name}.hi"), v[2]
    if lo > hi or (op and lo == hi):
        raise SpecError(f"{name} = ({lo}, {hi}, open {op!r})", field=name,
                        allowed="lo <= hi, open only if lo < hi")
    return lo, hi, op


def _inside(s: Side, r: Side) -> bool:
    return r[0] <= s[0] and s[1] <= r[1] and (s[1] < r[1] or s[2] or not r[2])


def _cut(boxes: list[tuple[Side, Side]], axis: int, region: Side
         ) -> tuple[Fraction, list[tuple[Side, Side]], list[tuple[Side, Side]]] | None:
    """A cut ``c`` on ``axis`` with every box on one side (lower ones open at ``c``)."""
    order = sorted(boxes, key=lambda b: b[axis][0])
    top: Fraction | None = None
    closed_at_top = False
    for i, b in enumerate(order):
        c = b[axis][0]
        if i > 0 and c > region[0] and top is not None and (top < c or (
                top == c and not closed_at_top)):
            return c, order[:i], order[i:]
        hi, op = b[axis][1], b[axis][2]
        if top is None or hi > top:
            top, closed_at_top = hi, not op
        elif hi == top:
            closed_at_top = closed_at_top or not op
    return None


def _tiles(region: tuple[Side, Side], boxes: list[tuple[Side, Side]]) -> str | None:
    """``None`` if ``boxes`` (each inside ``region``) partition it exactly (note 4), else why not."""
    stack = [(region, boxes)]
    while stack:
        reg, bs = stack.pop()
        if not bs:
            return f"nothing covers x {reg[0]}, y {reg[1]}"
        if len(bs) == 1:
            if bs[0] != reg:
                return f"leaf x {bs[0][0]}, y {bs[0][1]} is not the part x {reg[0]}, y {reg[1]}"
            continue
        for axis in (0, 1):
            found = _cut(bs, axis, reg[axis])
            if found is not None:
                c, lower, upper = found
                lo_reg, up_reg = list(reg), list(reg)
                lo_reg[axis] = (reg[axis][0], c, True)
                up_reg[axis] = (c, reg[axis][1], reg[axis][2])
                stack.append(((lo_reg[0], lo_reg[1]), lower))
                stack.append(((up_reg[0], up_reg[1]), upper))
                break
        else:
            return f"the {len(bs)} leaves in x {reg[0]}, y {reg[1]} overlap or leave a gap"
    return None


def prove_region_cover(x: tuple[Fraction, Fraction], y: tuple[Fraction, Fraction],
                       leaves: Sequence[LeafBox]) -> Proved[RegionCover]:
    """Note 4. :class:`~roscert.errors.SpecError` if the leaves do not tile the closed region
    ``x × y``, a leaf's proof is not a kernel ``TargetError`` at rest containing the leaf, or no
    leaf is proved."""
    region = (_side((x[0], x[1], False), "region.x"), _side((y[0], y[1], False), "region.y"))
    boxes: list[tuple[Side, Side]] = []
    proved: list[tuple[Side, Side, TargetError]] = []
    unproved: list[tuple[Side, Side]] = []
    for i, leaf in enumerate(leaves):
        box = (_side(leaf.x, f"leaves[{i}].x"), _side(leaf.y, f"leaves[{i}].y"))
        if not (_inside(box[0], region[0]) and _inside(box[1], region[1])):
            raise SpecError(f"leaf {i} lies outside the region", field=f"leaves[{i}]",
                            allowed="boxes inside the region")
        boxes.append(box)
        if leaf.proof is None:
            unproved.append(box)
            continue
        if not isinstance(leaf.proof, Proved):
            raise SpecError(f"leaf {i}: {type(leaf.proof).__name__}", field=f"leaves[{i}].proof",
                            allowed="a kernel result Proved[TargetError] or None")
        c = leaf.proof.claim   # refuses a Proved the kernel did not issue
        if not isinstance(c, TargetError) or c.instant != "rest" or not (
                c.target_x.lo <= box[0][0] and box[0][1] <= c.target_x.hi
                and c.target_y.lo <= box[1][0] and box[1][1] <= c.target_y.hi):
            raise SpecError(f"leaf {i}: its proof is not about its targets at rest",
                            field=f"leaves[{i}].proof",
                            allowed="a TargetError at rest whose target box contains the leaf")
        proved.append((box[0], box[1], c))
    why = _tiles(region, boxes)
    if why is not None:
        raise SpecError(f"the leaves do not tile the region: {why}", field="leaves",
                        allowed="a partition of the region into half-open boxes")
    if not proved:
        raise SpecError("no leaf is proved", field="leaves", allowed="at least one proved leaf")
    claims = [c for _, _, c in proved]
    worst = max(claims, key=lambda c: c.distance)   # the first on ties
    claim = RegionCover(
        (QInterval(region[0][0], region[0][1]), QInterval(region[1][0], region[1][1])),
        worst.distance,
        QInterval(min(c.xp_err.lo for c in claims), max(c.xp_err.hi for c in claims)),
        QInterval(min(c.yp_err.lo for c in claims), max(c.yp_err.hi for c in claims)),
        tuple(unproved), worst, tuple(proved), len(boxes))
    return Proved(claim, "region-cover", _KERNEL_TOKEN)
