"""The parts a CPS is built from: device and external agents, the network model, the physical
model protocol (spec §1.6–§1.8)."""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Protocol, runtime_checkable

from roscert._checks import exact_rational
from roscert.agents import DeviceSpec, QInterval, SoftwareAgent
from roscert.cps._emission import SensorEmission
from roscert.errors import SpecError
from roscert.loe import DelayBounds, Event, Loc, Message, Topic, Violation, interval_empty


def _identity(physics: Any) -> Any:
    return physics


@dataclass(frozen=True)
class DeviceAgent:
    """A device (hardware) agent (ROSCoq ``DeviceSemantics view dev``): a :class:`DeviceSpec`,
    the ``view`` (``DeviceView``: physics → what the spec reads, e.g. ``{"linear": ic.lin_vel,
    "angular": ic.omega}``), the topics it ``subscribes``/``publishes``, and ``drives``: which
    signal of the physical model each actuated signal of the spec's envelope is (e.g.
    ``{"linear": "lin_vel", "angular": "omega"}``), used by the simulator's plants.

    A device that publishes (a sensor) needs an ``emission`` model (a :class:`SensorEmission`,
    e.g. :class:`ZoneAlert` for the train's ``ProximitySensor``) for the simulator to generate its
    sends; the spec may instead implement ``next_send`` itself."""

    spec: DeviceSpec
    subscribes: tuple[Topic, ...] = ()
    publishes: tuple[Topic, ...] = ()
    view: Callable[[Any], Any] = _identity
    drives: Mapping[str, str] = field(default_factory=dict)
    emission: SensorEmission | None = None

    def check(self, physics: Any, local_events: Sequence[Event]) -> list[Violation]:
        """The device spec on one run: ``spec.check(view(physics), local_events)``."""
        return self.spec.check(self.view(physics), local_events)

    def emission_model(self) -> SensorEmission | None:
        """How this device sends (for the simulator): ``emission`` if given, else the spec
        itself when it implements :class:`SensorEmission` (``next_send``), else ``None``."""
        if self.emission is not None:
            return self.emission
        return self.spec if isinstance(self.spec, SensorEmission) else None


@dataclass(frozen=True)
class ExternalSend:
    """One timed send of an external agent: ``message`` sent at a time in ``window`` (seconds;
    a point interval for a fixed time)."""

    window: QInterval
    message: Message

    @staticmethod
    def at(time: Fraction | int, message: Message) -> ExternalSend:
        return ExternalSend(QInterval.point(exact_rational(time, "time", SpecError)), message)


@dataclass(frozen=True)
class ExternalAgent:
    """An external agent (ROSCoq ``externalCmdSemantics``): its local trace is exactly the
    listed sends, in order, each at a time in its window, and nothing else."""

    sends: tuple[ExternalSend, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "sends", tuple(self.sends))
        for a, b in zip(self.sends, self.sends[1:], strict=False):
            if b.window.lo < a.window.lo:
                raise SpecError("external sends must be listed in time order",
                                field="sends", allowed="non-decreasing window starts")

    @property
    def subscribes(self) -> tuple[Topic, ...]:
        return ()

    @property
    def publishes(self) -> tuple[Topic, ...]:
        return tuple(dict.fromkeys(s.message.topic for s in self.sends))

    def check(self, local_events: Sequence[Event]) -> list[Violation]:
        out: list[Violation] = []
        for i, e in enumerate(local_events):
            if i >= len(self.sends):
                out.append(Violation("externalSemantics", (e.ref,),
                                     f"event {i} is extra: only {len(self.sends)} sends are listed"))
                continue
            s = self.sends[i]
            if not e.is_send:
                out.append(Violation("externalSemantics", (e.ref,), "an external agent only sends"))
            elif (e.message.topic, e.message.payload) != (s.message.topic, s.message.payload):
                out.append(Violation("externalSemantics", (e.ref,),
                                     f"sent {e.message.payload!r} on {e.message.topic}, listed "
                                     f"{s.message.payload!r} on {s.message.topic}"))
            if not s.window.contains(e.time):
                out.append(Violation("externalSemantics", (e.ref,),
                                     f"sent at {e.time}, outside its window {s.window}"))
        if len(local_events) < len(self.sends):
            out.append(Violation("externalSemantics", (),
                                 f"only {len(local_events)} of {len(self.sends)} listed sends "
                                 f"happened"))
        return out


Agent = SoftwareAgent[Any] | DeviceAgent | ExternalAgent
"""What a location runs."""


def _check_link_delay(b: DelayBounds[Any], name: str) -> None:
    """What a link's delay bounds need beyond an ``accDelDelay``: a finite upper end (the
    simulator and the verifier schedule deliveries by it), ``δ > 0`` (a receive follows its send
    in time) and at least one acceptable delay."""
    if not isinstance(b, DelayBounds):
        raise SpecError(f"{name} must be a DelayBounds, got {b!r}", field=name,
                        allowed="roscert.cps.DelayBounds")
    if b.hi is None:
        raise SpecError(f"{name} has no upper bound", field=f"{name}.hi",
                        allowed="a rational (seconds)")
    if b.lo < 0 or (b.lo == 0 and not b.lo_open):
        raise SpecError(f"delivery delay lower bound {b.lo} allows a zero delay",
                        field=f"{name}.lo", allowed="lo > 0, or lo = 0 with lo_open=True")
    if interval_empty(b.lo, b.hi, b.lo_open, b.hi_open):
        raise SpecError(f"empty delay range lo={b.lo}, hi={b.hi}", field=f"{name}.hi",
                        allowed=f"> {b.lo}")


@dataclass(frozen=True)
class NetworkModel:
    """The network (ROSCoq ``Connectivity.accDelDelay`` + ``EOReliableDelivery`` + ``minGap``).

    ``delay`` bounds every link; ``links`` overrides it per ``(sender, receiver)`` pair.
    ``min_gap`` (seconds > 0) is ``minGap``: every event is after it and events at one location
    are at least that far apart. ``reliable`` selects ``EOReliableDelivery`` (eventual delivery,
    ``recvSend``, ``noSpamRecv``, FIFO per link), the model of both paper examples.
    """

    delay: DelayBounds[Fraction]
    min_gap: Fraction
    links: Mapping[tuple[Hashable, Hashable], DelayBounds[Fraction]] = field(default_factory=dict)
    reliable: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "min_gap", exact_rational(self.min_gap, "min_gap", SpecError))
        if self.min_gap <= 0:
            raise SpecError(f"min_gap must be > 0, got {self.min_gap}", field="min_gap",
                            allowed="rational > 0 (seconds)")
        _check_link_delay(self.delay, "delay")
        for link, b in self.links.items():
            _check_link_delay(b, f"links[{link!r}]")

    def bounds(self, sender: Loc, receiver: Loc) -> DelayBounds[Fraction]:
        """The delay bounds on the link ``sender → receiver``."""
        return self.links.get((sender, receiver), self.delay)

    def acc_del_delay(self, sender: Loc, receiver: Loc, delta: Fraction) -> bool:
        """ROSCoq ``accDelDelay sender receiver δ``."""
        return self.bounds(sender, receiver).contains(delta)


@runtime_checkable
class PhysicalModel(Protocol):
    """A physical model (ROSCoq ``PhysicalModel``) as the simulator needs it: the actuated signals
    with their values at time 0, and how signals assemble into a physics evolution (e.g. velocity
    signals → an ``ICreate`` record with heading and position)."""

    def initial_signals(self) -> Mapping[str, Fraction]: ...

    def assemble(self, signals: Mapping[str, Any]) -> Any: ...
