"""Certify one target: run the program exactly, prove the pose boxes with the verifier's kernel
(on the inputs :func:`~roscert.robots.icreate.schedule_for` maps the parameters to), attach a
witness execution, compare with the paper's box (design §3, §3a)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval
from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.robots.icreate import _params, _program, _schedule, _specs
from roscert.robots.icreate._bounds import PaperBounds, PaperBox, paper_bounds
from roscert.robots.icreate._params import AffineMotorPrec, ICreateParams, TableMotorPrec
from roscert.robots.icreate._schedule import schedule_for
from roscert.robots.icreate._specs import MOVABLEBASE, icreate_cps
from roscert.verify import (
    Bound,
    PoseBox,
    Proved,
    UnicycleReach,
    Witness,
    binding,
    checked_witness,
    interval_json,
    json_sha256,
    library_versions,
    prove_reach,
    q_str,
    source_sha256,
    utc_now,
)

Q = Fraction

SCHEMA = "roscert.icreate-certificate/1"

PROPERTY = ("for every behaviour HwAgent, SwSemantics and accDelDelay allow, the pose at rest lies "
            "in final_box and the pose at each receive instant mt1-mt3 in its event box (world "
            "x, y, theta; target frame X', Y', phi of spec §2.5)")
"""The claim of an iCreate certificate, in words (the certificate's ``property``)."""

EVENTS = {"mt1": 1, "mt2": 2, "mt3": 3}
"""Instants named as in the paper: ``mt_n`` = the robot's receipt of command ``n``."""


SPEC_MODULES = (_params, _specs, _schedule)
"""The modules a target certificate's ``specs_sha256`` names: the hypotheses of spec §2.5
(``ICreateParams``), ``HwAgent``/network model/CPS (``_specs``) and the instantiation that maps
them to the kernel's input (``_schedule``)."""


def program_sha256() -> str:
    """sha256 of the robot program's source file (``roscert/robots/icreate/_program.py``)."""
    return source_sha256(_program)


def params_json(params: ICreateParams) -> dict[str, Any]:
    """The parameters as JSON (exact rationals as ``"p/q"``); ``motor_prec`` as its defining
    coefficients or table."""
    out: dict[str, Any] = {}
    for f in fields(params):
        v = getattr(params, f.name)
        if f.name == "motor_prec":
            if isinstance(v, AffineMotorPrec):
                out[f.name] = {"kind": "affine", **{g.name: q_str(getattr(v, g.name))
                                                    for g in fields(v)}}
            elif isinstance(v, TableMotorPrec):
                out[f.name] = {"kind": "table", "table": [
                    [q_str(k[0]), q_str(k[1]), q_str(e[0]), q_str(e[1])]
                    for k, e in v.table.items()]}
            else:
                out[f.name] = {"kind": "function", "name": getattr(v, "__qualname__", repr(v))}
        elif isinstance(v, (int, Fraction)):
            out[f.name] = q_str(v)
        else:
            out[f.name] = repr(v)
    return out


def params_sha256(params: ICreateParams) -> str:
    """sha256 of the canonical JSON of the parameters (a changed parameter voids a certificate)."""
    return json_sha256(params_json(params))


def _as_target(target: Any) -> Cart2D[Fraction]:
    if isinstance(target, Cart2D):
        xy = (target.x, target.y)
    elif isinstance(target, tuple) and len(target) == 2:
        xy = target
    else:
        raise InputError(f"target must be a Cart2D or an (x, y) pair, got {target!r}",
                         field="target", allowed="two exact rationals (metres)")
    for name, v in zip(("target.x", "target.y"), xy, strict=True):
        if isinstance(v, bool) or not isinstance(v, (int, Fraction)):
            raise InputError(f"{name} must be an exact rational, got {v!r}", field=name,
                             allowed="int or Fraction (metres)")
    return Cart2D(Q(xy[0]), Q(xy[1]))


def sim_witness(target: Cart2D[Fraction], params: ICreateParams) -> Witness | None:
    """A witness from :mod:`roscert.sim` (nominal plant): simulate the iCreate CPS, check it with
    ``CPS.check``, and require that it exercises the property (the robot receives all four
    commands and comes to rest). ``None`` if the simulator cannot produce such a run."""
    from roscert.sim import InfeasibleRun, simulate

    cps = icreate_cps(target, params)
    try:
        ex = simulate(cps, "nominal")
    except InfeasibleRun:
        return None
    recvs = [e for e in ex.trace.at(MOVABLEBASE) if e.is_receive]
    exercises = () if len(recvs) == 4 else (f"the robot received {len(recvs)} of the 4 commands",)
    poses: dict[str, tuple[Any, Any, Any]] = {"target": (target.x, target.y, Q(0))}
    if len(recvs) == 4:
        for name, k in EVENTS.items():
            poses[name] = ex.physics.pose(recvs[k].time)
        poses["rest"] = ex.physics.pose(recvs[3].time + params.reac_time)
    return checked_witness(cps, ex, "roscert.sim nominal plant, checked by CPS.check",
                           extra={"exercises": exercises}, poses=poses)


@dataclass(frozen=True)
class ICreateCertificate(Bound):
    """The result of :func:`certify_target`.

    * ``label`` — ``"proved"`` (kernel proof + passing witness) or ``"unknown"`` (no passing witness);
    * ``commands`` — the program's exact output ``[(delay, Polar2D command)]``;
    * ``receive_times`` — when the robot may receive each command (seconds after ``T0``, the
      controller's receipt of the target);
    * ``final_box`` — the pose **at rest** (after the last stop is obeyed), world and target frame;
    * ``mt3_box`` — the pose at ``mt3`` (receipt of the last stop, where the paper states its
      results); ``event_boxes`` — ``mt1``, ``mt2``, ``mt3``;
    * ``paper_box`` / ``paper`` — the paper's closed forms at ``mt3`` (labelled ``paper``: not
      roscert's proof);
    * ``proof`` — the kernel's :class:`~roscert.verify.Proved` result;
    * ``binding`` — :func:`roscert.verify.binding` of the program, the specs
      (:data:`SPEC_MODULES`) and the parameters (``program_sha256``, ``specs_sha256``,
      ``params_sha256``, ``roscert_version``);
    * ``seconds`` — wall time of the certification; ``created`` — when it was made (UTC,
      ISO 8601).
    """

    target: Cart2D[Fraction]
    params: ICreateParams
    commands: tuple[tuple[Fraction, Polar2D[Fraction]], ...]
    receive_times: tuple[QInterval, ...]
    final_box: PoseBox
    mt3_box: PoseBox
    event_boxes: dict[str, PoseBox]
    paper_box: PaperBox
    paper: PaperBounds
    proof: Proved[UnicycleReach]
    binding: dict[str, Any]
    seconds: float
    created: str = field(default_factory=utc_now)

    @property
    def label(self) -> str:
        return self.proof.label

    @property
    def witness(self) -> Witness | None:
        return self.proof.witness

    def to_json(self, digits: int = 9) -> dict[str, Any]:
        """JSON-ready dict: exact rationals as ``"p/q"``, boxes as ``[lo, hi]`` decimal strings
        rounded outward (``digits`` decimals) with the exact end points beside them."""
        def box(b: Any, instant: str, time: QInterval | None) -> dict[str, Any]:
            coords = b.coordinates()
            out: dict[str, Any] = {"instant": instant}
            if time is not None:
                out["time"] = [q_str(time.lo), q_str(time.hi)]
            out.update({k: interval_json(v, digits) for k, v in coords.items()})
            out["exact"] = {k: [q_str(v.lo), q_str(v.hi)] for k, v in coords.items()}
            return out

        claim = self.proof.claim
        w = self.witness
        return {
            "schema": SCHEMA,
            "created": self.created,
            "versions": dict(library_versions()),
            "cps": "icreateMoveToLoc",
            "target": [q_str(self.target.x), q_str(self.target.y)],
            "label": self.label,
            "property": PROPERTY,
            **self.binding,
            "assumptions": ["motorPrec0", "delayLargeEnough", "nztp", "ThetaErrLe90",
                            "speedTransErrTrans", "HwAgent", "SwSemantics",
                            "EOReliableDelivery with accDelDelay"],
            "commands": [{"topic": _program.VELOCITY.name, "delay": q_str(d),
                          "linear": q_str(c.rad), "angular": q_str(c.theta),
                          "eps": [q_str(e) for e in self.params.eps(c)]}
                         for d, c in self.commands],
            "receive_times": {"origin": "T0 = SWNODE's receipt of the target",
                              "intervals": [[q_str(iv.lo), q_str(iv.hi)]
                                            for iv in self.receive_times]},
            "final_box": box(self.final_box, "rest", self.final_box.time),
            "mt3_box": box(self.mt3_box, "mt3", self.mt3_box.time),
            "event_boxes": {k: box(v, k, v.time) for k, v in self.event_boxes.items()},
            "paper_box": {**box(self.paper_box, "mt3", None),
                          "label": "paper (ROSCoq correctness.v closed forms, valid at mt3 under "
                                   "the §2.5 hypotheses; evaluated rigorously, not roscert's "
                                   "proof)"},
            "proof": {"method": self.proof.method, "pieces": claim.pieces,
                      "refinement_slack_m": q_str(claim.slack)},
            "witness": None if w is None else {
                "source": w.source, "ok": w.ok,
                "violations": {k: list(v) for k, v in w.checks.items() if v}},
            "seconds": round(self.seconds, 6),
        }


def certify_target(target: Cart2D[Fraction] | tuple[Any, Any], params: ICreateParams | None = None,
                   *, witness: bool = True,
                   tolerance: Fraction = Fraction(1, 10**4), budget: int = 20000
                   ) -> ICreateCertificate:
    """Certify the go-to-point program for ``target`` (metres, relative to the start pose).

    Checks every hypothesis of spec §2.5 (:class:`~roscert.errors.AssumptionError` names the
    broken one), runs the program on exact reals, proves pose boxes at ``mt1``–``mt3`` and at
    rest for **all** behaviours ``HwAgent``, ``SwSemantics`` and the network model allow
    (:func:`roscert.verify.prove_reach`), attaches its own witness (:func:`sim_witness`: the
    simulator's nominal run, checked by ``CPS.check``; ``witness=False`` skips it → label
    ``unknown``; no caller-made witness is accepted), and evaluates the paper's box for
    comparison.
    """
    start = time.perf_counter()
    if not isinstance(witness, bool):
        raise InputError(f"witness is a {type(witness).__name__}", field="witness",
                         allowed="True or False (the pipeline runs its own witness)")
    if params is None:
        from roscert.robots.icreate._params import DEFAULT_PARAMS

        params = DEFAULT_PARAMS
    tgt = _as_target(target)
    params.check_target(tgt)
    cmds, schedule = schedule_for(tgt, params)
    proof = prove_reach(schedule, events=EVENTS, rest=True, tolerance=tolerance, budget=budget)
    if witness:
        w = sim_witness(tgt, params)
        if w is not None:
            proof = proof.with_witness(w)
    pb = paper_bounds(tgt, params)
    boxes = proof.claim.boxes
    return ICreateCertificate(
        tgt, params, tuple(cmds), tuple(c.receive for c in schedule.commands), boxes["rest"],
        boxes["mt3"], {k: boxes[k] for k in EVENTS}, pb.box, pb, proof,
        binding([_program], SPEC_MODULES, params_json(params)), time.perf_counter() - start)
