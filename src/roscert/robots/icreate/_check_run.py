"""Check a recorded iCreate run against its certificate (``roscert check-trace``): the **checked**
label of design §3 for one concrete run — simulated, live or from a bag, the same checker.

An iCreate certificate (``roscert.icreate-certificate/1``, ``docs/certificate-format.md``) is
conditioned on assumptions; this module says which of them a run can be checked against and how:

* ``programHash`` — the installed program's sha256 equals the certificate's ``program_sha256``;
  the certificate's ``params`` hash to its ``params_sha256``; and the installed program, run on
  the certificate's target, outputs exactly the certificate's ``commands``;
* ``target`` — ``SWNODE`` received the certificate's target, once (``SwRecvDeqOnly0``);
* ``handlerOutput``, ``sendTimeAcc``, ``SwSemantics`` — the controller's sends are what the
  certified handler (rebuilt from the certificate's ``params``) computes for the recorded input,
  each within ``sendTimeAcc`` of ``t_recv + procTime + Σ d`` (spec §1.6, §2.3);
* ``accDelDelay`` — every recorded delivery delay within ``expectedDelivDelay ± delivDelayVar``;
  ``EOReliableDelivery`` and ``eventAxioms`` (with ``minGap``);
* ``HwAgent`` (sampled) — the robot's spec relates its velocity *signals* to the commands; a run
  has odometry samples, so every sample taken at least ``reacTime`` (+ the time tolerance) after
  the latest command and before the next has ``|v − v_cmd| ≤ ε_v(cmd)`` and
  ``|ω − ω_cmd| ≤ ε_ω(cmd)`` (+ the odometry tolerance). Samples inside a reaction window are
  not judged (the spec only bounds them by the two commands' values).
* ``property`` — the certificate's claim at rest: every odometry sample from the rest instant
  (the robot's receipt of the last command + ``reacTime``) on lies in ``final_box`` (world
  ``x``, ``y`` in metres; heading ``θ`` in radians up to a multiple of 2π, since odometry
  reports yaw in (−π, π] and the box the accumulated heading), each widened by the stated
  odometry tolerance.

Times are exact rationals on the trace's clock. The sampled checks use two stated tolerances:
``odom_tolerance`` (absolute, in each quantity's own unit: m, rad, m/s, rad/s; default 0) and
``time_tolerance`` (seconds, default 1/100: how far an odometry sample's time may be from the
instant it describes — arrival vs. stamp, wall vs. monotonic clock).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

from roscert.errors import AssumptionError, InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.inputs import parse_rational, read_input_text
from roscert.loe import Event, Trace
from roscert.reals import approx, pi
from roscert.robots.icreate._certify import SCHEMA, params_sha256, program_sha256
from roscert.robots.icreate._params import AffineMotorPrec, ICreateParams, TableMotorPrec
from roscert.robots.icreate._program import VELOCITY, robot_pure_program
from roscert.robots.icreate._specs import MOVABLEBASE, SWNODE, icreate_cps
from roscert.ros import OdomSample
from roscert.verify import CheckResult, Finding, RunCheck, check_cps_run, q_decimal

Q = Fraction

__all__ = ["TRACE_ONLY_CHECKS", "check_icreate_run", "check_icreate_topics", "load_certificate",
           "params_from_json", "sim_odometry"]

OdomRecord = tuple[Fraction, OdomSample]

DEFAULT_TIME_TOLERANCE = Q(1, 100)
"""Default time tolerance of odometry samples, seconds (module notes)."""

_TWO_PI_EPS = Q(1, 10**30)
_TWO_PI = approx(2 * pi, _TWO_PI_EPS)   # |_TWO_PI − 2π| ≤ _TWO_PI_EPS


def _rat(v: Any, name: str) -> Fraction:
    if not isinstance(v, str):
        raise InputError(f"certificate {name} must be a rational string, got {v!r}", field=name,
                         allowed='"p/q" or "p"')
    try:  # parse_rational refuses a huge decimal exponent before Fraction() would evaluate it
        return parse_rational(v, name, '"p/q" or "p"')
    except InputError as exc:
        raise InputError(f"certificate {exc}", field=name, allowed=exc.allowed) from None


def _get(data: Mapping[str, Any], key: str, where: str = "") -> Any:
    if not isinstance(data, Mapping) or key not in data:
        raise InputError(f"certificate has no {where}{key}", field=f"{where}{key}",
                         allowed=f"a {SCHEMA} certificate (docs/certificate-format.md)")
    return data[key]


def params_from_json(data: Mapping[str, Any]) -> ICreateParams:
    """The :class:`ICreateParams` of a certificate's ``params`` object (the inverse of
    ``params_json``). ``motor_prec`` of kind ``function`` names Python code, not values, and
    cannot be rebuilt: an :class:`InputError`."""
    values: dict[str, Any] = {}
    for k in ("rotspeed", "linspeed", "del_eps", "delay", "reac_time", "proc_time",
              "send_time_acc", "expected_deliv_delay", "deliv_delay_var", "min_gap"):
        values[k] = _rat(_get(data, k, "params."), f"params.{k}")
    dr = _rat(_get(data, "del_res", "params."), "params.del_res")
    if dr.denominator != 1:
        raise InputError(f"params.del_res = {dr} is not an integer", field="params.del_res",
                         allowed="integer >= 1")
    values["del_res"] = dr.numerator
    mp = _get(data, "motor_prec", "params.")
    kind = _get(mp, "kind", "params.motor_prec.")
    if kind == "affine":
        values["motor_prec"] = AffineMotorPrec(*(
            _rat(_get(mp, k, "params.motor_prec."), f"params.motor_prec.{k}")
            for k in ("lin_per_lin", "lin_per_ang", "ang_per_lin", "ang_per_ang")))
    elif kind == "table":
        rows = _get(mp, "table", "params.motor_prec.")
        if not isinstance(rows, list) or not all(isinstance(r, list) and len(r) == 4
                                                 for r in rows):
            raise InputError("params.motor_prec.table must be a list of [v, ω, ε_v, ε_ω]",
                             field="params.motor_prec.table", allowed="rows of 4 rationals")
        table = {}
        for i, r in enumerate(rows):
            v, w, ev, ew = (_rat(x, f"params.motor_prec.table[{i}]") for x in r)
            table[(v, w)] = (ev, ew)
        values["motor_prec"] = TableMotorPrec(table)
    else:
        raise InputError(f"params.motor_prec kind {kind!r} cannot be rebuilt from the "
                         "certificate", field="params.motor_prec.kind",
                         allowed="affine or table (a function's code is not in the certificate)")
    return ICreateParams(**values)


def load_certificate(path: str) -> dict[str, Any]:
    """Read an iCreate certificate JSON file (``roscert certify icreate --json``); a file that is
    not one is an :class:`InputError`."""
    text = read_input_text(path, field="--cert", allowed="a certificate JSON file")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise InputError(f"{path}: not JSON ({exc})", field="--cert",
                         allowed="a certificate JSON file") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise InputError(f"{path}: certificate schema {got!r} is not supported", field="schema",
                         allowed=SCHEMA)
    return data


def _box(cert: Mapping[str, Any]) -> dict[str, tuple[Fraction, Fraction]]:
    exact = _get(_get(cert, "final_box"), "exact", "final_box.")
    out = {}
    for c in ("x", "y", "theta"):
        iv = _get(exact, c, "final_box.exact.")
        if not isinstance(iv, list) or len(iv) != 2:
            raise InputError(f"final_box.exact.{c} must be [lo, hi]", field=f"final_box.exact.{c}",
                             allowed="two rationals")
        out[c] = (_rat(iv[0], f"final_box.exact.{c}"), _rat(iv[1], f"final_box.exact.{c}"))
    return out


def _program_check(cert: Mapping[str, Any], params: ICreateParams, target: Cart2D[Fraction]
                   ) -> CheckResult:
    findings = []
    have = program_sha256()
    want = _get(cert, "program_sha256")
    if have != want:
        findings.append(Finding((), f"installed program sha256 {have[:16]}… differs from the "
                                    f"certificate's {str(want)[:16]}…: the certificate is for "
                                    "another program"))
    ph = params_sha256(params)
    if ph != _get(cert, "params_sha256"):
        findings.append(Finding((), f"the certificate's params hash to {ph[:16]}…, not its "
                                    f"params_sha256 {str(cert['params_sha256'])[:16]}…"))
    cmds = [(d, c) for d, c in robot_pure_program(target, params)]
    listed = _get(cert, "commands")
    rows = [(_rat(_get(c, "delay", "commands[]."), "commands[].delay"),
             Polar2D(_rat(_get(c, "linear", "commands[]."), "commands[].linear"),
                     _rat(_get(c, "angular", "commands[]."), "commands[].angular")))
            for c in listed] if isinstance(listed, list) else None
    if rows != cmds:
        findings.append(Finding((), f"the installed program outputs {_cmds(cmds)} for the target, "
                                    f"the certificate lists {listed!r}"))
    return CheckResult("programHash", f"program sha256 {have[:12]}…, params and commands as "
                                      "certified", 3, tuple(findings))


def _cmds(cmds: Sequence[tuple[Fraction, Polar2D[Fraction]]]) -> str:
    return "[" + ", ".join(f"({d}, ({c.rad}, {c.theta}))" for d, c in cmds) + "]"


def _xy(p: Any) -> str:
    return f"({p.x}, {p.y})" if isinstance(p, Cart2D) else repr(p)


def _target_check(trace: Trace, target: Cart2D[Fraction]) -> tuple[CheckResult, Event | None]:
    recvs = [e for e in trace.at(SWNODE) if e.is_receive]
    findings = []
    if not recvs:
        findings.append(Finding((), f"{SWNODE} received no target: the run never started"))
    else:
        if recvs[0].message.payload != target:
            p = recvs[0].message.payload
            findings.append(Finding((recvs[0].ref,), f"{SWNODE} received the target {_xy(p)}, "
                                                     f"the certificate is for {_xy(target)}"))
        for r in recvs[1:]:
            findings.append(Finding((r.ref,), f"a further receive at {SWNODE} "
                                              f"({_xy(r.message.payload)}): the certificate covers "
                                              "one target (SwRecvDeqOnly0)"))
    return (CheckResult("target", f"{SWNODE} receives the certified target ({target.x}, "
                                  f"{target.y}) once", len(recvs), tuple(findings)),
            recvs[0] if recvs else None)


def _hw_check(trace: Trace, odometry: Sequence[OdomRecord], params: ICreateParams,
              tol: Fraction, ttol: Fraction) -> CheckResult:
    recvs = [e for e in trace.at(MOVABLEBASE) if e.is_receive and e.message.topic == VELOCITY]
    windows: list[tuple[Event | None, Fraction, Polar2D[Fraction]]] = [
        (None, Q(0), Polar2D(Q(0), Q(0)))]   # initialVel: (0, 0) from time 0, already at rest
    windows += [(e, e.time, e.message.payload) for e in recvs]
    findings: list[Finding] = []
    n = 0
    for k, (ev, tm, cmd) in enumerate(windows):
        start = tm + (params.reac_time if ev is not None else 0) + ttol
        end = windows[k + 1][1] - ttol if k + 1 < len(windows) else None
        try:
            eps_v, eps_w = params.eps(cmd)
        except AssumptionError as exc:
            findings.append(Finding((ev.ref,) if ev else (), f"motorPrec of {cmd!r}: {exc}"))
            continue
        worst: dict[str, tuple[Fraction, Fraction, Fraction, int]] = {}
        for t, s in odometry:
            if t < start or (end is not None and t > end):
                continue
            n += 1
            for sig, val, want, eps in (("v", s.v, cmd.rad, eps_v),
                                        ("omega", s.omega, cmd.theta, eps_w)):
                over = abs(val - want) - eps - tol
                if over > 0:
                    prev = worst.get(sig)
                    cnt = prev[3] + 1 if prev else 1
                    if prev is None or over > prev[0]:
                        worst[sig] = (over, t, val, cnt)
                    else:
                        worst[sig] = (*prev[:3], cnt)
        for sig, (over, t, val, cnt) in worst.items():
            unit = "m/s" if sig == "v" else "rad/s"
            want = cmd.rad if sig == "v" else cmd.theta
            eps = eps_v if sig == "v" else eps_w
            when = f"received at {q_decimal(tm)} s" if ev is not None else "initialVel"
            findings.append(Finding(
                (ev.ref,) if ev is not None else (),
                f"{cnt} odometry sample(s) break the command ({cmd.rad}, {cmd.theta}) ({when}); "
                f"worst at t = {q_decimal(t)} s: {sig} = {q_decimal(val)} {unit}, allowed "
                f"{q_decimal(want)} ± {q_decimal(eps + tol)} — outside by {q_decimal(over)} {unit}",
                over, unit))
    return CheckResult("HwAgent", "sampled: odometry velocities within motorPrec of the latest "
                                  "command once reacTime has passed", n, tuple(findings))


def _theta_in(theta: Fraction, lo: Fraction, hi: Fraction) -> bool | None:
    """Is ``θ + 2πk ∈ [lo, hi]`` for some integer ``k``? ``None`` when undecided at the 10⁻³⁰
    enclosure of 2π (a sample within 10⁻³⁰·|k| of an end point)."""
    mid = (lo + hi) / 2
    k0 = round((mid - theta) / _TWO_PI)
    undecided = False
    for k in (k0 - 1, k0, k0 + 1):
        a = theta + k * _TWO_PI
        r = abs(k) * _TWO_PI_EPS     # θ + 2πk ∈ [a − r, a + r]
        if lo <= a - r and a + r <= hi:
            return True
        if not (a + r < lo or a - r > hi):
            undecided = True
    return None if undecided else False


def _property_check(cert: Mapping[str, Any], trace: Trace, odometry: Sequence[OdomRecord],
                    params: ICreateParams, t0: Fraction | None, tol: Fraction, ttol: Fraction
                    ) -> CheckResult:
    box = _box(cert)
    ncmd = len(_get(cert, "commands"))
    recvs = [e for e in trace.at(MOVABLEBASE) if e.is_receive]
    stmt = (f"at rest, odometry in final_box x {_iv(box['x'])} m, y {_iv(box['y'])} m, θ "
            f"{_iv(box['theta'])} rad (mod 2π), tolerance {q_decimal(tol)}")
    if len(recvs) < ncmd:
        return CheckResult("property", stmt, 0, (Finding(
            tuple(e.ref for e in recvs[-1:]), f"the robot received {len(recvs)} of the {ncmd} "
                                              "commands: the run never reached the rest pose"),))
    t_rest = recvs[ncmd - 1].time + params.reac_time
    at_rest = [(t, s) for t, s in odometry if t >= t_rest + ttol]
    if not at_rest:
        last = f"the last sample is at {q_decimal(odometry[-1][0])} s" if odometry else \
            "the run has no odometry"
        return CheckResult("property", stmt, 0, (Finding(
            (recvs[ncmd - 1].ref,), f"no odometry sample at rest (from t = "
                                    f"{q_decimal(t_rest + ttol)} s on); {last}"),))
    findings: list[Finding] = []
    outside: dict[str, list[tuple[Fraction, Fraction, Fraction]]] = {}
    for t, s in at_rest:
        for c, v in (("x", s.x), ("y", s.y)):
            lo, hi = box[c]
            if not lo - tol <= v <= hi + tol:
                outside.setdefault(c, []).append((t, v, max(lo - tol - v, v - hi - tol)))
        lo, hi = box["theta"]
        inside = _theta_in(s.theta, lo - tol, hi + tol)
        if not inside:
            outside.setdefault("theta", []).append((t, s.theta, Q(0)))
    units = {"x": "m", "y": "m", "theta": "rad"}
    for c, bad in outside.items():
        t, v, over = bad[-1]
        by = (f", outside by {q_decimal(over)} {units[c]}" if c != "theta"
              else " (no multiple of 2π brings it inside)")
        findings.append(Finding((), f"{len(bad)} of {len(at_rest)} samples at rest have {c} "
                                    f"outside {_iv(box[c])}; the last at t = {q_decimal(t)} s: "
                                    f"{c} = {q_decimal(v)} {units[c]}{by}",
                                over if c != "theta" else None, units[c]))
    t_end, s_end = at_rest[-1]
    rel = f" (T0 + {q_decimal(t_end - t0)} s)" if t0 is not None else ""
    note = (f"final odometry at t = {q_decimal(t_end)} s{rel}: x = {q_decimal(s_end.x)} m, "
            f"y = {q_decimal(s_end.y)} m, θ = {q_decimal(s_end.theta)} rad")
    return CheckResult("property", stmt, len(at_rest), tuple(findings), (note,))


def _iv(iv: tuple[Fraction, Fraction]) -> str:
    return f"[{q_decimal(iv[0])}, {q_decimal(iv[1])}]"


def _tolerance(v: Fraction | int, name: str) -> Fraction:
    if isinstance(v, bool) or not isinstance(v, (int, Fraction)) or v < 0:
        raise InputError(f"{name} must be a rational >= 0, got {v!r}", field=name,
                         allowed="exact rational >= 0")
    return Fraction(v)


def _run_inputs(cert: Mapping[str, Any], odometry: Any, odom_tolerance: Fraction | int,
                time_tolerance: Fraction | int) -> tuple[Any, Cart2D[Fraction], Fraction,
                                                         Fraction, list[Any]]:
    """What both run checks read first: the certificate's parameters and target, the two
    tolerances, the odometry in time order (bad data: :class:`InputError`)."""
    if _get(cert, "schema") != SCHEMA:
        raise InputError(f"certificate schema {cert['schema']!r} is not supported",
                         field="schema", allowed=SCHEMA)
    params = params_from_json(_get(cert, "params"))
    tx, ty = _get(cert, "target")
    target = Cart2D(_rat(tx, "target[0]"), _rat(ty, "target[1]"))
    return (params, target, _tolerance(odom_tolerance, "odom_tolerance"),
            _tolerance(time_tolerance, "time_tolerance"), sorted(odometry, key=lambda r: r[0]))


def check_icreate_run(cert: Mapping[str, Any], trace: Trace, odometry: Sequence[OdomRecord], *,
                      odom_tolerance: Fraction | int = 0,
                      time_tolerance: Fraction | int = DEFAULT_TIME_TOLERANCE,
                      source: str = "run") -> RunCheck:
    """Check one recorded run (``trace`` and its ``odometry``, ``(t, OdomSample)`` in time order
    on the trace's clock) against an iCreate certificate's JSON (``ICreateCertificate.to_json()``
    or :func:`load_certificate`). Returns a :class:`~roscert.verify.RunCheck` whose ``label`` is
    ``"checked"`` when every check of the module notes passed, else ``"failed"`` with each broken
    one named (events and excess in its findings). Bad certificate data is an
    :class:`InputError`."""
    params, target, tol, ttol, odom = _run_inputs(cert, odometry, odom_tolerance, time_tolerance)
    tx, ty = _get(cert, "target")  # as the certificate writes them, for the report
    results = [_program_check(cert, params, target)]
    tgt, recv0 = _target_check(trace, target)
    results.append(tgt)
    results += check_cps_run(icreate_cps(target, params), trace, timing_name="sendTimeAcc")
    results.append(_hw_check(trace, odom, params, tol, ttol))
    t0 = recv0.time if recv0 is not None else None
    results.append(_property_check(cert, trace, odom, params, t0, tol, ttol))
    info = {"certificate_label": cert.get("label"), "target": [tx, ty],
            "odometry_samples": len(odom), "events": len(trace),
            "odom_tolerance": str(tol), "time_tolerance_s": str(ttol), "source": source}
    subject = (f"{source} vs iCreate certificate for target ({tx}, {ty}) "
               f"[{cert.get('label')}]; {len(trace)} events, {len(odom)} odometry samples")
    return RunCheck(subject, tuple(results), info)


TRACE_ONLY_CHECKS = ("handlerOutput", "sendTimeAcc", "SwSemantics", "accDelDelay",
                     "EOReliableDelivery", "eventAxioms")
"""The checks of :func:`check_icreate_run` that need the controller's send events and cause
links (roscert's trace, e.g. ``/roscert/trace`` in a bag), which a bag of ROS topics lacks."""


def check_icreate_topics(cert: Mapping[str, Any], trace: Trace, odometry: Sequence[OdomRecord],
                         *, odom_tolerance: Fraction | int = 0,
                         time_tolerance: Fraction | int = DEFAULT_TIME_TOLERANCE,
                         source: str = "run") -> RunCheck:
    """What a run recorded as ROS topics alone allows (``roscert.ros.topics_run``: goal
    receives at ``SWNODE``, new commands at ``MOVABLEBASE``, odometry): ``programHash``,
    ``target``, ``HwAgent`` (sampled) and ``property``, each as in :func:`check_icreate_run`.
    :data:`TRACE_ONLY_CHECKS` are not made; ``info["not_checked"]`` names them, and the caller
    must say so (the label covers only the checks made)."""
    params, target, tol, ttol, odom = _run_inputs(cert, odometry, odom_tolerance, time_tolerance)
    tx, ty = _get(cert, "target")  # as the certificate writes them, for the report
    tgt, recv0 = _target_check(trace, target)
    t0 = recv0.time if recv0 is not None else None
    results = (_program_check(cert, params, target), tgt,
               _hw_check(trace, odom, params, tol, ttol),
               _property_check(cert, trace, odom, params, t0, tol, ttol))
    info = {"certificate_label": cert.get("label"), "target": [tx, ty],
            "odometry_samples": len(odom), "events": len(trace),
            "odom_tolerance": str(tol), "time_tolerance_s": str(ttol), "source": source,
            "not_checked": list(TRACE_ONLY_CHECKS)}
    subject = (f"{source} vs iCreate certificate for target ({tx}, {ty}) "
               f"[{cert.get('label')}]; {len(trace)} receives from the topics, {len(odom)} "
               "odometry samples")
    return RunCheck(subject, results, info)


def sim_odometry(execution: Any, *, rate_hz: int = 20, until: Fraction | None = None
                 ) -> list[OdomRecord]:
    """Odometry samples of a simulated iCreate run (:mod:`roscert.sim`): the physics' pose and
    velocities every ``1/rate_hz`` s from 0 to ``until`` (default: the last event + reacTime +
    1 s); positions are the midpoints of the physics' enclosures (exact rationals, within its
    radius of the true pose), the heading and velocities exact."""
    ic = execution.physics
    if until is None:
        last = max((e.time for e in execution.trace), default=Q(0))
        until = last + Q(11, 10)
    out: list[OdomRecord] = []
    step = Q(1, rate_hz)
    t = Q(0)
    while t <= until:
        x, y, th = ic.pose(t)
        mx, my = (Q(int(m)) * Q(2) ** int(e) for m, e in (b.mid().man_exp() for b in (x, y)))
        out.append((t, OdomSample(mx, my, th, ic.lin_vel(t), ic.omega(t), 0)))
        t += step
    return out
