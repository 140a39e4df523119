"""The train's parameters (spec §3 ``ConcreteValues`` plus the modelling choices spec §3 leaves open).

Units: metres, seconds, m/s. Every number is an exact rational; a TOML file may give integers,
strings such as ``"1/2"`` or ``"0.25"`` (read exactly), never floats.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from fractions import Fraction
from pathlib import Path
from typing import Any, Literal

from roscert.errors import InputError
from roscert.inputs import parse_rational, parse_toml, read_input_text
from roscert.verify import MOTOR_POLICIES, Delay, MotorPolicy, TrainSafetyModel

ControllerTiming = Literal["legacy", "window", "swsemantics"]
CONTROLLER_TIMINGS: tuple[ControllerTiming, ...] = ("legacy", "window", "swsemantics")

_Q = Fraction


@dataclass(frozen=True)
class TrainParams:
    """All numbers of the train CPS.

    Spec constants (``ConcreteValues``): ``half_width`` (``hwidth`` = 2 m), ``boundary`` (100 m,
    walls at ±100), ``alert_dist`` (``alertDist`` = 16 m), ``max_delay`` (the sensors'
    ``maxDelay`` = 1 s), ``reaction_time`` (``reactionTime`` = 1 s), ``speed`` (1 m/s),
    ``initial_pos`` (0 m), ``net_delay`` (``accDelDelay δ ⇔ δ < 1``), ``proc_time`` = 1/2 s and
    ``timing_acc`` = 1/3 s (``ControllerNode``), ``safe_pos`` (``TrainSafe``'s 95 m).

    Choices (``docs/train.md`` says why): ``initial_vel`` = +speed (the spec's 0 makes every
    execution trivial, findings item 1); ``controller_timing`` — which reading of the controller's
    timing (findings item 4): ``"window"`` ``t_r < t_s < t_r + 1`` (spec §3: "every response is
    sent within ``(t_recv, t_recv + 1)``", ``onlyNeededForOldProofs``; default), ``"legacy"``
    ``t_r < t_s < t_r + procTime`` (the 2015 ``possibleDeqSendOncePair`` the train was proved
    against), ``"swsemantics"`` ``|t_r + procTime − t_s| ≤ timingAcc``; under every reading the
    controller handles one message at a time (``docs/train.md``);
    ``motor_policy`` — ``"ignore_repeats"`` (a repeated identical command does not restart the
    reaction window; default), ``"spacing"`` (``reactionTime < minGap`` for the motor's receives:
    proved too, but it constrains the sensors and the network, so ``roscert.sim`` finds no
    witness) or ``"restart"`` (the motor spec literally: unsafe, findings item 3);
    ``min_gap`` (``minGap`` of every location, seconds).
    """

    half_width: Fraction = _Q(2)
    boundary: Fraction = _Q(100)
    alert_dist: Fraction = _Q(16)
    max_delay: Fraction = _Q(1)
    reaction_time: Fraction = _Q(1)
    speed: Fraction = _Q(1)
    initial_pos: Fraction = _Q(0)
    initial_vel: Fraction = _Q(1)
    net_delay: Fraction = _Q(1)
    proc_time: Fraction = _Q(1, 2)
    timing_acc: Fraction = _Q(1, 3)
    min_gap: Fraction = _Q(1, 100)
    safe_pos: Fraction = _Q(95)
    controller_timing: ControllerTiming = "window"
    motor_policy: MotorPolicy = "ignore_repeats"

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("controller_timing", "motor_policy"):
                continue
            if isinstance(v, bool) or not isinstance(v, int | Fraction):
                raise InputError(f"{f.name} must be an exact rational, got {v!r}", field=f.name,
                                 allowed="int, Fraction or a string like '1/2'")
            object.__setattr__(self, f.name, Fraction(v))
        positive = ("half_width", "boundary", "max_delay", "speed", "net_delay", "timing_acc",
                    "min_gap", "safe_pos")
        for name in positive:
            if getattr(self, name) <= 0:
                raise InputError(f"{name} must be > 0, got {getattr(self, name)}", field=name,
                                 allowed="rational > 0")
        for name in ("alert_dist", "reaction_time", "proc_time"):
            if getattr(self, name) < 0:
                raise InputError(f"{name} must be >= 0, got {getattr(self, name)}", field=name,
                                 allowed="rational >= 0")
        if self.controller_timing not in CONTROLLER_TIMINGS:
            raise InputError(f"controller_timing {self.controller_timing!r} unknown",
                             field="controller_timing", allowed=", ".join(CONTROLLER_TIMINGS))
        if self.motor_policy not in MOTOR_POLICIES:
            raise InputError(f"motor_policy {self.motor_policy!r} unknown", field="motor_policy",
                             allowed=", ".join(MOTOR_POLICIES))
        if self.alert_dist >= self.boundary - self.half_width:
            raise InputError(f"alert_dist {self.alert_dist} leaves no room between the zones",
                             field="alert_dist",
                             allowed=f"0 <= alert_dist < {self.boundary - self.half_width}")
        thr = self.boundary - self.half_width - self.alert_dist
        if not abs(self.initial_pos) < thr:
            raise InputError(f"initial_pos {self.initial_pos} is inside an alert zone",
                             field="initial_pos", allowed=f"-{thr} < initial_pos < {thr}")
        if self.initial_vel not in (self.speed, -self.speed, 0):
            raise InputError(f"initial_vel must be ±speed or 0, got {self.initial_vel}",
                             field="initial_vel", allowed=f"{-self.speed}, 0 or {self.speed}")
        if self.controller_timing == "swsemantics" and self.timing_acc > self.proc_time:
            raise InputError(f"timing_acc {self.timing_acc} > proc_time {self.proc_time} lets the "
                             f"controller answer before it receives", field="timing_acc",
                             allowed=f"0 < timing_acc <= proc_time = {self.proc_time}")
        if self.controller_timing == "legacy" and self.proc_time <= 0:
            raise InputError("the legacy window (t_r, t_r + proc_time) is empty",
                             field="proc_time", allowed="rational > 0")
        if self.min_gap * 2 >= self.max_delay:
            raise InputError(f"min_gap {self.min_gap} leaves the sensor no room to fire every "
                             f"max_delay", field="min_gap", allowed=f"0 < min_gap < {self.max_delay / 2}")

    # -- derived ---------------------------------------------------------------------------
    def controller_delay(self) -> Delay:
        """The controller's send delay after its receive under ``controller_timing`` (seconds)."""
        if self.controller_timing == "legacy":
            return Delay("controller", "possibleDeqSendOncePair: t_r < t_s < t_r + procTime",
                         _Q(0), self.proc_time, True, True)
        if self.controller_timing == "window":
            return Delay("controller", "onlyNeededForOldProofs: t_r < t_s < t_r + 1",
                         _Q(0), _Q(1), True, True)
        return Delay("controller", "SwSemantics: |t_r + procTime − t_s| <= timingAcc",
                     self.proc_time - self.timing_acc, self.proc_time + self.timing_acc,
                     self.proc_time == self.timing_acc, False)

    def safety_model(self) -> TrainSafetyModel:
        """The record :mod:`roscert.verify` reasons about."""
        return TrainSafetyModel(self.speed, self.half_width, self.boundary, self.alert_dist,
                                self.max_delay, self.net_delay, self.controller_delay(),
                                self.reaction_time, self.initial_pos, self.initial_vel,
                                self.motor_policy, self.safe_pos)

    @property
    def threshold(self) -> Fraction:
        """``boundary − hwidth − alertDist``: the centre position where an alert zone starts."""
        return self.boundary - self.half_width - self.alert_dist

    def with_(self, **changes: Any) -> TrainParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, str]:
        """Every field as a string (rationals as ``p/q``), for JSON/TOML."""
        return {k: str(v) for k, v in asdict(self).items()}


def _parse_field(name: str, raw: Any) -> Any:
    if name in ("controller_timing", "motor_policy"):
        if not isinstance(raw, str):
            raise InputError(f"{name} must be a string, got {raw!r}", field=name,
                             allowed=", ".join(CONTROLLER_TIMINGS if name == "controller_timing"
                                               else MOTOR_POLICIES))
        return raw
    if isinstance(raw, bool) or isinstance(raw, float):
        raise InputError(f"{name} = {raw!r}: floats are not exact; write it as a string "
                         f"(e.g. \"1/2\" or \"0.5\")", field=name, allowed="integer or 'p/q' string")
    if isinstance(raw, int):
        return Fraction(raw)
    if isinstance(raw, str):
        return parse_rational(raw, name, "integer or 'p/q' string")
    raise InputError(f"{name} = {raw!r} has the wrong type", field=name,
                     allowed="integer or 'p/q' string")


def params_from_mapping(data: dict[str, Any]) -> TrainParams:
    """Parameters from a mapping (e.g. a parsed TOML table); unknown keys are errors."""
    known = {f.name for f in fields(TrainParams)}
    table = data.get("train", data)
    if not isinstance(table, dict):
        raise InputError("the [train] table is not a table", field="train",
                         allowed="a TOML table of parameters")
    kwargs: dict[str, Any] = {}
    for k, v in table.items():
        if k not in known:
            raise InputError(f"unknown parameter {k!r}", field=k, allowed=", ".join(sorted(known)))
        kwargs[k] = _parse_field(k, v)
    return TrainParams(**kwargs)


def load_params(path: str | Path) -> TrainParams:
    """Read parameters from a TOML file (top level or a ``[train]`` table)."""
    p = Path(path)
    text = read_input_text(p, field="--params", allowed="a readable UTF-8 TOML file")
    data = parse_toml(text, str(p), field="--params", allowed="a TOML file")
    return params_from_mapping(data)
