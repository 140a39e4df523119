"""A cyber-physical system (ROSCoq ``CPS``, spec §1.8), built and validated like Drake's
``DiagramBuilder``: declare topics, locations and their agents, the network and the physical
model; :meth:`CPSBuilder.build` checks the wiring once; :meth:`CPS.check` checks an execution
against every axiom and spec."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.agents import SoftwareAgent, check_sw_semantics, check_sw_semantics_legacy
from roscert.cps._emission import SensorEmission
from roscert.cps._parts import Agent, DeviceAgent, ExternalAgent, NetworkModel, PhysicalModel
from roscert.errors import SpecError
from roscert.loe import (
    Loc,
    Topic,
    TopicInfo,
    Trace,
    Violation,
    check_event_axioms,
    check_reliable_delivery,
)


@dataclass(frozen=True)
class Execution:
    """One run (ROSCoq ``CPSExecution``): the physics evolution and the trace of events."""

    physics: Any
    trace: Trace


@dataclass
class CheckReport:
    """The result of :meth:`CPS.check`: violations grouped by checker (``"eventAxioms"``,
    ``"network"``, ``"agent:<loc>"``, ``"physics"``). ``ok`` iff there are none; then the run is
    a **checked** execution of the CPS."""

    violations: dict[str, list[Violation]] = field(default_factory=dict)
    events: int = 0

    @property
    def ok(self) -> bool:
        return not any(self.violations.values())

    def all(self) -> list[Violation]:
        """Every violation, in checker order."""
        return [v for vs in self.violations.values() for v in vs]

    def __str__(self) -> str:
        if self.ok:
            return f"ok: {self.events} events, checkers {', '.join(self.violations)} all hold"
        lines = [f"{len(self.all())} violation(s) in {self.events} events:"]
        for name, vs in self.violations.items():
            for v in vs:
                lines.append(f"  {name}: {v}")
        return "\n".join(lines)


class CPS:
    """A built, validated system: ``agents`` (location → agent), ``topics``, ``network``,
    ``physics`` (the :class:`PhysicalModel`) and an optional ``physics_check`` (e.g.
    :func:`roscert.physics.check_icreate_physics`) run on every execution. Create it with
    :class:`CPSBuilder`."""

    def __init__(self, agents: Mapping[Loc, Agent], topics: Mapping[str, Topic],
                 network: NetworkModel, physics: PhysicalModel | None,
                 physics_check: Callable[[Any], list[Violation]] | None,
                 legacy: frozenset[Loc] = frozenset()) -> None:
        self.agents: dict[Loc, Agent] = dict(agents)
        self.legacy = legacy
        self.topics: dict[str, Topic] = dict(topics)
        self.network = network
        self.physics = physics
        self.physics_check = physics_check

    @property
    def locations(self) -> list[Loc]:
        return list(self.agents)

    def topic_info(self, loc: Loc) -> TopicInfo:
        """ROSCoq ``validTopics loc``: the topics ``loc`` subscribes to and publishes."""
        a = self.agents[loc]
        return TopicInfo(tuple(a.subscribes), tuple(a.publishes))

    def subscribers(self, topic: Topic) -> list[Loc]:
        """Locations subscribed to ``topic``, in declaration order."""
        return [loc for loc, a in self.agents.items() if topic in a.subscribes]

    def check(self, execution: Execution, *, until: Fraction | None = None) -> CheckReport:
        """Check ``execution`` against the corrected event axioms, the network model
        (``EOReliableDelivery`` with ``accDelDelay``), every agent's semantics (``SwSemantics``,
        device specs via their views, external agents) and the physical model. ``until``
        (seconds): the trace is a prefix ending there, so outputs not yet due are not missing."""
        trace = execution.trace
        rep = CheckReport(events=len(trace))
        rep.violations["eventAxioms"] = check_event_axioms(trace, self.network.min_gap)
        if self.network.reliable:
            info = {loc: self.topic_info(loc) for loc in self.agents}
            rep.violations["network"] = check_reliable_delivery(
                trace, info, self.network.acc_del_delay)
        for loc in trace.locations:
            if loc not in self.agents:
                rep.violations.setdefault("locations", []).append(
                    Violation("locEvtIndex", (trace.at(loc)[0].ref,),
                              f"events at undeclared location {loc!r}"))
        for loc, a in self.agents.items():
            evs = trace.at(loc)
            if isinstance(a, SoftwareAgent):
                sem = check_sw_semantics_legacy if loc in self.legacy else check_sw_semantics
                vs = sem(a, evs, loc, until=until)
            elif isinstance(a, DeviceAgent):
                vs = a.check(execution.physics, evs)
            else:
                vs = a.check(evs)
            rep.violations[f"agent:{loc}"] = vs
        if self.physics_check is not None:
            rep.violations["physics"] = self.physics_check(execution.physics)
        return rep

    def __repr__(self) -> str:
        return f"CPS(locations={self.locations}, topics={list(self.topics)})"


class CPSBuilder:
    """Declare a CPS step by step, then :meth:`build` it (validating the wiring once).

    >>> b = CPSBuilder()
    >>> b.add_topic(VELOCITY); b.add_agent("robot", device); ...
    >>> cps = b.network(NetworkModel(...)).physics(UnicycleModel()).build()
    """

    def __init__(self) -> None:
        self._agents: dict[Loc, Agent] = {}
        self._topics: dict[str, Topic] = {}
        self._network: NetworkModel | None = None
        self._physics: PhysicalModel | None = None
        self._physics_check: Callable[[Any], list[Violation]] | None = None
        self._legacy: set[Loc] = set()

    def add_topic(self, *topics: Topic) -> CPSBuilder:
        for t in topics:
            old = self._topics.get(t.name)
            if old is not None and old != t:
                raise SpecError(f"topic {t.name!r} declared twice with payload types "
                                f"{old.payload_type.__name__} and {t.payload_type.__name__}",
                                field="topic", allowed="one payload type per topic name")
            self._topics[t.name] = t
        return self

    def add_agent(self, loc: Loc, agent: Agent, *, legacy: bool = False) -> CPSBuilder:
        """Run ``agent`` at ``loc``. ``legacy=True`` (software agents only) selects the 2015
        single-send semantics ``possibleDeqSendOncePair`` the train example was proved against."""
        if legacy:
            if not isinstance(agent, SoftwareAgent):
                raise SpecError(f"legacy semantics is for software agents; {loc!r} is a "
                                f"{type(agent).__name__}", field="legacy",
                                allowed="False for devices and external agents")
            self._legacy.add(loc)
        if loc in self._agents:
            raise SpecError(f"location {loc!r} already has an agent", field="loc",
                            allowed="each location once")
        if not isinstance(agent, SoftwareAgent | DeviceAgent | ExternalAgent):
            raise SpecError(f"agent at {loc!r} is a {type(agent).__name__}", field="agent",
                            allowed="SoftwareAgent, DeviceAgent or ExternalAgent")
        self._agents[loc] = agent
        return self

    def add_agents(self, agents: Iterable[tuple[Loc, Agent]]) -> CPSBuilder:
        for loc, a in agents:
            self.add_agent(loc, a)
        return self

    def network(self, network: NetworkModel) -> CPSBuilder:
        self._network = network
        return self

    def physics(self, model: PhysicalModel,
                check: Callable[[Any], list[Violation]] | None = None) -> CPSBuilder:
        """The physical model, and optionally a checker of its constraints on an evolution."""
        if not isinstance(model, PhysicalModel):
            raise SpecError(f"{type(model).__name__} is not a PhysicalModel", field="physics",
                            allowed="an object with initial_signals() and assemble(signals)")
        self._physics = model
        self._physics_check = check
        return self

    def build(self) -> CPS:
        """Validate and return the CPS. Raises :class:`SpecError` naming the agent/topic when a
        topic is undeclared, has no writer or no reader, a device drives an unknown signal, or an
        external send is not after ``minGap``."""
        if self._network is None:
            raise SpecError("no network model declared", field="network",
                            allowed="CPSBuilder.network(NetworkModel(...))")
        if not self._agents:
            raise SpecError("no agents declared", field="agents", allowed="at least one location")
        writers: dict[str, list[Loc]] = {n: [] for n in self._topics}
        readers: dict[str, list[Loc]] = {n: [] for n in self._topics}
        for loc, a in self._agents.items():
            for role, topics, table in (("subscribes to", a.subscribes, readers),
                                        ("publishes", a.publishes, writers)):
                for t in topics:
                    if self._topics.get(t.name) != t:
                        raise SpecError(f"agent {loc!r} {role} undeclared topic {t.name!r}",
                                        field=f"{loc}.topics",
                                        allowed=", ".join(self._topics) or "no topics declared")
                    table[t.name].append(loc)
        for name in self._topics:
            if not writers[name]:
                raise SpecError(f"topic {name!r} has no writer", field=f"topic {name}",
                                allowed="some agent publishing it")
            if not readers[name]:
                raise SpecError(f"topic {name!r} has no reader", field=f"topic {name}",
                                allowed="some agent subscribing to it")
        gap = self._network.min_gap
        model_signals = set(self._physics.initial_signals()) if self._physics else set()
        for loc, a in self._agents.items():
            if isinstance(a, ExternalAgent):
                for i, s in enumerate(a.sends):
                    if s.window.lo <= gap:
                        raise SpecError(f"external agent {loc!r} send {i} may happen at "
                                        f"{s.window.lo}, not after minGap = {gap}",
                                        field=f"{loc}.sends[{i}]", allowed=f"times > {gap}")
            if isinstance(a, DeviceAgent):
                if a.emission is not None and not isinstance(a.emission, SensorEmission):
                    raise SpecError(f"device {loc!r}: emission is a {type(a.emission).__name__}",
                                    field=f"{loc}.emission",
                                    allowed="a SensorEmission (an object with next_send)")
                if a.emission is not None and not a.publishes:
                    raise SpecError(f"device {loc!r} has an emission model but publishes nothing",
                                    field=f"{loc}.emission", allowed="publishes=(topic, ...)")
                for dev_sig, model_sig in a.drives.items():
                    if model_sig not in model_signals:
                        raise SpecError(f"device {loc!r} drives {dev_sig!r} as model signal "
                                        f"{model_sig!r}, which the physical model lacks",
                                        field=f"{loc}.drives",
                                        allowed=", ".join(sorted(model_signals)) or "none")
        return CPS(self._agents, self._topics, self._network, self._physics, self._physics_check,
                   frozenset(self._legacy))
