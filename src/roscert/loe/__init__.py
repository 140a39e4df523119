"""The Logic of Events: topics, messages, events, traces, and the (corrected) axioms as checkers."""

from roscert.loe._core import (
    Event,
    EventKind,
    EventRef,
    Header,
    Loc,
    Message,
    Topic,
    Trace,
    Violation,
    mk_delayed_mesg,
    mk_imm_mesg,
)

__all__ = [
    "Event",
    "EventKind",
    "EventRef",
    "Header",
    "Loc",
    "Message",
    "Topic",
    "Trace",
    "Violation",
    "mk_delayed_mesg",
    "mk_imm_mesg",
]
