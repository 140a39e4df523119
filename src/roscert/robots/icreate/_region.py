"""Region certificates for the go-to-point program (design §3a last bullet): one proved bound on
the final-position error for **every** target of a rectangle, by branch-and-bound over sub-boxes
of targets (:func:`roscert.verify.branch_and_bound`).

Each sub-box is one task (:func:`prove_box`): the real program runs on the box
(``robot_pure_program`` on :class:`~roscert.verify.BoxField` balls; a sign branch it cannot
decide splits the box at ``y = 0``), its delays become intervals of rationals, the kernel proves
the rest box for the interval schedule (:func:`~roscert.verify.prove_reach`) and then bounds the
error against the box of targets (:func:`~roscert.verify.prove_target_error`). Boxes that touch
the disc ``|t| < min_radius`` (``nztp`` excludes the origin) are refined towards it and reported,
never dropped. Tasks run in this process or on Dask (:func:`roscert.distributed.run_chunks`)
with the same result. A Dask worker returns only data (no kernel result crosses processes): the
coordinator's kernel proves every final leaf again from its box, and the kernel's region-cover
rule (:func:`~roscert.verify.prove_region_cover`) checks that the leaves tile the region and
takes the maximum over all of them.
"""

from __future__ import annotations

import contextlib
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from math import isqrt  # integer square root (exact; no floats)
from typing import Any

from roscert.agents import QInterval
from roscert.errors import BranchUndecided, InputError, RoscertError
from roscert.geometry import Cart2D
from roscert.robots.icreate import _params, _program, _region_schedule, _specs
from roscert.robots.icreate._certify import params_json, sim_witness
from roscert.robots.icreate._params import ICreateParams
from roscert.robots.icreate._region_schedule import prove_leaf
from roscert.verify import (
    Bound,
    LeafBox,
    Outcome,
    Proved,
    RegionBox,
    RegionCover,
    Search,
    TargetError,
    binding,
    branch_and_bound,
    interval_json,
    prove_region_cover,
    q_str,
)

Q = Fraction

SCHEMA = "roscert.icreate-region-certificate/1"

MIN_RADIUS = Q(1, 10)
"""Default radius (metres) of the excluded disc around the start (``nztp``)."""

TOLERANCE = Q(1, 100)
"""Default refinement tolerance (metres): worst sub-box bound vs the bound at its centre."""

SPEC_MODULES = (_params, _specs, _region_schedule)
"""The modules a region certificate's ``specs_sha256`` names (as the target certificate's, with
the box instantiation ``_region_schedule`` for ``_schedule``)."""

REACH_BUDGET = 4000
"""Most bisections of one sub-box's reachability proof (:func:`prove_box`'s default)."""

Progress = Callable[[int, int], None]
"""``progress(done, total)``: sub-box evaluations finished and scheduled so far (the total grows
as boxes are split)."""


def _reach_tolerance(box: RegionBox) -> Fraction:
    """The kernel's refinement target for one sub-box: a fraction of the box's width (the box's
    own spread dominates below that), between 1/2000 m and 1/50 m."""
    return min(Q(1, 50), max(Q(1, 2000), box.max_width / 16))


def _touches_disc(box: RegionBox, radius: Fraction) -> tuple[bool, bool]:
    """(closure meets the open disc ``|t| < radius``, closure lies inside it), exactly."""
    near = Q(0)
    far = Q(0)
    for lo, hi in box.bounds:
        near += Q(0) if lo <= 0 <= hi else min(lo * lo, hi * hi)
        far += max(lo * lo, hi * hi)
    r2 = radius * radius
    return near < r2, far < r2


@dataclass(frozen=True)
class BoxResult:
    """A proved sub-box: the program's delay intervals (seconds) and the kernel's
    :class:`~roscert.verify.TargetError` proof (which holds the rest box); ``proof`` is ``None``
    in a result that came from another process (the coordinator proves it again)."""

    delays: tuple[QInterval, ...]
    proof: Proved[TargetError] | None


def _prove_leaf(box: RegionBox, params: ICreateParams, reach_budget: int
                ) -> tuple[tuple[QInterval, ...], Proved[TargetError]]:
    """The program on ``box`` and the kernel's error proof for its targets (raises
    :class:`~roscert.errors.BranchUndecided` when the program branches inside the box)."""
    x, y = box.bounds
    return prove_leaf(x, y, box.hi_open[1], params, tolerance=_reach_tolerance(box),
                      budget=reach_budget)


def prove_box(box: RegionBox, params: ICreateParams, min_radius: Fraction,
              min_excluded_width: Fraction, reach_budget: int = REACH_BUDGET, *,
              keep_proof: bool = True) -> Outcome[BoxResult]:
    """One branch-and-bound task (module-level so Dask workers can import it): the
    :class:`~roscert.verify.Outcome` for the targets of ``box`` (axes x, y in metres).
    ``keep_proof=False`` (a worker in another process): the payload holds no kernel result."""
    meets, inside = _touches_disc(box, min_radius)
    if meets:
        return Outcome("excluded", reason=f"touches |t| < {min_radius} m (nztp)",
                       refine=not inside and box.max_width > min_excluded_width)
    ylo, yhi = box.bounds[1]
    try:
        delays, err = _prove_leaf(box, params, reach_budget)
    except BranchUndecided as exc:
        at: tuple[int, Fraction] | None = None
        if exc.field in ("sign", "atan2") and ylo < 0 <= yhi:
            at = (1, Q(0))   # QSign(y, ·): y = 0 goes with y > 0
        return Outcome("split", reason=f"program branch undecided: {exc}", split_at=at)
    except (RoscertError, ArithmeticError) as exc:
        return Outcome("failed", reason=f"{type(exc).__name__}: {exc}", refine=True)
    c = err.claim
    # refine for the worst of the three bounds, so the X'/Y' hulls end up as tight as the distance
    value = max(c.distance, -c.xp_err.lo, c.xp_err.hi, -c.yp_err.lo, c.yp_err.hi)
    return Outcome("proved", value=value, payload=BoxResult(delays, err if keep_proof else None))


def _rational(value: Any, name: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (int, Fraction)):
        raise InputError(f"{name} must be an exact rational, got {value!r}", field=name,
                         allowed="int or Fraction (metres)")
    return Fraction(value)


def _box_json(box: RegionBox) -> dict[str, Any]:
    (xlo, xhi), (ylo, yhi) = box.bounds
    return {"x": [q_str(xlo), q_str(xhi)], "y": [q_str(ylo), q_str(yhi)],
            "y_open_above": box.hi_open[1], "x_open_above": box.hi_open[0]}


@dataclass(frozen=True)
class ICreateRegionCertificate(Bound):
    """The result of :func:`certify_region`.

    * ``label`` — computed from ``cover`` (the kernel's region-cover result: the leaves tile the
      region and the bound is the maximum over all of them): ``"proved"``: every sub-box outside
      the excluded zone has a kernel proof and the pipeline's witness (for the worst sub-box's
      centre) passed; ``"unknown"``: no passing witness, or some sub-box is not proved
      (``failures`` says which, why);
    * ``distance`` — proved upper bound (metres) of ``|rest position − target|`` over every
      target of the region outside the ``excluded`` boxes and every behaviour the specs allow;
    * ``xp_err``, ``yp_err`` — proved hull of ``X' − |t|`` and ``Y'`` at rest in each target's
      own frame (spec §2.5), metres;
    * ``worst`` — the sub-box with the largest bound and its proof; ``reference`` — the bound the
      same kernel proves for the single target at the centre of the worst probed sub-box (what
      refinement converges to: ``distance − reference`` is the price of the region);
    * ``proofs`` — every proved sub-box; ``excluded`` — sub-boxes touching ``|t| < min_radius``
      (reported, not certified); ``failures`` — sub-boxes left unproved, with the reason;
    * ``status`` — why the refinement stopped (``converged``: worst within ``tolerance`` of the
      reference; ``min_width``; ``budget``); ``evaluations``, ``rounds``, ``seconds``;
    * ``search`` — the settings that determine the refinement (``splits``, ``budget``,
      ``batch``: with ``tolerance`` and ``min_radius``, what ``roscert check-cert`` re-runs);
    * ``binding`` — :func:`roscert.verify.binding` of the program, the specs
      (:data:`SPEC_MODULES`) and the parameters.
    """

    region: tuple[QInterval, QInterval]
    min_radius: Fraction
    params: ICreateParams
    distance: Fraction | None
    xp_err: QInterval | None
    yp_err: QInterval | None
    worst: tuple[RegionBox, Proved[TargetError]] | None
    reference: tuple[RegionBox, Fraction] | None
    proofs: tuple[tuple[RegionBox, BoxResult], ...]
    excluded: tuple[tuple[RegionBox, str], ...]
    failures: tuple[tuple[RegionBox, str], ...]
    status: str
    tolerance: Fraction
    evaluations: int
    rounds: int
    search: dict[str, int]
    binding: dict[str, Any]
    seconds: float
    cover: Proved[RegionCover] | None = None

    @property
    def label(self) -> str:
        if self.cover is None:
            return "unknown"
        claim = self.cover.claim
        excluded = {(b.bounds, b.hi_open) for b, _ in self.excluded}
        if any(((x[:2], y[:2]), (x[2], y[2])) not in excluded for x, y in claim.unproved):
            return "unknown"   # a leaf is unproved for another reason than the excluded disc
        return self.cover.label

    @property
    def witness(self) -> Any:
        return None if self.cover is None else self.cover.witness

    def excluded_radius(self) -> Fraction:
        """A rational ``r`` such that every excluded box lies within ``|t| ≤ r`` (squared distances
        are exact; ``r`` is the smallest multiple of 10⁻⁶ m above the farthest corner)."""
        far = Q(0)
        for box, _ in self.excluded:
            far = max(far, sum((max(lo * lo, hi * hi) for lo, hi in box.bounds), Q(0)))
        step = 10**6
        return Fraction(_isqrt_ceil(far * step * step), step)

    def to_json(self, digits: int = 9, *, leaves: bool = True) -> dict[str, Any]:
        """JSON-ready dict in the style of :meth:`ICreateCertificate.to_json`: exact rationals as
        ``"p/q"``, intervals as outward-rounded decimals with the exact end points beside them.
        ``leaves`` lists every proved sub-box with its exact bound."""
        def iv(v: QInterval | None) -> Any:
            if v is None:
                return None
            return {"decimal": interval_json(v, digits), "exact": [q_str(v.lo), q_str(v.hi)]}

        worst: Any = None
        if self.worst is not None:
            box, proof = self.worst
            claim = proof.claim
            rest = claim.reach.boxes["rest"]
            worst = {**_box_json(box), "distance": q_str(claim.distance),
                     "xp_err": iv(claim.xp_err), "yp_err": iv(claim.yp_err),
                     "rest_box": {k: iv(v) for k, v in rest.coordinates().items()},
                     "rest_time": [q_str(rest.time.lo), q_str(rest.time.hi)],
                     "proof": {"method": proof.method, "reach_method": "unicycle-tube-integration",
                               "pieces": claim.reach.pieces,
                               "refinement_slack_m": q_str(claim.reach.slack)}}
        w = self.witness
        x, y = self.region
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "cps": "icreateMoveToLoc",
            "region": {"x": [q_str(x.lo), q_str(x.hi)], "y": [q_str(y.lo), q_str(y.hi)]},
            "min_radius": q_str(self.min_radius),
            "label": self.label,
            **self.binding,
            "assumptions": ["motorPrec0", "delayLargeEnough", "nztp (|t| >= min_radius)",
                            "speedTransErrTrans", "HwAgent", "SwSemantics",
                            "EOReliableDelivery with accDelDelay"],
            "not_assumed": {"ThetaErrLe90": "needed only by the paper's closed forms; the "
                                            "kernel's reachability proof covers every heading"},
            "property": "distance from the rest pose to the target, and the target-frame "
                        "errors X' - |t|, Y' at rest, for every target of the region outside "
                        "the excluded boxes",
            "distance_m": None if self.distance is None else {
                "upper": interval_json(QInterval(self.distance, self.distance), digits)[1],
                "exact": q_str(self.distance)},
            "xp_err": iv(self.xp_err),
            "yp_err": iv(self.yp_err),
            "worst_box": worst,
            "reference": None if self.reference is None else {
                "target": [q_str(self.reference[0].bounds[0][0]),
                           q_str(self.reference[0].bounds[1][0])],
                "distance": q_str(self.reference[1]),
                "meaning": "the bound proved for the single target at the centre of a worst "
                           "sub-box"},
            "boxes": {"proved": len(self.proofs), "excluded": len(self.excluded),
                      "failed": len(self.failures), "evaluations": self.evaluations,
                      "rounds": self.rounds},
            "excluded": {"count": len(self.excluded),
                         "within_radius": q_str(self.excluded_radius()),
                         "boxes": [{**_box_json(b), "reason": r} for b, r in self.excluded]},
            "failures": [{**_box_json(b), "reason": r} for b, r in self.failures],
            "refinement": {"status": self.status, "tolerance_m": q_str(self.tolerance),
                           **self.search},
            "witness": None if w is None else {
                "source": w.source, "ok": w.ok,
                "target": None if self.worst is None else [
                    q_str(c) for c in _centre(self.worst[0])],
                "violations": {k: list(v) for k, v in w.checks.items() if v}},
            "seconds": round(self.seconds, 6),
        }
        if leaves:
            out["leaves"] = [{**_box_json(b), "distance": q_str(_leaf_distance(r))}
                             for b, r in self.proofs]
        return out


def _leaf_distance(r: BoxResult) -> Fraction:
    assert r.proof is not None   # the coordinator proved every leaf it keeps
    return r.proof.claim.distance


def _isqrt_ceil(n: Fraction) -> int:
    """The least integer ``k`` with ``k² ≥ n`` (``n ≥ 0``)."""
    k = isqrt(n.numerator // n.denominator)
    while k * k < n:
        k += 1
    return k


def _centre(box: RegionBox) -> tuple[Fraction, Fraction]:
    return ((box.bounds[0][0] + box.bounds[0][1]) / 2, (box.bounds[1][0] + box.bounds[1][1]) / 2)


def certify_region(xmin: Fraction | int, xmax: Fraction | int, ymin: Fraction | int,
                   ymax: Fraction | int, params: ICreateParams | None = None, *,
                   min_radius: Fraction | int = MIN_RADIUS, tolerance: Fraction = TOLERANCE,
                   budget: int = 3000, splits: int = 8, batch: int = 32,
                   witness: bool = True,
                   workers: int | None = None, scheduler: str | None = None, client: Any = None,
                   progress: Progress | None = None) -> ICreateRegionCertificate:
    """Certify the go-to-point program for every target ``t`` of ``[xmin, xmax] × [ymin, ymax]``
    (metres, relative to the start pose) with ``|t| ≥ min_radius``: a proved bound on the
    distance between the rest position and ``t`` and on the target-frame errors, for all
    behaviours the specs allow (see :class:`ICreateRegionCertificate`).

    ``splits`` — initial sub-boxes per axis; ``tolerance`` — refine until the worst sub-box's
    bound is within this (metres) of the bound for the single target at its centre;
    ``budget`` — most sub-box evaluations; ``batch`` — most splits per round (fixed, so the
    result does not depend on the workers); ``witness`` — run the pipeline's own witness for one
    target (the worst sub-box's centre; ``False`` → ``unknown``); ``workers``/``scheduler``/``client`` — run the
    tasks on a Dask cluster (:func:`roscert.distributed.cluster`); ``progress(done, total)``.
    """
    start = time.perf_counter()
    if not isinstance(witness, bool):
        raise InputError(f"witness is a {type(witness).__name__}", field="witness",
                         allowed="True or False (the pipeline runs its own witness)")
    if params is None:
        from roscert.robots.icreate._params import DEFAULT_PARAMS

        params = DEFAULT_PARAMS
    x0, x1 = _rational(xmin, "xmin"), _rational(xmax, "xmax")
    y0, y1 = _rational(ymin, "ymin"), _rational(ymax, "ymax")
    for name, lo, hi in (("x", x0, x1), ("y", y0, y1)):
        if lo > hi:
            raise InputError(f"region {name}: min {lo} > max {hi}", field=f"region.{name}",
                             allowed="min <= max (metres)")
    r = _rational(min_radius, "min_radius")
    if r <= 0:
        raise InputError(f"min_radius must be > 0, got {r}", field="min_radius",
                         allowed="> 0 metres (nztp: the target is not the start)")
    tol = _rational(tolerance, "tolerance")
    if tol <= 0:
        raise InputError(f"tolerance must be > 0, got {tol}", field="tolerance",
                         allowed="> 0 metres")
    if isinstance(splits, bool) or not isinstance(splits, int) or splits < 1:
        raise InputError(f"splits must be an integer >= 1, got {splits!r}", field="splits",
                         allowed="integer >= 1")
    per_axis = (splits if x0 < x1 else 1, splits if y0 < y1 else 1)
    n_initial = per_axis[0] * per_axis[1]
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < n_initial:
        # checked before the grid is built: splits = 10^6 would be 10^12 sub-boxes
        raise InputError(f"budget {budget!r} is less than the {n_initial} initial sub-boxes of "
                         f"splits {splits} (one per axis of non-zero width)", field="budget",
                         allowed=f"an integer >= {n_initial}, or fewer splits")
    from roscert.distributed import cluster, grid, run_chunks

    cells = grid(((x0, x1), (y0, y1)), per_axis)
    initial = [_half_open(c, (x1, y1)) for c in cells]
    # the smallest box worth splitting: far below any useful tolerance, far above arb's noise
    min_width = Q(1, 2**20)
    target = cluster(scheduler, workers) if client is None else contextlib.nullcontext(client)
    with target as cl:
        # a worker in another process returns data only: no kernel result is transported
        task = functools.partial(prove_box, params=params, min_radius=r,
                                 min_excluded_width=r / 2, keep_proof=cl is None)
        mapper = functools.partial(run_chunks, client=cl)
        search: Search[BoxResult] = branch_and_bound(
            task, initial, tolerance=tol, budget=budget, batch=batch, min_width=min_width,
            run=mapper, on_progress=progress)
    return _certificate(search, params, (QInterval(x0, x1), QInterval(y0, y1)), r, tol,
                        witness, start, {"splits": splits, "budget": budget, "batch": batch})


def _half_open(cell: tuple[tuple[Fraction, Fraction], ...], top: tuple[Fraction, Fraction]
               ) -> RegionBox:
    """A grid cell open at every upper face the neighbouring cell covers (so the cells
    partition the region and the face ``y = 0`` belongs to the cell above, as ``QSign``)."""
    return RegionBox(cell, tuple(hi < t for (_, hi), t in zip(cell, top, strict=True)))


def _certificate(search: Search[BoxResult], params: ICreateParams,
                 region: tuple[QInterval, QInterval], radius: Fraction, tol: Fraction,
                 witness: bool, start: float, settings: dict[str, int]
                 ) -> ICreateRegionCertificate:
    excluded = [(b, o.reason) for b, o in search.of_kind("excluded")]
    failures = [(b, o.reason) for b, o in search.leaves if o.kind in ("failed", "split")]
    proofs: list[tuple[RegionBox, BoxResult]] = []
    leaves: list[LeafBox] = []
    for b, o in search.leaves:
        res = o.payload if o.kind == "proved" else None
        if res is not None and res.proof is None:   # from a worker: prove it here again
            res = BoxResult(*_prove_leaf(b, params, REACH_BUDGET))
        if res is not None:
            proofs.append((b, res))
        (xlo, xhi), (ylo, yhi) = b.bounds
        leaves.append(LeafBox((xlo, xhi, b.hi_open[0]), (ylo, yhi, b.hi_open[1]),
                              None if res is None else res.proof))
    distance = xp_err = yp_err = None
    worst: tuple[RegionBox, Proved[TargetError]] | None = None
    cover: Proved[RegionCover] | None = None
    if proofs:
        # the region's bound: the kernel's cover rule (tiling checked, maximum over all leaves)
        cover = prove_region_cover((region[0].lo, region[0].hi), (region[1].lo, region[1].hi),
                                   leaves)
        distance, xp_err, yp_err = cover.claim.distance, cover.claim.xp_err, cover.claim.yp_err
        wb = search.worst[0] if search.worst is not None else None
        wp = next((r.proof for b, r in proofs if b == wb), None)
        if wb is not None and wp is not None:
            if witness:
                cx, cy = _centre(wb)
                w = sim_witness(Cart2D(cx, cy), params)
                if w is not None:
                    cover = cover.with_witness(w)
                    wp = wp.with_witness(w)
            worst = (wb, wp)
    ref = None
    if search.reference is not None:
        ref = (search.reference[0], search.reference[1].value)
    return ICreateRegionCertificate(
        region, radius, params, distance, xp_err, yp_err, worst, ref, tuple(proofs),
        tuple(excluded), tuple(failures), search.status, tol, search.evaluations, search.rounds,
        settings, binding([_program], SPEC_MODULES, params_json(params)),
        time.perf_counter() - start, cover)


__all__ = ["MIN_RADIUS", "SCHEMA", "TOLERANCE", "BoxResult", "ICreateRegionCertificate", "Progress", "certify_region",
           "prove_box"]
