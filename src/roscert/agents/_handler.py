"""The handler protocol and software agents (spec §1.3, ``src/MsgHandler.v``, ``message.v``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Generic, Protocol, TypeVar

from roscert.errors import SpecError
from roscert.loe import Message, Topic, mk_delayed_mesg

S = TypeVar("S")


class Handler(Protocol[S]):
    """A message handler (ROSCoq ``MsgHandlerType S Message (list Message)``): a pure function
    ``handle(state, msg) -> (new_state, outputs)``. It must not do I/O; the simulator, the verifier
    and the ROS runner all call the same object."""

    def handle(self, state: S, msg: Message) -> tuple[S, list[Message]]: ...


@dataclass(frozen=True)
class PureHandler:
    """ROSCoq ``mkPureProcess (delayedLift2Mesg f)``: a stateless handler lifted from
    ``f : payload -> [(delay, payload)]`` reading topic ``inp`` and writing topic ``out``.
    Messages on other topics produce no output."""

    inp: Topic
    out: Topic
    program: Callable[[Any], Sequence[tuple[Fraction, Any]]]

    def handle(self, state: None, msg: Message) -> tuple[None, list[Message]]:
        payload = msg.payload_on(self.inp)
        if payload is None:
            return state, []
        out = self.out
        return state, [mk_delayed_mesg(out, p, d) for d, p in self.program(payload)]


@dataclass(frozen=True)
class SoftwareAgent(Generic[S]):
    """A software agent (ROSCoq ``RosSwNode``): a handler with its initial state, the topics it
    subscribes to and publishes, and two numbers that exist only for reasoning:
    ``proc_time`` (``procTime``, seconds, assumed processing time) and ``timing_acc``
    (``timingAcc``, seconds > 0, tolerance on send times)."""

    handler: Handler[S]
    initial_state: S
    subscribes: tuple[Topic, ...]
    publishes: tuple[Topic, ...]
    proc_time: Fraction
    timing_acc: Fraction

    def __post_init__(self) -> None:
        if self.proc_time < 0:
            raise SpecError(f"proc_time must be >= 0, got {self.proc_time}", field="proc_time",
                            allowed="rational >= 0 (seconds)")
        if self.timing_acc <= 0:
            raise SpecError(f"timing_acc must be > 0, got {self.timing_acc}", field="timing_acc",
                            allowed="rational > 0 (seconds)")

    def step(self, state: S, msg: Message) -> tuple[S, list[Message]]:
        """Run the handler once, checking that outputs go only to published topics."""
        new_state, outs = self.handler.handle(state, msg)
        for m in outs:
            if m.topic not in self.publishes:
                raise SpecError(f"handler output on topic {m.topic.name!r}, which the agent does "
                                f"not publish", field="publishes",
                                allowed=", ".join(t.name for t in self.publishes))
        return new_state, outs
