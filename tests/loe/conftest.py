from __future__ import annotations

import pytest
from loe_traces import build_events

from roscert.loe import Event, Trace


@pytest.fixture
def events() -> list[Event]:
    return build_events()


@pytest.fixture
def trace(events: list[Event]) -> Trace:
    return Trace(events)
