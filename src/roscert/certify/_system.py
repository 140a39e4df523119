"""A user's own certifiable system: a CPS, the robots in it, a property; validated eagerly,
then **proved** (kernel tubes over all time), witnessed (**checked**: a simulated execution
passing ``CPS.check``), or **refuted** (a shrunk counterexample), or **vacuous** / **unknown**.

The pipeline of :meth:`CertifiableSystem.certify`:

1. :meth:`CertifiableSystem.validate` — bad input raises :class:`~roscert.errors.SpecError` naming
   the agent, topic or field (undeclared topic, empty device envelope, unknown robot, a property
   that cannot be evaluated); specs that admit no execution are collected as conflicts, each
   with its constraints as SMT-LIB; the result is ``vacuous`` with the conflicting specs named
   only when the kernel's :func:`~roscert.verify.prove_spec_conflict` proves one (every solver
   ``unsat``), else ``unknown`` — before any proof starts;
2. :func:`roscert.verify.cps_message_flow` / :func:`~roscert.verify.cps_schedules` — each robot's
   commands and their receive-time intervals; a robot whose last command is not an exact stop
   never comes to rest and is refuted by a nominal run that breaks the property (or unknown);
   :func:`~roscert.verify.prove_reach` with a time index every ``sample_step`` seconds,
   :func:`~roscert.verify.prove_sweep` → boxes covering all time;
3. the kernel's property rule from those tubes (:class:`StaysBelow`, :class:`StaysAbove`,
   :class:`KeepApart`, :class:`AllOf`);
4. a witness execution from :mod:`roscert.sim` (nominal plant), checked by ``CPS.check``, in
   which every robot receives all its commands and the property holds at every sampled instant;
   no run is **unknown** (never vacuous);
5. if the proof fails: the nominal run, then the proof-driven falsifier
   (:func:`roscert.sim.falsify` from :func:`roscert.sim.corner_seeds`) for a run that passes
   ``CPS.check`` and certainly breaks the property at some instant; it is shrunk
   (:func:`roscert.sim.shrink`); else **unknown** with the proved margin and the closest run.
"""

from __future__ import annotations

import builtins
import dataclasses
import functools
import sys
import sysconfig
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

from flint import arb, fmpq

from roscert._checks import parse_rational
from roscert.certify._rules import (
    KeepApart,
    Property,
    PropertyProof,
    Robot,
    is_kernel_rule,
    prove_property,
)
from roscert.cps import (
    CPS,
    Conflict,
    DeviceAgent,
    Execution,
    check_device_commands,
    check_output_timing,
    jump_conflicts,
    validate,
)
from roscert.errors import InputError, RoscertError, SpecError
from roscert.loe import Loc, Trace
from roscert.physics import PiecewisePolynomial, RateLimitedActuator, VelocityActuator
from roscert.verify import (
    Bound,
    MessageFlow,
    Proved,
    SmtQuery,
    SpecConflict,
    UnicycleSchedule,
    Witness,
    binding,
    checked_witness,
    cps_message_flow,
    cps_schedules,
    periodic_sensors,
    prove_spec_conflict,
    q_str,
)

Q = Fraction
SCHEMA = "roscert.system-certificate/1"


_PLATFORM = tuple(str(Path(sysconfig.get_paths()[k]).resolve()) for k in
                  ("stdlib", "platstdlib", "purelib", "platlib"))


def _counted(module: ModuleType) -> bool:
    """roscert's own modules and files outside the Python installation name a system's code."""
    name = module.__name__
    if name == "roscert" or name.startswith("roscert."):
        return True
    path = getattr(module, "__file__", None)
    if not path or not str(path).endswith(".py"):
        return False
    return not str(Path(path).resolve()).startswith(_PLATFORM)


def _collect(obj: Any, out: dict[str, ModuleType], seen: set[int], depth: int) -> None:
    """Add to ``out`` the modules defining ``obj`` (a function's module, else its type's) and,
    recursively, the callables, dataclass fields and container items it holds."""
    if obj is None or depth > 6 or id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, (str, bytes, int, float, Fraction, fmpq, arb)):
        return
    if isinstance(obj, functools.partial):
        _collect(obj.func, out, seen, depth + 1)
        for a in (*obj.args, *obj.keywords.values()):
            _collect(a, out, seen, depth + 1)
        return
    if isinstance(obj, (tuple, list, set, frozenset)):
        for item in obj:
            _collect(item, out, seen, depth + 1)
        return
    if isinstance(obj, Mapping):
        for item in obj.values():
            _collect(item, out, seen, depth + 1)
        return
    owner = obj if isinstance(obj, type) or callable(obj) and hasattr(obj, "__code__") else None
    name = getattr(owner if owner is not None else type(obj), "__module__", None)
    module = sys.modules.get(name) if isinstance(name, str) else None
    if module is not None and _counted(module):
        out.setdefault(module.__name__, module)
    for inner in (getattr(obj, "__func__", None), getattr(obj, "__self__", None)):
        if inner is not None and not isinstance(inner, ModuleType):  # a bound method's parts
            _collect(inner, out, seen, depth + 1)
    for cell in getattr(obj, "__closure__", None) or ():  # what a lambda or closure captured
        _collect(cell.cell_contents, out, seen, depth + 1)
    _collect(getattr(obj, "__defaults__", None), out, seen, depth + 1)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            _collect(getattr(obj, f.name), out, seen, depth + 1)
    elif hasattr(obj, "__dict__") and not isinstance(obj, (type, ModuleType)) and \
            not hasattr(obj, "__code__"):
        for item in vars(obj).values():
            _collect(item, out, seen, depth + 1)


def _canonical(value: Any, name: str) -> Any:
    """``value`` as canonical JSON: rationals ``"p/q"``, strings, booleans, lists and objects
    with string keys; anything else is a :class:`~roscert.errors.SpecError` (its text would not
    name the same value twice)."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, Fraction)):
        return q_str(value)
    if isinstance(value, (list, tuple)):
        return [_canonical(v, f"{name}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): _canonical(v, f"{name}.{k}") for k, v in value.items()}
    raise SpecError(f"{name} is a {type(value).__name__}, not a JSON value", field=name,
                    allowed="rationals, strings, booleans, lists and objects of them")


@dataclass(frozen=True)
class SystemCertificate(Bound):
    """What :func:`certify_system` established. ``label`` is computed, never stored (design §3):
    ``vacuous`` (``vacuity``: the kernel's proofs that the specs admit no run, every solver
    ``unsat``; ``conflicts`` names them), ``proved`` (the kernel's result for the whole property
    — only a kernel rule gives one — with the pipeline's own passing witness attached:
    ``attached``), ``refuted`` (a counterexample run that passed ``CPS.check``), ``tested`` (a
    property that is not a kernel rule: ``falsifier_runs`` runs found no violation), ``unknown``
    (neither; ``reason`` says why: a proof without a passing witness, no run found by the
    simulator, or the proved margin against what the falsifier found)."""

    system: str
    property: str
    vacuity: tuple[Proved[SpecConflict], ...] = ()
    proof: PropertyProof | None = None
    attached: Proved[Any] | None = None
    schedules: Mapping[str, UnicycleSchedule] = field(default_factory=dict)
    witness: Witness | None = None
    witness_execution: Execution | None = None
    counterexample: Execution | None = None
    counterexample_at: Fraction | None = None
    counterexample_margin: tuple[Fraction, Fraction] | None = None
    shrink_steps: int = 0
    kernel_rule: bool = True
    falsifier_runs: int = 0
    reason: str = ""
    binding: dict[str, Any] = field(default_factory=dict)
    origin: dict[str, Any] | None = None
    seconds: dict[str, float] = field(default_factory=dict)

    @builtins.property   # the field ``property`` shadows the builtin in this class body
    def label(self) -> str:
        if self.vacuity and all(v.label == "vacuous" for v in self.vacuity):
            return "vacuous"
        if self.attached is not None:
            return self.attached.label   # the kernel's: proved only with a passing witness
        if self.counterexample is not None:
            return "refuted"
        if not self.kernel_rule and self.falsifier_runs > 0:
            return "tested"
        return "unknown"

    @builtins.property
    def conflicts(self) -> tuple[str, ...]:
        """The conflicts the kernel proved (``"spec vs spec: reason"``; empty unless vacuous)."""
        return tuple(f"{' vs '.join(v.claim.specs)}: {v.claim.reason}" for v in self.vacuity)

    def to_json(self) -> dict[str, Any]:
        """JSON-ready data (exact rationals as ``p/q``). ``binding``
        (:func:`roscert.verify.binding`) and ``origin`` (how ``roscert check-cert`` rebuilds the
        system: ``{"kind": "pair", "mutant": …}`` or ``{"kind": "file", "path", "name",
        "sha256"}``) are top-level fields."""
        out: dict[str, Any] = {"schema": SCHEMA, "system": self.system,
                               "property": self.property, "label": self.label,
                               **self.binding,
                               "seconds": {k: round(v, 4) for k, v in self.seconds.items()}}
        if self.origin is not None:
            out["origin"] = dict(self.origin)
        if self.conflicts:
            out["conflicts"] = list(self.conflicts)
        if self.reason:
            out["reason"] = self.reason
        if not self.kernel_rule:
            out["falsifier"] = {"label": "tested" if self.counterexample is None else "refuted",
                                "strategy": "nominal run, then roscert.sim.falsify from "
                                            "the envelopes' corners (least margin)",
                                "runs": self.falsifier_runs,
                                "note": "not a kernel property rule: it can be tested or "
                                        "refuted, never proved"}
        if self.proof is not None:
            out["proof"] = {"label": "proved" if self.proof.holds else "not proved",
                            "method": (self.proof.proof or self.proof.basis).method,
                            "margin_m": q_str(self.proof.margin), **dict(self.proof.numbers)}
        if self.schedules:
            out["receive_times"] = {str(loc): [[q_str(c.receive.lo), q_str(c.receive.hi)]
                                               for c in s.commands]
                                    for loc, s in self.schedules.items()}
        if self.witness is not None:
            out["witness"] = {"label": "checked" if self.witness.ok else "failed",
                              "source": self.witness.source,
                              "violations": {k: list(v) for k, v in self.witness.checks.items()
                                             if v}}
        if self.counterexample is not None:
            assert self.counterexample_at is not None and self.counterexample_margin is not None
            ev = self.counterexample.trace.by_time()
            out["counterexample"] = {
                "label": "checked", "events": len(ev), "shrink_steps": self.shrink_steps,
                "violated_at_s": q_str(self.counterexample_at),
                "margin_m": [q_str(self.counterexample_margin[0]),
                             q_str(self.counterexample_margin[1])],
                "schedule": [{"loc": str(e.loc), "index": e.index, "time": q_str(e.time),
                              "kind": e.kind.value, "topic": e.message.topic.name}
                             for e in ev]}
        return out

    def summary(self) -> str:
        """Plain-text lines for the terminal."""
        lines = [f"{self.system}: {self.label.upper()}  ({self.property})"]
        for c in self.conflicts:
            lines.append(f"  conflict  {c}")
        if self.reason:
            lines.append(f"  {self.reason}")
        if self.proof is not None:
            tag = "proved  " if self.proof.holds else "NOT proved"
            nums = ", ".join(f"{k} {_short(v)}" for k, v in self.proof.numbers.items())
            lines.append(f"  {tag} margin >= {float(self.proof.margin):.4f} m ({nums})")
        if self.witness is not None:
            lines.append(f"  {'checked ' if self.witness.ok else 'FAILED  '} witness: "
                         f"{self.witness.source}")
        if self.counterexample is not None and self.counterexample_margin is not None:
            lines.append(f"  refuted  counterexample: {len(self.counterexample.trace)} events "
                         f"(shrunk in {self.shrink_steps} steps), at t = "
                         f"{float(self.counterexample_at or 0):.4f} s the margin is in "
                         f"[{float(self.counterexample_margin[0]):.4f}, "
                         f"{float(self.counterexample_margin[1]):.4f}] m (< 0: violated)")
        return "\n".join(lines)


def _short(text: str) -> str:
    """A long exact rational shown as a decimal for the terminal (JSON keeps it exact)."""
    try:
        q = parse_rational(text, "number", "a rational")
    except InputError:
        return text
    return text if len(text) <= 12 else f"{float(q):.6g}"


@dataclass(frozen=True)
class Validation:
    """The result of :meth:`CertifiableSystem.validate`: the exact message ``flow`` and the
    ``conflicts`` that make the system vacuous (empty: none found before verification)."""

    flow: MessageFlow
    conflicts: tuple[Conflict, ...]


def _sample_times(ex: Execution, step: Fraction, extra: Fraction) -> list[Fraction]:
    end = max((e.time for e in ex.trace), default=Q(0)) + extra
    n = int(end / step) + 1
    ts = {step * k for k in range(n + 1)} | {e.time for e in ex.trace}
    return sorted(ts)


@dataclass(frozen=True)
class CertifiableSystem:
    """A user's CPS with its robots and property — the object ``roscert certify FILE:NAME``
    loads (``docs/tutorial.md``).

    * ``name`` — for reports; ``cps`` — the :class:`~roscert.cps.CPS`; ``robots`` — its
      :class:`Robot` s; ``property`` — a :class:`Property` (:class:`StaysBelow`,
      :class:`KeepApart`, or your own with the same methods);
    * ``sample_step`` — time index of the proved tubes (seconds; smaller: tighter, slower);
    * ``params`` — the values the system is built from, as JSON (strings, rationals ``"p/q"``;
      optional): with ``sample_step``, the robots and the property they form the certificate's
      ``params``.

    The certificate's program and specs are found in the CPS itself (:meth:`source_modules`):
    the modules defining the handlers run, and those defining the devices, network, physical
    model, robots and property."""

    name: str
    cps: CPS
    robots: tuple[Robot, ...]
    property: Property
    sample_step: Fraction = Q(1, 4)
    params: Mapping[str, Any] | None = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # a subclass could override validate/_witness/_refute and so steer the pipeline
        raise TypeError("CertifiableSystem cannot be subclassed: build one and pass it to "
                        "certify_system")

    def _robots(self) -> dict[Loc, Robot]:
        return {r.loc: r for r in self.robots}

    def validate(self) -> Validation:
        """Validate eagerly (module doc, step 1). Raises :class:`~roscert.errors.SpecError` on
        bad input; returns the flow and the conflicts."""
        if not isinstance(self.cps, CPS):
            raise SpecError(f"{self.name}: cps is a {type(self.cps).__name__}", field="cps",
                            allowed="a roscert.cps.CPS")
        conflicts = list(validate(self.cps))
        if not self.robots:
            raise SpecError(f"{self.name}: no robots declared", field="robots",
                            allowed="at least one Robot")
        robots = self._robots()
        if len(robots) != len(self.robots):
            raise SpecError(f"{self.name}: a robot is declared twice", field="robots",
                            allowed="each location once")
        for r in self.robots:
            a = self.cps.agents.get(r.loc)
            if not isinstance(a, DeviceAgent) or not isinstance(
                    a.spec, VelocityActuator | RateLimitedActuator):
                raise SpecError(f"robot {r.loc!r} is not a device location with a "
                                f"VelocityActuator spec", field="robot.loc",
                                allowed=", ".join(str(k) for k, v in self.cps.agents.items()
                                                  if isinstance(v, DeviceAgent)) or "none")
        for loc in self.property.robots:
            if loc not in robots:
                raise SpecError(f"property {self.property.name} names robot {loc!r}, which is "
                                f"not declared", field=f"property.{self.property.name}",
                                allowed=", ".join(map(str, robots)))
        self._check_evaluable(robots)
        if periodic_sensors(self.cps):   # a feedback loop: its messages depend on the physics
            return Validation(MessageFlow({}, {}), tuple(dict.fromkeys(conflicts)))
        flow = cps_message_flow(self.cps)
        for r in self.robots:
            spec = self.cps.agents[r.loc]
            assert isinstance(spec, DeviceAgent)
            msgs = [d.message for d in flow.receives.get(r.loc, ())]
            # every execution delivers these commands (the flow is exact), so a jump a
            # continuous signal cannot make means no run: a conflict, with its SMT statement
            jumps = jump_conflicts(self.cps, r.loc, msgs)
            if jumps:
                conflicts += jumps
            else:
                check_device_commands(self.cps, r.loc, msgs)
        for loc, blocks in flow.outputs.items():
            for outs in blocks:
                conflicts += check_output_timing(self.cps, loc, outs)
        return Validation(flow, tuple(dict.fromkeys(conflicts)))

    def _check_evaluable(self, robots: Mapping[Loc, Robot]) -> None:
        phys_model = self.cps.physics
        if phys_model is None:
            raise SpecError(f"{self.name}: the CPS has no physical model", field="physics",
                            allowed="CPSBuilder.physics(...)")
        sigs = {k: PiecewisePolynomial.constant(v) for k, v in phys_model.initial_signals().items()}
        try:
            physics = phys_model.assemble(sigs)
        except (RoscertError, KeyError, TypeError, AttributeError, ValueError) as exc:
            raise SpecError(f"the physical model cannot assemble its own initial signals: "
                            f"{exc!r}", field="physics.assemble",
                            allowed="assemble(initial_signals as constant signals)") from exc
        ex = Execution(physics, Trace())
        for loc in self.property.robots:
            try:
                robots[loc].world_enclose(physics, Q(0))
            except (RoscertError, KeyError, TypeError, AttributeError, ValueError) as exc:
                raise SpecError(f"property {self.property.name} cannot be evaluated: robot "
                                f"{loc!r}.position fails on the physics ({exc!r})",
                                field=f"robot {loc}.position",
                                allowed="physics -> planar path (enclose) or PiecewisePolynomial"
                                ) from exc
        try:
            lo, hi = self.property.margin_at(ex, robots, Q(0))
            if not (isinstance(lo, Fraction) and isinstance(hi, Fraction)):
                raise TypeError(f"margin_at returned {lo!r}, {hi!r}")
        except (RoscertError, KeyError, TypeError, AttributeError, ValueError) as exc:
            raise SpecError(f"property {self.property.name} cannot be evaluated: {exc!r}",
                            field=f"property.{self.property.name}",
                            allowed="margin_at(execution, robots, t) -> (Fraction, Fraction)"
                            ) from exc

    # -- certification -----------------------------------------------------------------------

    def certify(self, *, refute: bool = True, search_budget: int = 30,
                shrink_budget: int = 40) -> SystemCertificate:
        """:func:`certify_system` of this system."""
        return certify_system(self, refute=refute, search_budget=search_budget,
                              shrink_budget=shrink_budget)

    def params_json(self) -> dict[str, Any]:
        """The certificate's ``params``: ``sample_step``, each robot's placement and radius, the
        property (its description) and :attr:`params` (canonical JSON, rationals ``"p/q"``)."""
        return {"sample_step": q_str(self.sample_step),
                "robots": {str(r.loc): {"radius": q_str(r.radius),
                                        "placement": _canonical(dataclasses.asdict(r.placement),
                                                                "placement")}
                           for r in self.robots},
                "property": self.property.describe(),
                "system": _canonical(dict(self.params or {}), "params")}

    def source_modules(self) -> tuple[list[ModuleType], list[ModuleType]]:
        """The modules that define this system, found from the objects it runs: the program
        (every software agent's handler and the functions and callables in it) and the specs
        (devices with their views, the external agents, the network and physical models, the
        robots and the property). Only roscert's modules and files outside the Python
        installation count (the standard library and installed packages are the platform)."""
        prog: dict[str, ModuleType] = {}
        specs: dict[str, ModuleType] = {}
        from roscert.agents import SoftwareAgent

        for agent in self.cps.agents.values():
            if isinstance(agent, SoftwareAgent):
                _collect(agent.handler, prog, set(), 0)
            else:
                _collect(agent, specs, set(), 0)
        for obj in (self.cps.network, self.cps.physics, self.cps.physics_check, self.property,
                    *self.robots):
            _collect(obj, specs, set(), 0)
        return list(prog.values()), list(specs.values())

    def _witness(self, schedules: Mapping[Loc, UnicycleSchedule], robots: Mapping[Loc, Robot]
                 ) -> tuple[Witness | None, str | None]:
        """The pipeline's own witness: the simulator's nominal run, ``CPS.check`` (run by the
        kernel's :func:`~roscert.verify.checked_witness`), every robot receiving all its commands
        and the property's margin at every sampled instant; or why no run exists."""
        from roscert.sim import InfeasibleRun, simulate

        try:
            ex = simulate(self.cps, "nominal")
        except InfeasibleRun as exc:
            return None, str(exc)
        missing = [f"{loc} received {len(ex.trace.at(loc))} of {len(s.commands)} commands"
                   for loc, s in schedules.items()
                   if len([e for e in ex.trace.at(loc) if e.is_receive]) != len(s.commands)]
        bad: list[str] = []
        poses: dict[str, tuple[Any, Any, Any]] = {}
        ts = _sample_times(ex, self.sample_step, Q(1))
        for t in ts:
            lo, _ = self.property.margin_at(ex, robots, t)
            if lo < 0:
                bad.append(f"margin may be < 0 at t = {t}")
        for loc in self.property.robots:   # world poses, for the coordinate rules
            for t in ts[::4]:
                poses[f"{loc}@{t}"] = (*robots[loc].world_enclose(ex.physics, t), Q(0))
        if type(self.property) is KeepApart:
            ra, rb = robots[self.property.a], robots[self.property.b]
            for t in ts[::4]:
                poses[f"a@{t}"] = (*ra.world_enclose(ex.physics, t), Q(0))
                poses[f"b@{t}"] = (*rb.world_enclose(ex.physics, t), Q(0))
        src = (f"roscert.sim nominal plant, checked by CPS.check; property checked at "
               f"{len(ts)} sampled instants")
        return checked_witness(self.cps, ex, src, poses=poses,
                               extra={"exercises": missing, "property": bad[:5]}), None

    def _violation(self, ex: Execution, robots: Mapping[Loc, Robot]
                   ) -> tuple[Fraction, tuple[Fraction, Fraction]] | None:
        """The sampled instant where the property is violated worst (certainly: the margin's
        upper end is < 0), with its margin interval; ``None`` if no sample is certain."""
        worst: tuple[Fraction, tuple[Fraction, Fraction]] | None = None
        for t in _sample_times(ex, self.sample_step / 4, Q(1)):
            m = self.property.margin_at(ex, robots, t)
            if m[1] < 0 and (worst is None or m[1] < worst[1][1]):
                worst = (t, m)
        return worst

    def _min_margin(self, ex: Execution, robots: Mapping[Loc, Robot]) -> Fraction:
        return min(self.property.margin_at(ex, robots, t)[1]
                   for t in _sample_times(ex, self.sample_step, Q(1)))

    def _refute_moving(self, robots: Mapping[Loc, Robot],
                       schedules: Mapping[Loc, UnicycleSchedule], moving: Sequence[Loc]
                       ) -> tuple[_Refutation | None, str]:
        """Robots whose last command is not an exact stop never come to rest: simulate the
        nominal run (``CPS.check``-ed up to its horizon) over horizons doubling from twice the
        last command's latest receive up to 2¹⁶ s, and refute with the first that breaks the
        property; else ``None`` and why (the label stays unknown)."""
        from roscert.sim import InfeasibleRun, simulate

        names = ", ".join(map(str, moving))
        last = max(schedules[loc].commands[-1].receive.hi + schedules[loc].reaction_time
                   for loc in moving)
        horizon = max(2 * last, Q(1))
        while horizon <= 2**16:
            try:
                ex = simulate(self.cps, "nominal", until=horizon)
            except InfeasibleRun as exc:
                return None, f"{names} never comes to rest; the simulator found no run: {exc}"
            step = max(self.sample_step, horizon / 4096)
            n = int(horizon / step)
            worst: tuple[Fraction, tuple[Fraction, Fraction]] | None = None
            for k in range(n + 1):
                m = self.property.margin_at(ex, robots, step * k)
                if m[1] < 0:
                    worst = (step * k, m)
                    break
            if worst is not None and CPS.check(self.cps, ex, until=horizon).ok:
                return _Refutation(ex, worst[0], worst[1], 0), (
                    f"{names} never comes to rest within the horizon (its last command is not "
                    f"an exact stop): the nominal run breaks the property at t = "
                    f"{float(worst[0]):.4g} s")
            horizon *= 2
        return None, (f"{names} never comes to rest (its last command is not an exact stop), so "
                      f"no bound is proved; no run broke the property within {2**16} s")

    def _refute(self, robots: Mapping[Loc, Robot], search_budget: int, shrink_budget: int
                ) -> tuple[_Refutation | None, int, str]:
        """The falsifier: the nominal run, then the proof-driven search
        (:func:`roscert.sim.falsify` from the envelopes' corners, :func:`roscert.sim.corner_seeds`)
        for the least margin; a run that passes ``CPS.check`` and certainly breaks the property
        is shrunk. Returns it (or ``None``), the number of runs tried and the search's outcome
        (infeasible runs are counted there, never raised)."""
        from roscert.sim import NominalPlant, Schedule, corner_seeds, falsify, shrink

        def fails(ex: Execution) -> bool:
            # CPS.check itself: a CPS subclass overriding check cannot pass a run
            return self._violation(ex, robots) is not None and CPS.check(self.cps, ex).ok

        base: Callable[[], Any] = NominalPlant
        sched, ex = Schedule.of(self.cps, NominalPlant())
        runs = 1
        outcome = "the nominal run breaks the property"
        if not fails(ex):
            res = falsify(self.cps, lambda e: self._min_margin(e, robots),
                          corner_seeds(self.cps), budget=max(search_budget, 120))
            runs += res.evaluations
            outcome = f"falsifier: {res.outcome()}"
            if res.execution is None or res.seed is None or not fails(res.execution):
                return None, runs, outcome
            seed, overrides = res.seed, dict(res.overrides)

            def base_fn() -> Any:
                return seed.plant(overrides)

            base = base_fn
            sched, ex = Schedule.of(self.cps, base(), base=base)
            if not fails(ex):
                return None, runs, f"{outcome}, but its schedule does not replay the failure"
        sr = shrink(sched, fails, budget=shrink_budget)
        final = sr.execution if sr.execution is not None else ex
        found = self._violation(final, robots)
        assert found is not None
        return _Refutation(final, found[0], found[1], sr.steps), runs, outcome


@dataclass(frozen=True)
class _Refutation:
    execution: Execution
    at: Fraction
    margin: tuple[Fraction, Fraction]
    steps: int


def witness_step(system: CertifiableSystem, base: SystemCertificate, pp: PropertyProof | None,
                 schedules: Mapping[Loc, Any], robots: Mapping[Loc, Robot],
                 seconds: dict[str, float], t_all: float, unwitnessed: str,
                 reason: str = "") -> tuple[SystemCertificate, bool]:
    """The pipeline's own witness, then the kernel's proof attached to it (one step of every
    pipeline: :func:`certify_system` and the closed-loop one). Returns the certificate and
    whether it is final: no run found (unknown, never vacuous), the witness refused, or a proof
    with its witness attached (``unwitnessed`` the reason when the witness failed its checks,
    else ``reason``); otherwise the certificate with the witness, for the falsifier."""
    t0 = time.perf_counter()
    w, infeasible = system._witness(schedules, robots)
    seconds["witness"] = time.perf_counter() - t0
    if infeasible is not None:
        # not vacuous: only a proof that the specs conflict makes a system vacuous
        return dataclasses.replace(base, proof=pp, reason=(
            f"the simulator found no execution of these specs ({infeasible}); no conflict "
            f"between them is proved")), True
    assert w is not None
    base = dataclasses.replace(base, proof=pp, witness=w, witness_execution=w.execution)
    if pp is None or pp.proof is None:
        return base, False
    try:
        attached = pp.proof.with_witness(w)
    except RoscertError as exc:
        return dataclasses.replace(base, reason=str(exc)), True
    seconds["total"] = time.perf_counter() - t_all
    return dataclasses.replace(base, attached=attached, reason=(
        reason if attached.label == "proved" else unwitnessed)), True


def certify_system(system: CertifiableSystem, *, refute: bool = True, search_budget: int = 30,
                   shrink_budget: int = 40) -> SystemCertificate:
    """The certification pipeline for a user's system (module doc): validate, run the program
    (message flow and schedules), the kernel's property rule (only :func:`is_kernel_rule`
    properties), the pipeline's own witness, the falsifier, the label, the binding. Nothing a
    caller supplies can set the label: **vacuous** only with the kernel's proof that the specs
    conflict, **refuted** only with a run that passes ``CPS.check``, **unknown** says why."""
    if not isinstance(system, CertifiableSystem):
        raise SpecError(f"certify_system needs a CertifiableSystem, not a "
                        f"{type(system).__name__}", field="system",
                        allowed="a roscert.certify.CertifiableSystem")
    t_all = time.perf_counter()
    seconds: dict[str, float] = {}
    program, specs = system.source_modules()
    base = SystemCertificate(system.name, system.property.describe(),
                             binding=binding(program, specs, system.params_json()),
                             kernel_rule=is_kernel_rule(system.property), seconds=seconds)
    if periodic_sensors(system.cps):   # a feedback loop: the kernel's closed-loop rule
        from roscert.certify._closed_loop import certify_closed_loop

        return certify_closed_loop(system, base, refute=refute, search_budget=search_budget,
                                   shrink_budget=shrink_budget)
    v = system.validate()
    seconds["validate"] = time.perf_counter() - t_all
    if v.conflicts:
        # vacuous needs the kernel's proof (every solver unsat) of a conflict validate found
        results = [prove_spec_conflict(SmtQuery(f"conflict:{i}", "QF_LRA", c.smt), c.specs,
                                       c.reason)[0]
                   for i, c in enumerate(v.conflicts) if c.smt]
        proved = tuple(pr for pr in results if pr is not None)
        seconds["total"] = time.perf_counter() - t_all
        if proved:
            return dataclasses.replace(
                base, vacuity=proved, reason="the specs admit no execution; nothing was verified")
        return dataclasses.replace(base, reason=(
            "validation found conflicting specs but no conflict is proved: "
            + "; ".join(map(str, v.conflicts))))
    robots = system._robots()
    t0 = time.perf_counter()
    schedules = cps_schedules(system.cps, [r.loc for r in system.robots], flow=v.flow)
    base = dataclasses.replace(base, schedules={str(k): s for k, s in schedules.items()})
    moving = [loc for loc, s in schedules.items() if not s.commands[-1].stops_exactly]
    if moving:
        # no rest instant, so no tube to prove: refute with a run that keeps moving
        found, why = system._refute_moving(robots, schedules, moving)
        seconds["total"] = time.perf_counter() - t_all
        if found is None:
            return dataclasses.replace(base, reason=why)
        return dataclasses.replace(base, counterexample=found.execution,
                                   counterexample_at=found.at, counterexample_margin=found.margin,
                                   falsifier_runs=1, reason=why)
    pp: PropertyProof | None = None
    if base.kernel_rule:   # the trusted map: this system's property and schedules
        pp = prove_property(system.property, schedules, robots, system.sample_step)
        seconds["prove"] = time.perf_counter() - t0
    base, done = witness_step(system, base, pp, schedules, robots, seconds, t_all, (
        "the property is proved but no witness execution passed every check, so the specs "
        "are not shown satisfiable (no conflict is proved either)"))
    if done:
        return base
    found_run: _Refutation | None = None
    runs, outcome = 0, ""
    if refute:
        t0 = time.perf_counter()
        found_run, runs, outcome = system._refute(robots, search_budget, shrink_budget)
        seconds["refute"] = time.perf_counter() - t0
    seconds["total"] = time.perf_counter() - t_all
    if found_run is not None:
        return dataclasses.replace(base, counterexample=found_run.execution,
                                   counterexample_at=found_run.at,
                                   counterexample_margin=found_run.margin,
                                   shrink_steps=found_run.steps, falsifier_runs=runs)
    gap = f"; {outcome}" if outcome else ""
    if pp is not None:
        # unknown: say how big the gap is (the proved margin against the closest run found)
        tubes_of = ", ".join(map(str, system.property.robots))
        reason = (f"the proved margin of {system.property.describe()} is "
                  f"{float(pp.margin):.6f} m and no counterexample was found{gap}; the gap lies "
                  f"between the swept tubes of {tubes_of} (VelocityActuator envelopes, "
                  f"over-approximated) and the runs the falsifier reached")
    else:
        reason = f"not a kernel property rule: {runs} falsifier runs found no violation{gap}"
    return dataclasses.replace(base, falsifier_runs=runs, reason=reason)


def write_pictures(cert: SystemCertificate, system: CertifiableSystem, out_dir: Path
                   ) -> list[Path]:
    """The counterexample's (else the witness's) message-sequence diagram (SVG) and the robots'
    world trajectories (PNG) in ``out_dir``; returns the files written."""
    from roscert._io import atomic_write_bytes, output_dir
    from roscert.report import Polyline, sequence_svg, trajectory_png

    ex = cert.counterexample or cert.witness_execution
    if ex is None:
        return []
    kind: Literal["counterexample", "nominal"] = (
        "counterexample" if cert.counterexample is not None else "nominal")
    out_dir = output_dir(out_dir, "out_dir")
    end = float(max(e.time for e in ex.trace)) + 1.0
    ts = [end * i / 400 for i in range(401)]
    lines = []
    for i, r in enumerate(system.robots):
        xs, ys = r.world_float(ex.physics, ts)
        # the first robot in the run's style, the others in the neutral "run" style
        lines.append(Polyline.from_xy(xs, ys, kind if i == 0 else "run",
                                      name=f"{r.loc} ({kind})"))
    what = (f"violated at t = {float(cert.counterexample_at or 0):.3f} s"
            if cert.counterexample is not None else "witness")
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in system.name) + f"-{kind}"
    svg = sequence_svg(ex.trace, title=f"{system.name}: {kind} ({len(ex.trace)} events), {what}")
    r0 = system.robots[0].placement
    png = trajectory_png(lines, start=(r0.x, r0.y), zoom=False,
                         title=f"{system.name}: {kind} trajectories ({what})")
    f_svg, f_png = out_dir / f"{stem}.svg", out_dir / f"{stem}.png"
    atomic_write_bytes(f_svg, svg.encode())
    atomic_write_bytes(f_png, png)
    return [f_svg, f_png]
