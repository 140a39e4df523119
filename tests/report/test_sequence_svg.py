import xml.etree.ElementTree as ET
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import (
    Event,
    EventKind,
    EventRef,
    Topic,
    Trace,
    Violation,
    mk_delayed_mesg,
    mk_imm_mesg,
)
from roscert.report import sequence_svg

SVG = "{http://www.w3.org/2000/svg}"
TARGET = Topic("targetpos", Cart2D)
VEL = Topic("icreate_cmd_vel", Polar2D)
F = Fraction


def icreate_trace() -> Trace:
    """The iCreate run of spec §2.5 with the §2.4 commands for target (1, 1): the external send,
    the controller's receive and four sends, the robot's four receives."""
    tgt = Cart2D(F(1), F(1))
    ev = [Event("EXTERNALCMD", 0, F(1, 10), EventKind.SEND, mk_imm_mesg(TARGET, tgt), start_index=0),
          Event("SWNODE", 0, F(3, 25), EventKind.RECEIVE, mk_imm_mesg(TARGET, tgt),
                cause=EventRef("EXTERNALCMD", 0))]
    cmds = [(F(0), Polar2D(F(0), F(1, 2))), (F(1571, 1000), Polar2D(F(0), F(0))),
            (F(1), Polar2D(F(1, 10), F(0))), (F(7071, 500), Polar2D(F(0), F(0)))]
    t = F(13, 100)
    for i, (d, c) in enumerate(cmds):
        t += d
        m = mk_delayed_mesg(VEL, c, d)
        ev.append(Event("SWNODE", i + 1, t, EventKind.SEND, m, start_index=i,
                        cause=EventRef("SWNODE", 0)))
        ev.append(Event("MOVABLEBASE", i, t + F(1, 50), EventKind.RECEIVE, m,
                        cause=EventRef("SWNODE", i + 1)))
    return Trace(ev)


def by_class(root: ET.Element, cls: str) -> list[ET.Element]:
    return [e for e in root.iter() if cls in e.get("class", "").split()]


def test_one_lifeline_per_location_and_one_arrow_per_delivery() -> None:
    tr = icreate_trace()
    root = ET.fromstring(sequence_svg(tr, title="moveToLoc"))
    assert root.tag == f"{SVG}svg"
    lifelines = by_class(root, "lifeline")
    assert sorted(e.get("data-loc") for e in lifelines) == ["EXTERNALCMD", "MOVABLEBASE", "SWNODE"]
    matched = [e for e in tr if e.is_receive and e.cause is not None
               and (s := tr.get(e.cause)) is not None and s.is_send]
    assert len(matched) == 5
    assert len(by_class(root, "msg")) == 5
    assert len(by_class(root, "event")) == len(tr) == 10
    assert by_class(root, "stub") == []


def test_arrow_runs_from_sender_to_receiver_at_scaled_exact_times() -> None:
    root = ET.fromstring(sequence_svg(icreate_trace()))
    lanes = {e.get("data-loc"): float(e.get("x1", "nan")) for e in by_class(root, "lifeline")}
    events = {e.get("data-ref"): float(e.get("cy", "nan")) for e in by_class(root, "event")}
    # linear scale: y difference proportional to the time difference
    y0, y1 = events["SWNODE#1"], events["SWNODE#4"]
    ya, yb = events["SWNODE#2"], events["SWNODE#3"]
    t0, t1, ta, tb = F(13, 100), F(13, 100) + F(1571, 1000) + 1 + F(7071, 500), \
        F(13, 100) + F(1571, 1000), F(13, 100) + F(1571, 1000) + 1
    assert (yb - ya) / (y1 - y0) == pytest.approx(float((tb - ta) / (t1 - t0)), rel=1e-3)
    first = by_class(root, "msg")[0]
    assert float(first.get("x1", "nan")) < float(first.get("x2", "nan"))
    assert lanes["EXTERNALCMD"] < lanes["SWNODE"] < lanes["MOVABLEBASE"]
    assert "delay 1/50 s" in "".join(first.itertext())


def test_violation_events_are_highlighted_and_listed() -> None:
    tr = icreate_trace()
    v = Violation("eventSpacing", (EventRef("MOVABLEBASE", 1), EventRef("MOVABLEBASE", 2)),
                  "gap < minGap & <b>bad</b>")
    text = sequence_svg(tr, violations=[v])
    root = ET.fromstring(text)
    flagged = {e.get("data-ref") for e in by_class(root, "event") if "violation" in e.get("class", "")}
    assert flagged == {"MOVABLEBASE#1", "MOVABLEBASE#2"}
    assert len([e for e in by_class(root, "msg") if "violation" in e.get("class", "")]) == 2
    legend = [("".join(e.itertext())) for e in root.iter(f"{SVG}text")
              if "violation" in e.get("class", "")]
    assert any("gap < minGap & <b>bad</b>" in s for s in legend)
    assert "<b>bad</b>" not in text  # escaped, not markup


def test_unmatched_sends_and_receives_are_stubs_not_arrows() -> None:
    m = mk_imm_mesg(TARGET, Cart2D(1, 2))
    tr = Trace([Event("ext", 0, F(1), EventKind.SEND, m, start_index=0),
                Event("sw", 0, F(2), EventKind.RECEIVE, m, cause=EventRef("gone", 0))])
    root = ET.fromstring(sequence_svg(tr, locations=["sw", "ext", "idle"]))
    assert [e.get("data-loc") for e in by_class(root, "lifeline")] == ["sw", "ext", "idle"]
    assert by_class(root, "msg") == []
    assert len(by_class(root, "stub")) == 2


def test_empty_trace_is_valid_svg() -> None:
    root = ET.fromstring(sequence_svg(Trace(), locations=["a"]))
    assert len(by_class(root, "lifeline")) == 1


def test_bad_arguments_name_the_field() -> None:
    with pytest.raises(InputError, match="payload_chars"):
        sequence_svg(icreate_trace(), payload_chars=1)
    with pytest.raises(InputError, match="max_height"):
        sequence_svg(icreate_trace(), max_height=10)


TEXT = Topic("chatter", str)


@settings(max_examples=40, deadline=None)
@given(payloads=st.lists(st.text(max_size=40), min_size=1, max_size=4),
       loc=st.text(min_size=1, max_size=12))
def test_any_payload_and_location_text_gives_valid_xml(payloads: list[str], loc: str) -> None:
    if loc == "ctl":
        loc = "ctl2"
    evs = []
    for i, p in enumerate(payloads):
        m = mk_imm_mesg(TEXT, p)
        evs.append(Event(loc, i, F(2 * i + 1), EventKind.SEND, m, start_index=0))
        evs.append(Event("ctl", i, F(2 * i + 2), EventKind.RECEIVE, m, cause=EventRef(loc, i)))
    tr = Trace(evs)
    root = ET.fromstring(sequence_svg(tr, title=loc))
    assert len(by_class(root, "msg")) == len(payloads)
    assert len(by_class(root, "lifeline")) == 2
    tips = "".join("".join(e.itertext()) for e in by_class(root, "msg"))
    for p in payloads:
        clean = "".join(c if xml_char(c) else "\ufffd" for c in p)
        clean = clean.replace("\r\n", "\n").replace("\r", "\n")  # XML normalises line ends
        assert clean[:20] in tips


def xml_char(c: str) -> bool:
    """The XML 1.0 ``Char`` production."""
    o = ord(c)
    return c in "\t\n\r" or 0x20 <= o <= 0xD7FF or 0xE000 <= o <= 0xFFFD or o >= 0x10000


def labels(root: ET.Element) -> list[str]:
    """The visible arrow labels (text drawn beside a message arrow), top to bottom."""
    return ["".join(e.itertext()) for e in root.iter(f"{SVG}text")
            if e.get("paint-order") == "stroke"]


def test_velocity_commands_are_labelled_in_ros_words() -> None:
    root = ET.fromstring(sequence_svg(icreate_trace()))
    shown = labels(root)
    # Polar2D's rad/theta (ROSCoq's names) read as radians to a ROS user: linear/angular with units
    assert shown == ["targetpos: x=1 m, y=1 m",
                     "icreate_cmd_vel: linear=0 m/s, angular=0.5 rad/s",
                     "icreate_cmd_vel: linear=0 m/s, angular=0 rad/s",
                     "icreate_cmd_vel: linear=0.1 m/s, angular=0 rad/s",
                     "icreate_cmd_vel: linear=0 m/s, angular=0 rad/s"]
    text = sequence_svg(icreate_trace())
    assert "rad=" not in text and "theta=" not in text
    # the full label fits between two neighbouring lifelines (about 6.1 px a character)
    lanes = sorted(float(e.get("x1", "nan")) for e in by_class(root, "lifeline"))
    assert max(len(s) for s in shown) * 6.1 < lanes[1] - lanes[0]


def test_payload_numbers_without_a_short_decimal_stay_exact() -> None:
    m = mk_imm_mesg(VEL, Polar2D(F(1, 3), F(-1, 8)))
    tr = Trace([Event("ctl", 0, F(1), EventKind.SEND, m, start_index=0),
                Event("base", 0, F(2), EventKind.RECEIVE, m, cause=EventRef("ctl", 0))])
    assert labels(ET.fromstring(sequence_svg(tr))) == [
        "icreate_cmd_vel: linear=1/3 m/s, angular=-0.125 rad/s"]
