"""The train's safety as an inductive invariant of a hybrid automaton, discharged by SMT.

This is the second, independent argument for the bound of :mod:`roscert.verify._train_reach`:
no interval propagation, no envelope integration — an automaton whose every clock constraint is
one spec of spec §3, a candidate invariant, and an SMT solver asked for a counterexample to each
proof obligation (an ``unsat`` of the negated step, over real arithmetic, ``QF_LRA``).

Automaton (``σ = +1`` right side, ``σ = −1`` left, ``X`` the zone threshold, ``s = speed``):

* ``CRUISE_σ``: ``velX = σ·s`` (``posX' = σ·s``), mode invariant ``σ·x ≤ X``; jump to ``SENSE_σ``
  when ``σ·x = X`` (the train reaches the alert zone);
* ``SENSE_σ``, ``NET1_σ``, ``CTRL_σ``, ``NET2_σ``: still ``velX = σ·s``; a clock ``c`` measures the
  stage; mode invariant ``c < hi`` (or ``≤`` for a closed end); jump to the next stage when
  ``c > lo`` (or ``≥``), resetting ``c`` — the stages are ``ProximitySensor`` (i), the network,
  the controller's timing, the network;
* ``REACT_σ``: the motor received ``−σ·s``; ``|posX'| ≤ s`` (``SlowMotorQ``'s ``between``),
  ``c ≤ reactionTime``; jump to ``CRUISE_−σ`` (``velX`` has reached ``−σ·s``). With the motor policy
  ``restart`` a further command may restart the window: a jump ``REACT_σ → REACT_σ``, ``c := 0``.

A flow step lets time ``τ ≥ 0`` pass; the invariants and mode invariants are convex, so checking
the end point suffices. The candidate invariant per mode bounds ``σ·x − s·c`` by the threshold plus
``s`` times the sum of the previous stages' upper delays. The obligations are: the initial state
satisfies it; every flow and jump preserves it; it implies ``|posX| ≤ safe_pos`` (spec
``TrainSafe``) and ``|posX| ≤ sup_pos`` (the reachability bound, i.e. the clearance claim).

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from roscert.verify._kernel._smt import SmtQuery
from roscert.verify._kernel._smt import smt_real as _num
from roscert.verify._train_reach import Delay, TrainSafetyModel

STAGES = ("SENSE", "NET1", "CTRL", "NET2")


def _and(*xs: str) -> str:
    return xs[0] if len(xs) == 1 else f"(and {' '.join(xs)})"


@dataclass(frozen=True, slots=True)
class Mode:
    """One automaton mode: ``name``, side ``sigma`` (+1 right, −1 left), ``stage`` (index into
    ``CRUISE, SENSE, NET1, CTRL, NET2, REACT`` = 0..5)."""

    name: str
    sigma: int
    stage: int


def modes() -> list[Mode]:
    out: list[Mode] = []
    for sigma, side in ((1, "R"), (-1, "L")):
        for k, nm in enumerate(("CRUISE", *STAGES, "REACT")):
            out.append(Mode(f"{nm}_{side}", sigma, k))
    return out


class TrainAutomaton:
    """The automaton and candidate invariant for ``model``; :meth:`obligations` renders them."""

    def __init__(self, model: TrainSafetyModel, sup_pos: Fraction) -> None:
        model.check_hypotheses()
        self.m = model
        self.sup_pos = sup_pos
        self.delays: tuple[Delay, ...] = model.stages()
        # L[k] = sum of the upper delays of the stages before stage k (k = 1..5), strict[k] whether
        # one of those ends is open (then the bound is strict).
        self.L: dict[int, Fraction] = {1: Fraction(0)}
        self.strict: dict[int, bool] = {1: False}
        for k in range(2, 6):
            d = self.delays[k - 2]
            self.L[k] = self.L[k - 1] + d.hi
            self.strict[k] = self.strict[k - 1] or d.hi_open

    # -- terms -----------------------------------------------------------------------------
    def _sx(self, sigma: int, x: str) -> str:
        return x if sigma == 1 else f"(- {x})"

    def inv(self, mode: Mode, x: str, c: str) -> str:
        """The candidate invariant of ``mode`` on position term ``x`` and clock term ``c``."""
        s, X = self.m.speed, self.m.threshold
        sx = self._sx(mode.sigma, x)
        E = self.sup_pos
        if mode.stage == 0:
            # cruising towards side σ: came from the other side's reversal, not yet in the zone
            return _and(f"(<= {_num(-E)} {sx})", f"(<= {sx} {_num(X)})", f"(>= {c} 0.0)")
        k = mode.stage
        op = "<" if self.strict[k] else "<="
        upper = f"({op} (- {sx} (* {_num(s)} {c})) {_num(X + s * self.L[k])})"
        if k <= 4:
            d = self.delays[k - 1]
            cop = "<" if d.hi_open else "<="
            return _and(f"(<= {_num(X)} {sx})", upper, f"(>= {c} 0.0)",
                        f"({cop} {c} {_num(d.hi)})")
        return _and(upper, f"(>= (+ {sx} (* {_num(s)} {c})) {_num(X)})", f"(>= {c} 0.0)",
                    f"(<= {c} {_num(self.m.reaction_time)})")

    def mode_inv(self, mode: Mode, x: str, c: str) -> str:
        """The mode invariant (what the specs force while in ``mode``)."""
        sx = self._sx(mode.sigma, x)
        if mode.stage == 0:
            return f"(<= {sx} {_num(self.m.threshold)})"
        if mode.stage <= 4:
            d = self.delays[mode.stage - 1]
            return f"({'<' if d.hi_open else '<='} {c} {_num(d.hi)})"
        return f"(<= {c} {_num(self.m.reaction_time)})"

    def flow(self, mode: Mode) -> str:
        """``τ ≥ 0`` elapses from ``(x, c)`` to ``(x2, c2)``."""
        s = self.m.speed
        parts = ["(>= tau 0.0)", "(= c2 (+ c tau))", self.mode_inv(mode, "x2", "c2")]
        if mode.stage == 5:
            parts.append(f"(<= (- x2 x) (* {_num(s)} tau))")
            parts.append(f"(<= (- x x2) (* {_num(s)} tau))")
        else:
            parts.append(f"(= x2 (+ x (* {_num(mode.sigma * s)} tau)))")
        return _and(*parts)

    def jumps(self, mode: Mode) -> list[tuple[Mode, str]]:
        """``(target mode, guard-and-reset)`` for every discrete transition out of ``mode``."""
        ms = {(md.sigma, md.stage): md for md in modes()}
        sx = self._sx(mode.sigma, "x")
        if mode.stage == 0:
            return [(ms[(mode.sigma, 1)], _and(f"(= {sx} {_num(self.m.threshold)})",
                                               "(= x2 x)", "(= c2 0.0)"))]
        if mode.stage <= 4:
            d = self.delays[mode.stage - 1]
            g = f"({'>' if d.lo_open else '>='} c {_num(d.lo)})"
            return [(ms[(mode.sigma, mode.stage + 1)], _and(g, "(= x2 x)", "(= c2 0.0)"))]
        out = [(ms[(-mode.sigma, 0)], _and("(>= c 0.0)", "(= x2 x)", "(= c2 0.0)"))]
        if self.m.motor_policy == "restart":
            out.append((mode, _and("(= x2 x)", "(= c2 0.0)")))
        return out

    # -- obligations ---------------------------------------------------------------------------
    def obligations(self) -> list[SmtQuery]:
        """Every query whose ``unsat`` the proof needs, named for the report."""
        decl = "(declare-const x Real)(declare-const c Real)"
        decl2 = decl + "(declare-const x2 Real)(declare-const c2 Real)(declare-const tau Real)"
        out: list[SmtQuery] = []
        ms = modes()
        v0 = self.m.initial_vel
        if v0 != 0:
            init = next(md for md in ms if md.stage == 0 and md.sigma * v0 > 0)
            out.append(SmtQuery(f"init:{init.name}", "QF_LRA",
                                f"{decl}(assert (= x {_num(self.m.initial_pos)}))"
                                f"(assert (= c 0.0))(assert (not {self.inv(init, 'x', 'c')}))"))
        for md in ms:
            out.append(SmtQuery(f"flow:{md.name}", "QF_LRA",
                                f"{decl2}(assert {self.inv(md, 'x', 'c')})"
                                f"(assert {self.flow(md)})"
                                f"(assert (not {self.inv(md, 'x2', 'c2')}))"))
            for tgt, rel in self.jumps(md):
                out.append(SmtQuery(f"jump:{md.name}->{tgt.name}", "QF_LRA",
                                    f"{decl2}(assert {self.inv(md, 'x', 'c')})(assert {rel})"
                                    f"(assert (not {self.inv(tgt, 'x2', 'c2')}))"))
            for nm, bound in (("TrainSafe", self.m.safe_pos), ("clearance", self.sup_pos)):
                out.append(SmtQuery(f"{nm}:{md.name}", "QF_LRA",
                                    f"{decl}(assert {self.inv(md, 'x', 'c')})"
                                    f"(assert (or (> x {_num(bound)}) (< x {_num(-bound)})))"))
        return out
