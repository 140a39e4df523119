"""KERNEL — from a reachability proof's time-indexed tube to statements about *all* times: the
swept tube of one robot, its placement in a world frame, and a lower bound on the distance
between two robots over the whole run (the paper's future work: several robots, §7).

Review notes (the argument)
---------------------------
1. **Input.** A :class:`~roscert.verify.Proved` :class:`UnicycleReach` with a ``rest`` box: its
   ``position_tube``/``heading_tube`` hold the proved position interval and heading bounds at
   every recorded time ``t_0 = 0 < t_1 < … < t_n = rest`` (every envelope breakpoint is among
   them, plus the ``samples`` asked for), and on ``(t_i, t_{i+1})`` the linear velocity ``v`` lies
   in the constant interval ``V_i`` of the ``"linear"`` envelope; the heading bounds are linear
   there (``_reach.py`` step 2), so ``θ`` lies in the hull of its bounds at the two ends.
2. **One piece.** With ``c = cos θ`` in ``trig_range`` of that hull, ``v·c`` lies in the product
   range ``[m, M]`` of ``V_i × [c_lo, c_hi]`` for every instant of the piece, so for
   ``s ∈ [t_i, t_{i+1}]``: ``x(s) − x(t_i) ∈ [min(0, m·h), max(0, M·h)]`` (``h = t_{i+1} − t_i``) and
   ``x(t_{i+1}) − x(s)`` in the same range. ``x(s)`` is in the intersection of the two shifted end
   intervals; the same for ``y`` with ``sin``. All products are arb balls whose outer ends are
   taken (``lower_q``/``upper_q``), so every rounding widens.
3. **After rest.** From ``rest`` on both velocities are 0 (exact stop, ``motorPrec0``), so the pose
   stays in the tube's last entry forever: the last piece holds for ``t ≥ rest``.
4. **Placement.** A robot's own frame (start at the origin, heading 0) sits in the world by an
   exact rotation ``(cos, sin)`` with ``cos² + sin² = 1`` (rationals, checked exactly) and an exact
   offset; interval arithmetic on rationals maps a box to a world box containing its image.
5. **Separation.** For every instant ``t`` there is a piece of each robot containing it; so the
   minimum over all pairs of time-overlapping pieces of the squared distance between their world
   boxes (exact rationals) is a lower bound on ``|p_a(t) − p_b(t)|²`` for every ``t ≥ 0``.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import arb, ctx

from roscert.agents import QInterval
from roscert.errors import SpecError, VerificationError
from roscert.verify._kernel._balls import (
    ball,
    lower_q,
    rational,
    rational_bounds,
    trig_range,
    upper_q,
)
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._reach import UnicycleReach

__all__ = ["Placement", "Separation", "SweptPiece", "SweptTube", "prove_sweep",
           "separation_bound"]

Q = Fraction


@dataclass(frozen=True)
class Placement:
    """Where a robot's own frame (it starts at its origin with heading 0) sits in the world:
    origin ``(x, y)`` in metres and rotation ``(cos, sin)`` of its initial heading, exact rationals
    with ``cos² + sin² = 1`` (e.g. ``(1, 0)`` east, ``(0, 1)`` north, ``(-1, 0)`` west,
    ``(3/5, 4/5)``)."""

    x: Fraction = Q(0)
    y: Fraction = Q(0)
    cos: Fraction = Q(1)
    sin: Fraction = Q(0)

    def __post_init__(self) -> None:
        for name in ("x", "y", "cos", "sin"):
            object.__setattr__(self, name, rational(getattr(self, name), f"placement.{name}"))
        if self.cos * self.cos + self.sin * self.sin != 1:
            raise SpecError(f"placement rotation ({self.cos}, {self.sin}) is not a unit vector",
                            field="placement.cos/sin", allowed="rationals with cos² + sin² = 1")

    def box(self, bx: QInterval, by: QInterval) -> tuple[QInterval, QInterval]:
        """A world box containing the image of the robot-frame box ``bx × by`` (metres)."""
        c, s = self.cos, self.sin

        def lin(a: Fraction, ix: QInterval, b: Fraction, iy: QInterval, off: Fraction
                ) -> QInterval:
            u = (a * ix.lo, a * ix.hi)
            w = (b * iy.lo, b * iy.hi)
            return QInterval(off + min(u) + min(w), off + max(u) + max(w))

        return lin(c, bx, -s, by, self.x), lin(s, bx, c, by, self.y)

    def point(self, px: Any, py: Any) -> tuple[Any, Any]:
        """The world image of a robot-frame point (rationals or arb balls)."""
        if isinstance(px, arb) or isinstance(py, arb):
            # Fraction * arb is not defined; balls of the exact coefficients keep containment
            c, s, x, y = (ball(v) for v in (self.cos, self.sin, self.x, self.y))
            return (x + c * px - s * py, y + s * px + c * py)
        return (self.x + self.cos * px - self.sin * py, self.y + self.sin * px + self.cos * py)


@dataclass(frozen=True)
class SweptPiece:
    """For **every** time ``t`` in ``time`` (seconds; with ``forever``: every ``t ≥ time.lo``) the
    robot-frame position is in ``x × y`` (metres) and the heading in ``theta`` (radians)."""

    time: QInterval
    x: QInterval
    y: QInterval
    theta: QInterval
    forever: bool = False

    def covers(self, t: Fraction) -> bool:
        return self.time.lo <= t and (self.forever or t <= self.time.hi)


@dataclass(frozen=True)
class SweptTube:
    """The claim of :func:`prove_sweep`: consecutive :class:`SweptPiece` s covering ``[0, ∞)``
    (the last holds from ``rest_time`` on) for every behaviour the reach proof's specs allow."""

    pieces: tuple[SweptPiece, ...]
    rest_time: Fraction

    def extent(self, placement: Placement = Placement()) -> tuple[QInterval, QInterval]:
        """World ``x`` and ``y`` hulls over all time (metres)."""
        boxes = [placement.box(p.x, p.y) for p in self.pieces]
        return (QInterval(min(b[0].lo for b in boxes), max(b[0].hi for b in boxes)),
                QInterval(min(b[1].lo for b in boxes), max(b[1].hi for b in boxes)))

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """Witness poses named ``"t=<p/q>"`` (robot frame, at that time) that lie certainly
        outside every piece covering their time."""
        out: list[str] = []
        for name, pose in witness.poses.items():
            if not name.startswith("t="):
                continue
            t = Fraction(name[2:])
            ok = False
            for p in self.pieces:
                if not p.covers(t):
                    continue
                inside = True
                for val, iv in ((pose[0], p.x), (pose[1], p.y)):
                    lo, hi = rational_bounds(val, "witness pose")
                    if hi < iv.lo or lo > iv.hi:
                        inside = False
                ok = ok or inside
            if not ok:
                out.append(f"pose at {name} is outside the swept tube")
        return out


def _prod_range(v: tuple[arb, arb], f_lo: arb, f_hi: arb) -> tuple[Fraction, Fraction]:
    """Rationals below/above ``v·f`` over the box ``[v₀, v₁] × [f_lo, f_hi]``."""
    ps = (v[0] * f_lo, v[0] * f_hi, v[1] * f_lo, v[1] * f_hi)
    return (min(lower_q(p) for p in ps), max(upper_q(p) for p in ps))


def prove_sweep(proof: Proved[UnicycleReach], *, prec: int = 96) -> Proved[SweptTube]:
    """The swept tube of a unicycle reach proof that has a ``rest`` box (module notes 1–3).
    The result carries the reach proof's witness (if any)."""
    if not isinstance(proof, Proved) or not isinstance(proof.claim, UnicycleReach):
        raise SpecError("prove_sweep needs a Proved[UnicycleReach]", field="proof",
                        allowed="the result of prove_reach")
    claim = proof.claim
    if "rest" not in claim.boxes:
        raise SpecError("the reach proof has no rest box", field="proof",
                        allowed="prove_reach(..., rest=True)")
    tube, heading = claim.position_tube, claim.heading_tube
    if [t for t, _, _ in tube] != [t for t, _, _ in heading]:
        raise VerificationError("position and heading tubes are recorded at different times",
                                field="proof", allowed="a tube from prove_reach")
    rest_time = claim.boxes["rest"].time.hi
    if tube[-1][0] != rest_time:
        raise VerificationError(f"the tube ends at {tube[-1][0]}, not at rest {rest_time}",
                                field="proof", allowed="a tube recorded up to rest")
    env = claim.envelopes["linear"]
    pieces: list[SweptPiece] = []
    with ctx.workprec(prec):
        half_pi = arb.pi() / 2
        for i in range(len(tube) - 1):
            a, xa, ya = tube[i]
            b, xb, yb = tube[i + 1]
            h = b - a
            if h <= 0:
                continue
            _, tla, tha = heading[i]
            _, tlb, thb = heading[i + 1]
            th = QInterval(min(tla, tlb), max(tha, thb))
            v = env.bounds_at((a + b) / 2)
            lo_b, hi_b = ball(th.lo), ball(th.hi)
            sa, ca = lo_b.sin_cos()
            sb, cb = hi_b.sin_cos()
            c_lo, c_hi, s_lo, s_hi = trig_range(lo_b, hi_b, sa, ca, sb, cb, arb(0), half_pi)
            vb = (ball(v.lo), ball(v.hi))
            pieces_xy: list[QInterval] = []
            for (m, mm), ia, ib, coord in ((_prod_range(vb, c_lo, c_hi), xa, xb, "x"),
                                           (_prod_range(vb, s_lo, s_hi), ya, yb, "y")):
                d_lo, d_hi = min(Q(0), m * h), max(Q(0), mm * h)
                lo = max(ia.lo + d_lo, ib.lo - d_hi)
                hi = min(ia.hi + d_hi, ib.hi - d_lo)
                if lo > hi:   # both enclosures are sound, so they must meet
                    raise VerificationError(f"{coord}: inconsistent tube on [{a}, {b}]",
                                            field="proof", allowed="a sound reach proof")
                pieces_xy.append(QInterval(lo, hi))
            pieces.append(SweptPiece(QInterval(a, b), pieces_xy[0], pieces_xy[1], th))
    t_n, xn, yn = tube[-1]
    _, tln, thn = heading[-1]
    pieces.append(SweptPiece(QInterval.point(t_n), xn, yn, QInterval(tln, thn), forever=True))
    return Proved(SweptTube(tuple(pieces), rest_time), "swept-tube", _KERNEL_TOKEN,
                  proof.witness)


@dataclass(frozen=True)
class Separation:
    """The claim of :func:`separation_bound`: for every time ``t ≥ 0`` and every behaviour the
    specs allow, ``|p_a(t) − p_b(t)|² ≥ min_sq`` (metres², world frame, robot centres).
    ``closest`` is the pair of time intervals (of ``a``, of ``b``) where the bound is attained;
    ``pairs`` the number of time-overlapping piece pairs compared."""

    min_sq: Fraction
    closest: tuple[QInterval, QInterval]
    pairs: int
    placements: tuple[Placement, Placement]

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """Instants ``t`` with world poses ``"a@t=<p/q>"`` and ``"b@t=<p/q>"`` certainly closer
        than the proved bound."""
        out: list[str] = []
        for name, pa in witness.poses.items():
            if not name.startswith("a@"):
                continue
            pb = witness.poses.get("b@" + name[2:])
            if pb is None:
                continue
            dx = [rational_bounds(p[0], "witness pose") for p in (pa, pb)]
            dy = [rational_bounds(p[1], "witness pose") for p in (pa, pb)]
            gx = max(Q(0), dx[0][0] - dx[1][1], dx[1][0] - dx[0][1])
            gy = max(Q(0), dy[0][0] - dy[1][1], dy[1][0] - dy[0][1])
            ux = max(dx[0][1] - dx[1][0], dx[1][1] - dx[0][0])
            uy = max(dy[0][1] - dy[1][0], dy[1][1] - dy[0][0])
            if ux * ux + uy * uy < self.min_sq:
                out.append(f"at {name[2:]} the witness robots are closer "
                           f"(<= {float(ux * ux + uy * uy):.6g} m²) than the proved "
                           f"{float(self.min_sq):.6g} m² (gap {gx}, {gy})")
        return out


def _overlap(p: SweptPiece, q: SweptPiece) -> bool:
    return (p.time.lo <= q.time.hi or q.forever) and (q.time.lo <= p.time.hi or p.forever)


def separation_bound(a: Proved[SweptTube], placement_a: Placement, b: Proved[SweptTube],
                     placement_b: Placement) -> Proved[Separation]:
    """A proved lower bound on the squared distance between two robots' centres over all time
    (module note 5). The result has no witness; attach one with ``with_witness``."""
    for name, p in (("a", a), ("b", b)):
        if not isinstance(p, Proved) or not isinstance(p.claim, SweptTube):
            raise SpecError(f"separation_bound needs Proved[SweptTube] for {name}", field=name,
                            allowed="the result of prove_sweep")
    pa: Sequence[SweptPiece] = a.claim.pieces
    pb: Sequence[SweptPiece] = b.claim.pieces
    wa = [placement_a.box(p.x, p.y) for p in pa]
    wb = [placement_b.box(p.x, p.y) for p in pb]
    best: Fraction | None = None
    closest = (pa[0].time, pb[0].time)
    pairs = 0
    i = j = 0
    while i < len(pa) and j < len(pb):
        if _overlap(pa[i], pb[j]):
            pairs += 1
            (ax, ay), (bx, by) = wa[i], wb[j]
            gx = max(Q(0), ax.lo - bx.hi, bx.lo - ax.hi)
            gy = max(Q(0), ay.lo - by.hi, by.lo - ay.hi)
            d2 = gx * gx + gy * gy
            if best is None or d2 < best:
                best, closest = d2, (pa[i].time, pb[j].time)
        # advance the piece that ends first (a forever piece never ends)
        end_a = None if pa[i].forever else pa[i].time.hi
        end_b = None if pb[j].forever else pb[j].time.hi
        if end_a is None and end_b is None:
            break
        if end_b is None or (end_a is not None and end_a <= end_b):
            i += 1
        else:
            j += 1
    assert best is not None   # the first pieces both start at 0, so they overlap
    return Proved(Separation(best, closest, pairs, (placement_a, placement_b)),
                  "swept-tube-separation", _KERNEL_TOKEN)
