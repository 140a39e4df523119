"""Certificate JSON → :class:`PageData` and drawable boxes (``docs/certificate-format.md``).

The page is built from the certificate *as serialised*, so a saved ``certificate.json`` renders the
same page as the live object. Exact numbers are read from the certificate's exact fields
(``"p/q"`` strings), never from its outward-rounded decimal copies; nothing is recomputed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

from roscert._checks import parse_rational
from roscert.errors import InputError
from roscert.report._model import (
    CampaignSummary,
    Interval,
    NumberRow,
    PageData,
    Picture,
    PlotBox,
    Spread,
    Table,
)

ICREATE_SCHEMA = "roscert.icreate-certificate/1"
TRAIN_SCHEMA = "roscert.train-certificate/2"
TRAIN_SCHEMA_V1 = "roscert.train-certificate/1"   # read the same way: /2 only added/renamed fields
SCHEMAS = (ICREATE_SCHEMA, TRAIN_SCHEMA, TRAIN_SCHEMA_V1)
"""The certificate schemas this report reads (name/major version)."""

_COORD = {"x": "x", "y": "y", "theta": "θ", "xp": "X'", "yp": "Y'", "phi": "φ"}
_WORLD = ("x", "y", "theta")
_TARGET = ("xp", "yp", "phi")


def _get(data: Mapping[str, Any], key: str, where: str) -> Any:
    if not isinstance(data, Mapping) or key not in data:
        raise InputError(f"certificate has no {where}{key!r}", field=f"{where}{key}",
                         allowed=f"a certificate of schema {', '.join(SCHEMAS)}")
    return data[key]


def _q(value: Any, field: str) -> Fraction:
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise InputError(f"{field} must be an exact rational string, got {value!r}", field=field,
                         allowed="'p/q' string or integer")
    if isinstance(value, int):
        return Fraction(value)
    # parse_rational refuses a huge decimal exponent before Fraction() would evaluate it
    return parse_rational(value, field, "'p/q' string or integer")


def _pair(value: Any, field: str) -> tuple[Fraction, Fraction]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise InputError(f"{field} must be [lo, hi], got {value!r}", field=field,
                         allowed="a pair of 'p/q' strings")
    return _q(value[0], f"{field}[0]"), _q(value[1], f"{field}[1]")


def _iv(value: Any, field: str) -> Interval:
    lo, hi = _pair(value, field)
    try:
        return Interval(lo, hi)
    except InputError as exc:
        raise InputError(f"{field}: {exc}", field=field, allowed="[lo, hi] with lo <= hi") from exc


def _exactish(value: Any) -> Any:
    """A parameter value for display: rational strings become ``Fraction`` (shown exactly with a
    decimal beside), mappings and lists element-wise, anything else unchanged."""
    if isinstance(value, str):
        try:
            return parse_rational(value, "value", "a rational")
        except InputError:
            return value
    if isinstance(value, Mapping):
        return {k: _exactish(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_exactish(v) for v in value]
    return value


def _box_rows(box: Mapping[str, Any], name: str, label: str, source: str,
              where: str) -> list[NumberRow]:
    exact = _get(box, "exact", where)
    instant = str(_get(box, "instant", where))
    time = _iv(box["time"], f"{where}time") if "time" in box else None
    rows = []
    for frame, keys in (("world", _WORLD), ("target", _TARGET)):
        coords = tuple((_COORD[k], _iv(exact[k], f"{where}exact.{k}")) for k in keys
                       if k in exact)
        if coords:
            rows.append(NumberRow(name=name, instant=instant, label=label, coords=coords,
                                  frame=frame, source=source, time=time))
    return rows


def _target(data: Mapping[str, Any]) -> tuple[Fraction, Fraction]:
    return _pair(_get(data, "target", ""), "target")


def plot_boxes_from_certificate(data: Mapping[str, Any], *, frame: str = "target"
                                ) -> tuple[list[PlotBox], PlotBox | None, tuple[Fraction, Fraction]]:
    """From an iCreate certificate: the boxes to draw (the proved box at rest and at ``mt3``,
    with the certificate's label), the paper's box (label ``paper``) and the target — ready for
    :func:`roscert.report.trajectory_png` (``frame="target"`` draws the X'/Y' boxes rotated,
    ``"world"`` the x/y boxes)."""
    if _get(data, "schema", "") != ICREATE_SCHEMA:
        raise InputError(f"boxes are drawn from {ICREATE_SCHEMA} certificates, got "
                         f"{data.get('schema')!r}", field="schema", allowed=ICREATE_SCHEMA)
    if frame not in ("world", "target"):
        raise InputError(f"frame must be 'world' or 'target', got {frame!r}", field="frame",
                         allowed="'world' or 'target'")
    target = _target(data)
    label = str(_get(data, "label", ""))
    keys = ("xp", "yp") if frame == "target" else ("x", "y")

    def box(key: str, lab: str, name: str, source: str) -> PlotBox:
        b = _get(data, key, "")
        exact = _get(b, "exact", f"{key}.")
        u, v = (_iv(exact[k], f"{key}.exact.{k}") for k in keys)
        return PlotBox(u, v, instant=str(b["instant"]), label=lab, frame=frame,  # type: ignore[arg-type]
                       target=target if frame == "target" else None, name=name, source=source)

    boxes = [box("final_box", label, "final pose at rest", "roscert verify"),
             box("mt3_box", label, "pose at mt3", "roscert verify")]
    paper = (box("paper_box", "paper", "paper's box", "paper §2.5")
             if "paper_box" in data else None)
    return boxes, paper, target


def _icreate_page(data: Mapping[str, Any], pictures: Sequence[Picture],
                  campaigns: Sequence[CampaignSummary], notes: Sequence[str]) -> PageData:
    label = str(_get(data, "label", ""))
    tx, ty = _target(data)
    rows = _box_rows(_get(data, "final_box", ""), "final pose at rest", label, "roscert verify",
                     "final_box.")
    rows += _box_rows(_get(data, "mt3_box", ""), "pose at mt3 (last stop received)", label,
                      "roscert verify", "mt3_box.")
    for k, b in sorted(data.get("event_boxes", {}).items()):
        if k != "mt3":  # mt3 is shown above
            rows += _box_rows(b, f"pose at {k}", label, "roscert verify", f"event_boxes.{k}.")
    if "paper_box" in data:
        rows += _box_rows(data["paper_box"], "paper's box", "paper", "paper §2.5 closed forms",
                          "paper_box.")
    tables = []
    cmds = data.get("commands", [])
    if cmds:
        tables.append(Table("The program's exact commands (robotPureProgam)",
                            ("#", "delay (s)", "linear (m/s)", "angular (rad/s)", "ε_v (m/s)",
                             "ε_ω (rad/s)"),
                            tuple((i, _q(c["delay"], f"commands[{i}].delay"),
                                   _q(c["linear"], f"commands[{i}].linear"),
                                   _q(c["angular"], f"commands[{i}].angular"),
                                   _q(c["eps"][0], f"commands[{i}].eps"),
                                   _q(c["eps"][1], f"commands[{i}].eps"))
                                  for i, c in enumerate(cmds))))
    rt = data.get("receive_times")
    if rt:
        tables.append(Table(f"When the robot may receive each command (s after {rt['origin']})",
                            ("#", "earliest", "latest"),
                            tuple((i, *_pair(iv, f"receive_times.intervals[{i}]"))
                                  for i, iv in enumerate(rt["intervals"]))))
    proof = data.get("proof")
    if proof:
        tables.append(Table("Proof", ("method", "pieces integrated", "refinement slack (m)"),
                            ((proof.get("method", ""), proof.get("pieces", ""),
                              _q(proof["refinement_slack_m"], "proof.refinement_slack_m")
                              if "refinement_slack_m" in proof else ""),)))
    w = data.get("witness")
    page_notes = list(notes)
    if w is None:
        page_notes.append("No witness execution is attached: the specs might admit no execution "
                          "at all (no conflict is proved either), so the boxes are unknown until "
                          "one is found.")
    else:
        viol = "; ".join(f"{k}: {', '.join(v)}" for k, v in w.get("violations", {}).items())
        tables.append(Table("Witness execution (non-vacuity)", ("source", "passed every check",
                                                                 "violations"),
                            ((w.get("source", ""), "yes" if w.get("ok") else "NO", viol or "none"),)))
    page_notes.append("The paper's box (cited) is stated at mt3, the receipt of the last stop "
                      "command, not at rest: the robot may still move for up to reacTime after "
                      "mt3. The final-pose claim is the box at rest.")
    return PageData(
        title=f"iCreate {data.get('cps', 'icreateMoveToLoc')}: go to ({tx}, {ty})",
        label=label,
        property=("For every behaviour the specs allow (HwAgent, SwSemantics, the network's "
                  "accDelDelay), the robot's pose at rest lies in the final box, and its pose at "
                  "each receive instant mt1–mt3 lies in that instant's box (world frame x, y, θ and "
                  "the target frame X', Y', φ of spec §2.5)."),
        program_name=f"{data.get('cps', 'icreateMoveToLoc')} robot program (robotPureProgam)",
        program_sha256=_get(data, "program_sha256", ""),
        params_sha256=data.get("params_sha256"),
        params={k: _exactish(v) for k, v in _get(data, "params", "").items()},
        assumptions=[str(a) for a in data.get("assumptions", [])],
        numbers=rows, versions=dict(data.get("versions", {})),
        seconds=data.get("seconds"), pictures=tuple(pictures), campaigns=tuple(campaigns),
        notes=tuple(page_notes), created=data.get("created"), certificate=data,
        tables=tuple(tables))


def _train_page(data: Mapping[str, Any], pictures: Sequence[Picture],
                campaigns: Sequence[CampaignSummary], notes: Sequence[str]) -> PageData:
    verdict = str(_get(data, "verdict", ""))
    reach = _get(data, "reachability", "")
    reach_label = str(_get(reach, "label", "reachability."))
    rows: list[NumberRow] = []
    sup = reach.get("sup_abs_pos")
    bound = reach.get("TrainSafe_bound")
    if sup is not None:
        s = _q(sup, "reachability.sup_abs_pos")
        rows.append(NumberRow("reachable centre positions (sup |posX|"
                              + (", attained)" if reach.get("attained") else ", not attained)"),
                              "every t", reach_label, (("posX", Interval(-s, s)),),
                              source="roscert verify (exact reachability)"))
    tables = [Table("Reachability", ("quantity", "value"), tuple(
        (k, _exactish(v) if isinstance(v, str) else ("—" if v is None else v))
        for k, v in reach.items() if k != "stages"))]
    if reach.get("stages"):
        tables.append(Table("Alert chain delays (s)", ("stage", "interval"),
                            tuple(reach["stages"].items())))
    inv = data.get("invariant")
    if inv:
        tables.append(Table("Inductive invariant (SMT)", ("quantity", "value"), tuple(
            (k, ", ".join(v) if isinstance(v, list) else ("—" if v is None else v))
            for k, v in inv.items())))
    w = data.get("witness")
    page_notes = list(notes)
    if w is not None:
        if w.get("label") == "checked":
            rows.append(NumberRow("witness run: centre positions seen", "the run", "checked",
                                  (("posX", Interval(_q(w["min_pos"], "witness.min_pos"),
                                                     _q(w["max_pos"], "witness.max_pos"))),),
                                  source="roscert.sim, CPS.check passed"))
        else:
            page_notes.append("The witness run failed its checks: without a passing witness the "
                              "specs may admit no moving train, and the proof says nothing.")
    ce = data.get("counterexample")
    if ce is not None:
        rows.append(NumberRow(f"counterexample run ({ce.get('events')} events, shrunk in "
                              f"{ce.get('shrink_steps')} steps)", "the run",
                              str(ce.get("label", "checked")),
                              (("posX", Interval(_q(ce["min_pos"], "counterexample.min_pos"),
                                                 _q(ce["max_pos"], "counterexample.max_pos"))),),
                              source="roscert.sim, CPS.check passed"))
    camps = list(campaigns)
    c = data.get("campaign")
    if c is not None:
        spreads: tuple[Spread, ...] = ()
        if c.get("max_abs_pos") not in (None, "None"):
            m = _q(c["max_abs_pos"], "campaign.max_abs_pos")
            ref = _q(sup, "reachability.sup_abs_pos") if sup is not None else None
            spreads = (Spread("max |posX| over the runs", Interval(m, m),
                              proved=Interval(ref, ref) if ref is not None else None,
                              proved_label=reach_label),)
        camps.append(CampaignSummary(int(c["runs"]), str(c.get("strategy", "")), spreads,
                                     violations=int(c.get("violations", 0))))
    secs = data.get("seconds", {})
    total = sum((_q(v, f"seconds.{k}") if isinstance(v, str) else Fraction(v)
                 for k, v in secs.items()), Fraction(0)) if secs else None
    if secs:
        tables.append(Table("Time per phase (s)", ("phase", "seconds"),
                            tuple((k, v) for k, v in secs.items())))
    assumptions = data.get("assumptions", {})
    return PageData(
        title="Train (ROSCoq train.v): TrainSafe",
        label=verdict,
        property=(f"TrainSafe: |posX(t)| ≤ {bound} for every time t, for every behaviour the "
                  "specs allow (ProximitySensor, SlowMotorQ, the controller timing, δ < netDelay)."
                  if bound is not None else "TrainSafe"),
        program_name="train controller (SwControllerProgram)",
        program_sha256=data.get("program_sha256"),
        params_sha256=data.get("params_sha256"),
        params={k: _exactish(v) for k, v in _get(data, "params", "").items()},
        assumptions=[f"{k}: {v}" for k, v in assumptions.items()]
        if isinstance(assumptions, Mapping) else [str(a) for a in assumptions],
        numbers=rows, versions=dict(data.get("versions", {})),
        seconds=total, pictures=tuple(pictures), campaigns=tuple(camps), notes=tuple(page_notes),
        created=data.get("created"), certificate=data, tables=tuple(tables))


def page_from_certificate(data: Mapping[str, Any], *, pictures: Sequence[Picture] = (),
                          campaigns: Sequence[CampaignSummary] = (),
                          notes: Sequence[str] = ()) -> PageData:
    """The certificate page of a certificate JSON object (one of :data:`SCHEMAS`), with extra
    ``pictures`` (plots, sequence diagrams), ``campaigns`` and ``notes``. Every number keeps the
    label the certificate gives its claim; the paper's box is marked as cited."""
    schema = _get(data, "schema", "")
    if schema == ICREATE_SCHEMA:
        return _icreate_page(data, pictures, campaigns, notes)
    if schema in (TRAIN_SCHEMA, TRAIN_SCHEMA_V1):
        return _train_page(data, pictures, campaigns, notes)
    raise InputError(f"unknown certificate schema {schema!r}", field="schema",
                     allowed=", ".join(SCHEMAS))


def campaign_from_extremes(data: Mapping[str, Any], extremes: Mapping[str, Any], *, runs: int,
                           plant: str, instant: str = "rest", violations: int = 0,
                           seed: int | None = None) -> CampaignSummary:
    """A campaign summary comparing a campaign's observed extremes with an iCreate certificate's
    box at ``instant`` (``"rest"`` → ``final_box``, ``"mt3"`` → ``mt3_box``).

    ``extremes`` maps coordinate (``x``, ``y``, ``theta``, ``xp``, ``yp``, ``phi``) → ``(min, max)``
    observed (floats are fine), e.g. ``AdversaryResult.extremes[instant]`` of
    ``roscert.robots.icreate``. Per coordinate the tightness is proved width / observed width
    (a display ratio, ≥ 1 when both are right; nothing is bounded here)."""
    key = {"rest": "final_box", "mt3": "mt3_box"}.get(instant)
    if key is None:
        raise InputError(f"instant must be 'rest' or 'mt3', got {instant!r}", field="instant",
                         allowed="'rest' or 'mt3'")
    box = _get(data, key, "")
    exact = _get(box, "exact", f"{key}.")
    label = str(_get(data, "label", ""))
    spreads = []
    for c, (lo, hi) in extremes.items():
        if c not in exact:
            raise InputError(f"coordinate {c!r} is not in the certificate's {key}",
                             field=f"extremes.{c}", allowed=", ".join(exact))
        observed = Interval(lo, hi)
        proved = _iv(exact[c], f"{key}.exact.{c}")
        width = float(hi) - float(lo)
        ratio = float(proved.hi - proved.lo) / width if width > 0 else None  # type: ignore[operator]
        spreads.append(Spread(f"{_COORD.get(c, c)} at {instant}", observed, proved, ratio,
                              proved_label=label))
    return CampaignSummary(runs, plant, tuple(spreads), violations=violations, seed=seed)
