"""Campaigns for one iCreate target: many admissible runs compared with the target's certificate
(a **tested** claim, design §3, and the other half of the tightness ratio, design §3a).

Two engines, the same three plants (``nominal``, ``random``, ``adversarial``):

* ``exact`` — the discrete-event simulator (:func:`roscert.sim.simulate`) on the CPS
  ``icreateMoveToLoc`` (:func:`~roscert.robots.icreate.icreate_cps`). Every run is checked with
  ``CPS.check``; its pose at ``mt3`` and at rest is read from the run's exact physics as 128-bit
  arb balls and compared with the proved boxes **without tolerance**: an enclosure is certainly
  inside, certainly outside (an *escape*), or straddles a face (*undecided*; counted, never
  hidden). The adversarial plant of run ``seed`` pushes ``lin_vel``, ``omega`` and the timing in
  the directions ``ADVERSARIAL_CORNERS[seed % 12]`` (choices it does not name: seeded random
  corners), so consecutive seeds cover every corner.
* ``vectorised`` — :func:`roscert.sim.unicycle_campaign` (numpy floats) over the same kernel
  inputs (:func:`~roscert.robots.icreate.schedule_for`: receive-time intervals and ``changesTo``
  envelopes), chunked by :func:`roscert.distributed.unicycle_campaign_chunked` so that one process
  and a Dask cluster give the same runs; tens of thousands of runs per second. With the
  adversarial plant it adds the objective-directed bang-bang search
  (:func:`~roscert.robots.icreate.adversarial_spread`, ``directed_runs``), which reaches the faces.

Float tolerance (float engines only). A float pose is a sum of ``float_steps`` rounded terms, so it
can lie a few ulps per term beyond the exact value — the directed search, stepping its heading
~10³ times, ends up to ~400 ulps (≈1e-13 rad) past a proved face it touches. A float value
counts as an escape only when it is more than ``FLOAT_ULPS_PER_STEP · float_steps ·
ulp(max(1, |face|))`` outside (:meth:`ICreateCampaign.tolerance`; ``float_steps`` is an upper
bound on the rounded terms of each engine, recorded in the result). Exact runs get no tolerance.
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

import numpy as np
from flint import arb, ctx, fmpq

from roscert.errors import InputError
from roscert.geometry import Cart2D
from roscert.robots.icreate._adversary import adversarial_spread
from roscert.robots.icreate._certify import ICreateCertificate, _as_target
from roscert.robots.icreate._params import ICreateParams
from roscert.robots.icreate._schedule import schedule_for
from roscert.robots.icreate._specs import MOVABLEBASE, icreate_cps

PLANTS = ("nominal", "random", "adversarial")
"""Plant names, as :data:`roscert.sim.PLANTS`."""
ENGINES = ("exact", "vectorised")
"""``exact`` — discrete-event simulator, checked runs; ``vectorised`` — numpy float campaign."""
COORDS = ("x", "y", "theta", "xp", "yp", "phi")
"""World frame ``x``, ``y`` (m), ``theta`` (rad); target frame ``xp`` = X', ``yp`` = Y' (m),
``phi`` = θ − idealθ (rad)."""
FLOAT_ULPS_PER_STEP = 4
"""Float tolerance per rounded term (see the module notes)."""
ADVERSARIAL_CORNERS: tuple[tuple[int, int, int], ...] = tuple(
    itertools.product((1, -1), (1, -1), (1, -1, 0)))
"""``(lin_vel, omega, timing)`` directions of the exact adversarial run with ``seed % 12``."""
DIRECTED_STEP = 0.05
"""Decision grid (seconds) of the directed adversary in vectorised adversarial campaigns."""

_PREC = 128


# -- exact runs ----------------------------------------------------------------------------------

def _q_of(ball: arb) -> Fraction:
    """The exact rational value of an exact arb (an end point of a ball)."""
    m, e = ball.mid().man_exp()
    mi, ei = int(m), int(e)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


def _enclosure(ball: arb) -> tuple[Fraction, Fraction]:
    return _q_of(ball.lower()), _q_of(ball.upper())


def _exact_coords(pose: tuple[arb, arb, Fraction], target: Cart2D[Fraction]
                  ) -> dict[str, tuple[Fraction, Fraction]]:
    """Rational enclosures of the six coordinates of an exact pose (x, y balls, exact θ)."""
    x, y, th = pose
    with ctx.workprec(_PREC):
        tx = arb(fmpq(target.x.numerator, target.x.denominator))
        ty = arb(fmpq(target.y.numerator, target.y.denominator))
        norm = (tx * tx + ty * ty).sqrt()
        th_ball = arb(fmpq(th.numerator, th.denominator))
        xp = (tx * x + ty * y) / norm
        yp = (tx * y - ty * x) / norm
        phi = th_ball - arb.atan2(ty, tx)
        out = {"x": _enclosure(x), "y": _enclosure(y), "xp": _enclosure(xp), "yp": _enclosure(yp),
               "phi": _enclosure(phi)}
    out["theta"] = (th, th)
    return {k: out[k] for k in COORDS}


def _exact_plant(plant: str, seed: int) -> Any:
    from roscert.sim import AdversarialPlant, NominalPlant, Objective, RandomPlant

    if plant == "nominal":
        return NominalPlant()
    if plant == "random":
        return RandomPlant(seed=seed)
    v, w, timing = ADVERSARIAL_CORNERS[seed % len(ADVERSARIAL_CORNERS)]
    return AdversarialPlant(Objective({"lin_vel": v, "omega": w}, timing=timing), seed=seed)


@dataclass(frozen=True)
class ExactRun:
    """One discrete-event run of the campaign.

    * ``seed`` — the plant's seed; ``violations`` — ``CPS.check``'s failures, checker → texts
      (empty: the run satisfies every spec, i.e. it is **checked**);
    * ``poses`` — instant (``"mt3"``, ``"rest"``) → coordinate → ``(lo, hi)`` exact rationals that
      certainly contain the run's pose (the robot's receipt of the last stop, and ``reacTime``
      after it, when it is at rest);
    * ``execution`` — the :class:`~roscert.cps.Execution`, when the campaign kept it (plots).
    """

    seed: int
    violations: Mapping[str, tuple[str, ...]]
    poses: Mapping[str, Mapping[str, tuple[Fraction, Fraction]]]
    execution: Any = None

    @property
    def ok(self) -> bool:
        return not self.violations


def exact_runs(target: Cart2D[Fraction] | tuple[Any, Any], params: ICreateParams, plant: str,
               keep: bool, seeds: range) -> list[ExactRun]:
    """One simulated and ``CPS.check``-ed run of ``icreateMoveToLoc`` per seed (a chunk of an
    exact campaign: a plain function of its arguments, so a Dask worker computes the same runs);
    ``keep`` keeps the executions."""
    from roscert.sim import InfeasibleRun, simulate

    tgt = _as_target(target)
    cps = icreate_cps(tgt, params)
    out = []
    for s in seeds:
        try:
            ex = simulate(cps, _exact_plant(plant, s))
        except InfeasibleRun as exc:
            out.append(ExactRun(s, {"infeasible": (str(exc),)}, {}))
            continue
        rep = cps.check(ex)
        viol = {k: tuple(str(v) for v in vs) for k, vs in rep.violations.items() if vs}
        recvs = [e for e in ex.trace.at(MOVABLEBASE) if e.is_receive]
        poses: dict[str, dict[str, tuple[Fraction, Fraction]]] = {}
        if len(recvs) == 4:
            t3 = recvs[3].time
            poses["mt3"] = _exact_coords(ex.physics.pose(t3), tgt)
            poses["rest"] = _exact_coords(ex.physics.pose(t3 + params.reac_time), tgt)
        else:
            viol["exercises"] = (f"the robot received {len(recvs)} of the 4 commands",)
        out.append(ExactRun(s, viol, poses, ex if keep else None))
    return out


# -- float runs ----------------------------------------------------------------------------------

def _float_inputs(cert: ICreateCertificate) -> dict[str, Any]:
    """The kernel's schedule for the certificate's target, as floats for a numpy campaign."""
    _, s = schedule_for(cert.target, cert.params)
    cmds = s.commands
    return {"commands": [(float(c.linear), float(c.angular)) for c in cmds],
            "times": [(float(c.receive.lo), float(c.receive.hi)) for c in cmds],
            "reac_time": float(s.reaction_time),
            "eps": [(float(c.eps_linear), float(c.eps_angular)) for c in cmds],
            "t_end": float(cmds[-1].receive.hi + s.reaction_time),
            "w_max": max(abs(float(c.angular)) + float(c.eps_angular) for c in cmds)}


def _vectorised_steps(inputs: Mapping[str, Any]) -> int:
    """Upper bound on the rounded terms summed into a pose coordinate by ``unicycle_campaign``:
    per command phase 5 smooth sub-intervals × ``m`` Gauss–Legendre panels × 9 terms, plus the
    heading's closed-form pieces (``m`` as the campaign chooses it, bounded over the horizon)."""
    phases = len(inputs["commands"]) + 1
    m = math.ceil(float(inputs["w_max"]) * float(inputs["t_end"]) / 0.5) + 1
    return int(phases * (5 * m * 9 + 10))


def _directed_steps(inputs: Mapping[str, Any], step: float) -> int:
    """Upper bound on the sequential float steps of ``adversarial_spread`` (its time grid plus
    a break at each receive and each reaction-time end)."""
    return math.ceil(float(inputs["t_end"]) / step) + 3 * len(inputs["commands"]) + 2


def _float_coords(x: np.ndarray, y: np.ndarray, th: np.ndarray, target: Cart2D[Fraction]
                  ) -> dict[str, np.ndarray]:
    a = math.atan2(float(target.y), float(target.x))
    ca, sa = math.cos(a), math.sin(a)
    return {"x": x, "y": y, "theta": th, "xp": ca * x + sa * y, "yp": ca * y - sa * x,
            "phi": th - a}


def float_tolerance(face: float, steps: int) -> float:
    """How far (m or rad) a float value summed from ``steps`` rounded terms may lie beyond the
    exact ``face`` before it counts as an escape: ``FLOAT_ULPS_PER_STEP · steps ·
    ulp(max(1, |face|))``."""
    return FLOAT_ULPS_PER_STEP * steps * float(np.spacing(max(1.0, abs(face))))


# -- the campaign --------------------------------------------------------------------------------

@dataclass(frozen=True)
class ICreateCampaign:
    """The result of :func:`run_campaign` for one certificate.

    * ``plant``, ``engine``, ``runs`` (and ``directed_runs`` of the directed adversary), ``seed``;
    * ``extremes`` — instant (``"rest"``; ``"mt3"`` when the engine observes it) → coordinate →
      observed ``(min, max)`` as floats (exact runs: the nearest floats to their enclosures);
    * ``escapes`` — runs that left a proved box (exact: certainly; float: by more than
      :meth:`tolerance`); ``undecided`` — exact runs whose enclosure straddles a face;
      ``spec_failures`` — exact runs ``CPS.check`` rejected (a simulator bug: such a run says
      nothing about the certificate);
    * ``excess`` — instant → coordinate → the farthest any run went beyond a face (0: none);
    * ``float_steps`` / ``directed_steps`` — the rounded-term bounds of the tolerance;
    * ``seconds`` — wall time; ``executions`` — the kept exact runs (for plots);
    * ``density`` — vectorised engine: where the runs ended at rest, a
      :class:`roscert.report.PositionDensity` on a fixed grid around the proved box at rest
      (target frame; bounded memory whatever ``runs``), drawn on the certificate page.
    """

    target: Cart2D[Fraction]
    plant: str
    engine: str
    runs: int
    seed: int
    extremes: Mapping[str, Mapping[str, tuple[float, float]]]
    escapes: int
    undecided: int
    spec_failures: int
    excess: Mapping[str, Mapping[str, float]]
    seconds: float
    directed_runs: int = 0
    float_steps: int = 0
    directed_steps: int = 0
    executions: tuple[Any, ...] = field(default=(), repr=False, compare=False)
    density: Any = field(default=None, repr=False, compare=False)

    @property
    def label(self) -> str:
        """``tested`` (no run left a proved box) or ``refuted``; never ``proved``."""
        return "refuted" if self.escapes else "tested"

    @property
    def ok(self) -> bool:
        """No escape, nothing undecided, every exact run admissible."""
        return not (self.escapes or self.undecided or self.spec_failures)

    @property
    def runs_per_second(self) -> float:
        return (self.runs + self.directed_runs) / self.seconds if self.seconds > 0 else math.inf

    def tolerance(self, face: float, *, directed: bool = False) -> float:
        """:func:`float_tolerance` of this campaign's float engine (or of its directed
        adversary) at ``face``; 0 for exact runs."""
        return float_tolerance(face, self.directed_steps if directed else self.float_steps)

    def tightness(self, cert: ICreateCertificate, instant: str = "rest"
                  ) -> dict[str, float | None]:
        """Per coordinate: proved width / observed spread at ``instant`` (≥ 1 when both are
        right; close to 1 when the proof is as tight as the adversary; ``None`` for no spread)."""
        box = (cert.final_box if instant == "rest" else cert.event_boxes[instant]).coordinates()
        out: dict[str, float | None] = {}
        for c, (lo, hi) in self.extremes[instant].items():
            out[c] = float(box[c].width) / (hi - lo) if hi > lo else None
        return out

    def to_json(self, cert: ICreateCertificate | None = None) -> dict[str, Any]:
        """JSON-ready summary (observed numbers are floats: a campaign is **tested**)."""
        out: dict[str, Any] = {
            "label": self.label, "plant": self.plant, "engine": self.engine, "runs": self.runs,
            "directed_runs": self.directed_runs, "seed": self.seed,
            "target": [str(self.target.x), str(self.target.y)],
            "observed": {i: {c: {"min": lo, "max": hi} for c, (lo, hi) in e.items()}
                         for i, e in self.extremes.items()},
            "escapes": self.escapes, "undecided": self.undecided,
            "spec_failures": self.spec_failures,
            "excess": {i: dict(e) for i, e in self.excess.items()},
            "float_tolerance": (None if self.engine == "exact" else
                                {"ulps_per_step": FLOAT_ULPS_PER_STEP,
                                 "float_steps": self.float_steps,
                                 "directed_steps": self.directed_steps}),
            "seconds": round(self.seconds, 6),
            "runs_per_second": round(self.runs_per_second, 1),
        }
        if cert is not None:
            out["tightness"] = {i: self.tightness(cert, i) for i in self.extremes}
        return out

    def summary(self, cert_json: Mapping[str, Any], instant: str = "rest") -> Any:
        """The campaign as a :class:`roscert.report.CampaignSummary` against a certificate's JSON
        (observed range beside the proved interval, tightness per coordinate)."""
        from roscert.report import campaign_from_extremes

        what = {"nominal": "nominal plant", "random": "random within spec",
                "adversarial": "adversarial (bang-bang corners"
                               + (" + directed search)" if self.directed_runs else ")")}[self.plant]
        return campaign_from_extremes(cert_json, self.extremes[instant],
                                      runs=self.runs + self.directed_runs,
                                      plant=f"{what}, {self.engine} engine", instant=instant,
                                      violations=self.escapes, seed=self.seed)


def _check_args(plant: str, engine: str, runs: int, seed: int) -> None:
    if plant not in PLANTS:
        raise InputError(f"unknown plant {plant!r}", field="plant", allowed=", ".join(PLANTS))
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}", field="engine", allowed=", ".join(ENGINES))
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise InputError(f"runs must be an integer >= 1, got {runs!r}", field="runs",
                         allowed="integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}", field="seed",
                         allowed="integer >= 0")


def _boxes(cert: ICreateCertificate) -> dict[str, Mapping[str, Any]]:
    return {"rest": cert.final_box.coordinates(), "mt3": cert.mt3_box.coordinates()}


def _exact_campaign(cert: ICreateCertificate, plant: str, runs: int, seed: int, keep: int,
                    target: Mapping[str, Any], on_done: Callable[[int], None] | None
                    ) -> tuple[dict[str, Any], int, int, int, dict[str, dict[str, float]],
                               tuple[Any, ...]]:
    from roscert.distributed import map_seed_ranges

    local = target.get("workers") is None and target.get("scheduler") is None
    fn = functools.partial(exact_runs, cert.target, cert.params, plant, local and keep > 0)
    done = map_seed_ranges(fn, seed, runs, chunk_size=1 if local else 4, on_done=on_done,
                           **target)
    boxes = _boxes(cert)
    lo: dict[str, dict[str, Fraction]] = {i: {} for i in boxes}
    hi: dict[str, dict[str, Fraction]] = {i: {} for i in boxes}
    excess = {i: dict.fromkeys(COORDS, 0.0) for i in boxes}
    escapes = undecided = failures = 0
    for r in done:
        if not r.ok:
            failures += 1
        escaped = straddled = False
        for inst, coords in r.poses.items():
            for c, (a, b) in coords.items():
                iv = boxes[inst][c]
                lo[inst][c] = min(a, lo[inst].get(c, a))
                hi[inst][c] = max(b, hi[inst].get(c, b))
                if b < iv.lo or a > iv.hi:
                    escaped = True
                elif a < iv.lo or b > iv.hi:
                    straddled = True
                beyond = max(iv.lo - a, b - iv.hi, Fraction(0))
                excess[inst][c] = max(excess[inst][c], float(beyond))
        escapes += escaped
        undecided += straddled and not escaped
    # observed values are not claims (the escape decisions above are exact): nearest floats,
    # so that identical runs show no spread
    extremes = {i: {c: (float(lo[i][c]), float(hi[i][c])) for c in COORDS}
                for i in boxes if lo[i]}
    kept = tuple(r.execution for r in done if r.execution is not None)[:keep]
    return extremes, escapes, undecided, failures, excess, kept


def run_campaign(cert: ICreateCertificate, plant: str = "adversarial", runs: int = 1000, *,
                 seed: int = 0, engine: str = "vectorised", directed: bool | None = None,
                 chunk_size: int | None = None, workers: int | None = None,
                 scheduler: str | None = None, on_done: Callable[[int], None] | None = None,
                 keep: int = 0) -> ICreateCampaign:
    """``runs`` admissible runs of the certificate's target and parameters with ``plant``,
    compared with its proved boxes (see the module notes for the engines and the tolerance).

    ``seed`` fixes the runs (exact: seeds ``seed … seed + runs − 1``; vectorised: chunk ``k`` of
    ``chunk_size`` runs draws from the ``k``-th child of ``SeedSequence(seed)``), whether they
    run here or on Dask (``workers`` local processes or ``scheduler`` address).
    ``directed`` (vectorised adversarial only, default on) adds the directed adversary.
    ``on_done(k)`` is told each finished chunk's number of runs; ``keep`` keeps that many exact
    executions (in-process only) for plots.
    """
    _check_args(plant, engine, runs, seed)
    t0 = time.perf_counter()
    boxes = _boxes(cert)
    if engine == "exact":
        if directed:
            raise InputError("the directed adversary is a float search", field="directed",
                             allowed="None or False with engine='exact'")
        ex_ext, escapes, undecided, failures, ex_excess, kept = _exact_campaign(
            cert, plant, runs, seed, keep, {"workers": workers, "scheduler": scheduler}, on_done)
        return ICreateCampaign(cert.target, plant, engine, runs, seed, ex_ext, escapes,
                               undecided, failures, ex_excess, time.perf_counter() - t0,
                               executions=kept)
    from roscert.distributed import DEFAULT_CHUNK, unicycle_campaign_chunked

    inputs = _float_inputs(cert)
    res = unicycle_campaign_chunked(inputs["commands"], inputs["times"], inputs["reac_time"],
                                    inputs["eps"], runs, inputs["t_end"], strategy=plant,
                                    seed=seed, chunk_size=chunk_size or DEFAULT_CHUNK,
                                    on_done=on_done, workers=workers, scheduler=scheduler)
    steps = _vectorised_steps(inputs)
    density = _final_density(cert, plant, runs, res.x, res.y)
    vals = _float_coords(res.x, res.y, res.theta, cert.target)
    out_mask = np.zeros(runs, dtype=bool)
    extremes: dict[str, dict[str, tuple[float, float]]] = {"rest": {}}
    excess: dict[str, dict[str, float]] = {"rest": {}}
    for c in COORDS:
        iv = boxes["rest"][c]
        f_lo, f_hi = float(iv.lo), float(iv.hi)
        v = vals[c]
        out_mask |= (v < f_lo - float_tolerance(f_lo, steps)) | (
            v > f_hi + float_tolerance(f_hi, steps))
        extremes["rest"][c] = (float(v.min()), float(v.max()))
        excess["rest"][c] = max(0.0, f_lo - float(v.min()), float(v.max()) - f_hi)
    escapes = int(out_mask.sum())
    n_directed = d_steps = 0
    if directed is None:
        directed = plant == "adversarial"
    if directed:
        if plant != "adversarial":
            raise InputError("the directed adversary belongs to the adversarial plant",
                             field="directed", allowed="None or False unless plant='adversarial'")
        adv = adversarial_spread(cert.target, cert.params, step=DIRECTED_STEP)
        n_directed, d_steps = adv.runs, _directed_steps(inputs, DIRECTED_STEP)
        for inst, ext in adv.extremes.items():
            extremes.setdefault(inst, {})
            excess.setdefault(inst, dict.fromkeys(COORDS, 0.0))
            for c, (a, b) in ext.items():
                iv = boxes[inst][c]
                f_lo, f_hi = float(iv.lo), float(iv.hi)
                # the directed search returns extremes only: one escape per face it crosses
                escapes += (a < f_lo - float_tolerance(f_lo, d_steps)) + (
                    b > f_hi + float_tolerance(f_hi, d_steps))
                old = extremes[inst].get(c, (a, b))
                extremes[inst][c] = (min(a, old[0]), max(b, old[1]))
                excess[inst][c] = max(excess[inst][c], f_lo - a, b - f_hi, 0.0)
    return ICreateCampaign(cert.target, plant, engine, runs, seed, extremes, escapes, 0, 0,
                           excess, time.perf_counter() - t0, directed_runs=n_directed,
                           float_steps=steps, directed_steps=d_steps, density=density)


def _final_density(cert: ICreateCertificate, plant: str, runs: int, x: np.ndarray,
                   y: np.ndarray) -> Any:
    """Where the vectorised runs ended at rest (world ``x``, ``y`` in metres), binned on a grid
    around the proved box at rest in the target frame (a picture, not a claim)."""
    from roscert.report import PositionDensity, plot_box_from_pose_box

    box = plot_box_from_pose_box(cert.final_box, label="tested", frame="target",
                                 reference=(cert.target.x, cert.target.y))
    d = PositionDensity.around(box, runs, name=f"final positions at rest of {runs} "
                                               f"vectorised {plant} runs")
    d.add(x, y)
    return d


# -- the certificate page ------------------------------------------------------------------------

_RUN_KINDS: dict[str, Literal["nominal", "random", "adversarial"]] = {"nominal": "nominal", "random": "random",
                                       "adversarial": "adversarial"}

def write_certificate_report(directory: str | Path, cert: ICreateCertificate, *,
                             campaigns: Sequence[ICreateCampaign] = (),
                             runs: Sequence[tuple[str, Any]] = (),
                             notes: Sequence[str] = ()) -> Path:
    """Write the certificate's HTML page (``directory/index.html``) and ``certificate.json`` via
    :mod:`roscert.report`: the numbers with their labels, a plot of the witness (nominal) run and
    the given ``runs`` (``(kind, execution)``, kind ``"adversarial"``/``"random"``/``"nominal"``)
    with the proved boxes at rest and at ``mt3``, the paper's box and the target, the witness's
    message-sequence diagram, and each campaign against the box at rest. Returns the page's path.
    """
    from roscert.report import (
        Picture,
        page_from_certificate,
        plot_boxes_from_certificate,
        polyline_from_execution,
        sequence_svg,
        trajectory_png,
        write_report,
    )

    data = cert.to_json()
    boxes, paper, target = plot_boxes_from_certificate(data)
    lines = []
    w = cert.witness
    if w is not None and w.execution is not None:
        lines.append(polyline_from_execution(w.execution, kind="nominal",
                                             name="witness run (nominal plant)"))
    for kind, ex in runs:
        if kind not in _RUN_KINDS:
            raise InputError(f"run kind {kind!r} is unknown", field="runs",
                             allowed=", ".join(_RUN_KINDS))
        lines.append(polyline_from_execution(ex, kind=_RUN_KINDS[kind]))
    title = f"go to ({cert.target.x}, {cert.target.y}): runs and proved boxes"
    densities = [c.density for c in campaigns if c.density is not None]
    where = (", where the vectorised campaign's runs ended (shaded)" if densities else "")
    pictures = [Picture("Trajectories of the witness and the campaign's exact runs"
                        f"{where}, the proved boxes at rest and at mt3 (target frame), the "
                        "paper's mt3 box and the target; the right panel magnifies the corner "
                        "where the rest and mt3 boxes differ most",
                        trajectory_png(lines, boxes, paper_box=paper, target=target,
                                       title=title, densities=densities))]
    if w is not None and w.execution is not None:
        pictures.append(Picture("Messages of the witness run (EXTERNALCMD → SWNODE → "
                                "MOVABLEBASE)",
                                # 5 messages over ~17 s: 640 px keep them 40+ px apart without
                                # a mostly empty 1,100 px column
                                sequence_svg(w.execution.trace, max_height=640), "svg"))
    summaries = [c.summary(data) for c in campaigns]
    page = page_from_certificate(data, pictures=pictures, campaigns=summaries, notes=notes)
    return write_report(directory, page)


def attack_and_report(directory: str | Path, cert: ICreateCertificate, *, exact: int = 12,
                      vectorised: int = 2000, seed: int = 0,
                      on_done: Callable[[int], None] | None = None,
                      notes: Sequence[str] = ()
                      ) -> tuple[Path, ICreateCampaign, ICreateCampaign]:
    """The certificate page with an adversarial campaign: ``exact`` simulator runs (checked,
    drawn in the plot) and ``vectorised`` float runs plus the directed search, both from
    ``seed``. Returns the page's path and the two campaigns (exact, vectorised)."""
    ex = run_campaign(cert, "adversarial", exact, seed=seed, engine="exact", keep=exact,
                      on_done=on_done)
    fl = run_campaign(cert, "adversarial", vectorised, seed=seed, engine="vectorised",
                      on_done=on_done)
    page = write_certificate_report(directory, cert, campaigns=(fl, ex),
                                    runs=[("adversarial", e) for e in ex.executions],
                                    notes=notes)
    return page, ex, fl
