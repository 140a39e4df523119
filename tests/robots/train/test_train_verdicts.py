"""Issue 12's train cases: every verdict decisive (refuted with a checked run, proved, vacuous
only with a solver proof), no exception, and the readings of the controller's timing."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest

from roscert.robots.train import TrainParams, adversarial_search, certify, simulate_run
from roscert.verify import worst_case_excursion

LEGACY = TrainParams(controller_timing="legacy")


def _refuted(c, goal: str) -> None:
    assert c.verdict == "refuted", c.summary()
    cx = c.counterexample
    assert cx is not None and cx.goal == goal
    assert cx.run.check().ok   # the counterexample passes CPS.check
    if goal == "wall":
        assert cx.run.collided
    else:
        assert cx.run.max_abs_pos > c.params.safe_pos
    j = c.to_json()
    assert j["verdict"] == "refuted" and j["counterexample"]["breaks"] == goal


def test_default_reading_is_the_spec_window_and_proves_87():
    p = TrainParams()
    assert p.controller_timing == "window"
    c = certify(p, campaign_runs=6, cross_check=False)
    assert c.verdict == "proved" and c.excursion is not None and c.excursion.sup_pos == 87
    j = c.to_json()
    assert j["assumptions"]["controller_timing"] == "window"
    assert "t_r < t_s < t_r + 1" in j["assumptions"]["controller_delay_spec"]
    # the campaign runs (no InfeasibleRun any more) and approaches 87 from below
    assert c.campaign is not None and c.campaign.best is not None
    assert Q(869, 10) < c.campaign.best.max_abs_pos < 87 and c.campaign.best.check().ok


@pytest.mark.parametrize("timing,sup", [("legacy", Q(173, 2)), ("window", Q(87)),
                                        ("swsemantics", Q(86) + Q(5, 6))])
def test_every_reading_certifies_without_a_crash(timing, sup):
    c = certify(TrainParams(controller_timing=timing), campaign_runs=3, cross_check=False)
    assert c.verdict == "proved" and c.excursion is not None and c.excursion.sup_pos == sup
    assert c.to_json()["assumptions"]["controller_timing"] == timing


@pytest.mark.parametrize("change,goal", [
    ({"max_delay": Q(1251, 100)}, "wall"),       # sup 98.01 > 98 (legacy reading)
    ({"reaction_time": Q(1251, 100)}, "wall"),
    ({"alert_dist": Q(749, 100)}, "TrainSafe"),  # sup 95.01 > 95
])
def test_just_past_a_threshold_is_refuted_with_a_checked_run(change, goal):
    p = LEGACY.with_(**change)
    assert worst_case_excursion(p.safety_model()).sup_pos in (Q(9801, 100), Q(9501, 100))
    _refuted(certify(p, campaign_runs=0, cross_check=False), goal)


def test_restart_policy_is_refuted():
    c = certify(TrainParams(motor_policy="restart"), campaign_runs=0, cross_check=False)
    _refuted(c, "wall")
    # the counterexample's motor receives keep restarting the window and velX stays +speed
    assert c.counterexample is not None and c.counterexample.run.max_abs_pos > 100


def test_reaction_time_zero_is_vacuous_with_its_reason():
    c = certify(TrainParams(reaction_time=0), campaign_runs=0)
    assert c.verdict == "vacuous" and "continuous speed cannot jump" in c.reason
    assert "SlowMotorQ (reactionTime = 0)" in c.conflicts
    assert {a.solver for a in c.answers} == {"z3", "cvc5"} and all(a.proves for a in c.answers)
    assert "sup |posX|" not in c.summary()     # no bound is printed for a vacuous system
    assert c.to_json()["vacuous"]["conflicting_specs"] == c.conflicts
    # the train at rest has no command to obey: reaction time 0 is then harmless
    assert certify(TrainParams(reaction_time=0, initial_vel=0), campaign_runs=0,
                   cross_check=False).verdict == "proved"


def test_a_controller_that_cannot_answer_in_time_is_vacuous():
    p = TrainParams(controller_timing="swsemantics", proc_time=Q(13))
    c = certify(p, campaign_runs=0)
    assert c.verdict == "vacuous" and "one message at a time" in c.conflicts


def test_proc_time_13_one_message_at_a_time():
    # docs/train.md: the controller answers the first alert before it receives the next, so a
    # slow controller (procTime 13 s) still answers within maxDelay + netDelay: proved 88
    p = LEGACY.with_(proc_time=Q(13))
    c = certify(p, campaign_runs=4, cross_check=False)
    assert c.verdict == "proved" and c.excursion is not None and c.excursion.sup_pos == 88
    assert c.excursion.stages[2].hi == 2 and "one message at a time" in c.excursion.stages[2].spec
    # the simulator's runs obey the same semantics and pass CPS.check
    assert c.campaign is not None and c.campaign.best is not None
    assert c.campaign.best.check().ok and c.campaign.best.max_abs_pos < 88


def test_an_all_infeasible_campaign_is_an_outcome():
    # a legacy window (0, procTime) no wider than minGap leaves the controller no send time:
    # every adversarial run is infeasible, which the campaign reports instead of raising
    p = LEGACY.with_(proc_time=Q(1, 100))
    s = adversarial_search(p, 6)
    assert s.best is None and s.runs == 0 and s.infeasible == 6
    assert s.notes and "procTime" in s.notes[0]
    # and certify proves the conflict instead (vacuous, with the specs named)
    c = certify(p, campaign_runs=6)
    assert c.verdict == "vacuous" and "eventSpacing (minGap)" in c.conflicts
    # under "spacing" the late corners break the motor's spacing: counted as violations, and
    # the growing-delay witness still shows a run, so the bound is proved
    c = certify(TrainParams(motor_policy="spacing"), campaign_runs=4, cross_check=False)
    assert c.verdict == "proved" and c.campaign is not None and c.campaign.violations == 4


def test_witness_plant_names_itself():
    r = simulate_run(TrainParams(motor_policy="spacing"), "nominal")
    assert r.plant == "nominal" and not r.check().ok


def test_one_message_at_a_time_both_sides_on_a_train_run():
    # a checked run with procTime 13 (legacy window (t_r, t_r + 13)); moving the controller's
    # first answer after its next receive (still inside the window, still delivered in time)
    # gives an interleaved run recv, recv, send: CPS.check refuses exactly that
    from dataclasses import replace

    from roscert.cps import Execution
    from roscert.loe import EventRef, Trace
    from roscert.robots.train import train_cps

    p = LEGACY.with_(proc_time=Q(13))

    def candidate(seed):
        run = simulate_run(p, "random", seed=seed, visits=1)
        ctl = list(run.execution.trace.at("SWCONTROLLER"))
        r0, s0, r1 = ctl[0], ctl[1], ctl[2]
        motor = next(e for e in run.execution.trace.at("BASEMOTOR") if e.cause == s0.ref)
        moved = r1.time + p.min_gap               # right after r1, inside r0's window
        room = (moved < r0.time + p.proc_time and moved + p.min_gap <= ctl[3].time
                and 0 < motor.time - moved < p.net_delay)   # still delivered in time
        return room, run, ctl, moved

    room, run, ctl, moved = next(c for c in map(candidate, range(40)) if c[0])
    r0, s0, r1 = ctl[0], ctl[1], ctl[2]
    cps = train_cps(p, horizon=run.horizon)
    assert cps.check(run.execution).ok
    remap = {s0.ref: EventRef("SWCONTROLLER", 2), r1.ref: EventRef("SWCONTROLLER", 1)}
    new_ctl = [r0, replace(r1, index=1), replace(s0, index=2, time=moved)] + [
        replace(e, cause=remap.get(e.cause, e.cause)) for e in ctl[3:]]
    others = [replace(e, cause=remap.get(e.cause, e.cause)) if e.cause is not None else e
              for e in run.execution.trace if e.loc != "SWCONTROLLER"]
    bad = Execution(run.execution.physics, Trace(others + new_ctl))
    rep = cps.check(bad)
    assert not rep.ok
    names = {v.axiom for vs in rep.violations.values() for v in vs}
    assert names == {"possibleDeqSendOncePair"}, rep.violations
    assert any("one message at a time" in v.reason for vs in rep.violations.values() for v in vs)
    # the simulator's side: its controller traces alternate receive, send (every plant)
    for plant in ("nominal", "random", "adversarial"):
        kinds = [e.kind.value for e in simulate_run(p, plant, seed=1).execution.trace
                 .at("SWCONTROLLER")]
        assert kinds == ["receive", "send"] * (len(kinds) // 2)


def test_unknown_reports_its_gap():
    # window reading, alert_dist 7.99: the proof's sup is 95.01 > 95, but one message at a time
    # and minGap keep every run below 95 (true supremum 95.00, not attained): unknown, with the
    # proved bound, the worst run found and the spec where the gap lies
    c = certify(TrainParams(alert_dist=Q(799, 100)), campaign_runs=0, cross_check=False)
    assert c.verdict == "unknown" and c.counterexample is None
    g = c.gap
    assert g["proved_bound"] == "9501/100" and "controller stage" in g["where"]
    assert Q(949, 10) < Q(g["worst_run_max_abs_pos"]) <= 95
    assert "gap" in c.summary() and c.to_json()["gap"] == g
