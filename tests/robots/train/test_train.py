"""The certified train: exact worst case, SMT invariant, witness, campaign, refuted mutants, CLI."""

import hashlib
import json
from fractions import Fraction as Q
from pathlib import Path

import pytest

from roscert.cli import main
from roscert.errors import AssumptionError, InputError
from roscert.robots.train import (
    TrainParams,
    adversarial_search,
    certify,
    find_counterexample,
    load_params,
    params_from_mapping,
    params_sha256,
    run_horizon,
    simulate_run,
    write_counterexample_pictures,
)
from roscert.robots.train import _program as train_program
from roscert.verify import TrainAutomaton, decide, worst_case_excursion

# the 2015 reading (possibleDeqSendOncePair, window procTime = 1/2), whose numbers these tests
# pin; the default reading is spec §3's window (test_default_reading_is_the_spec_window)
P = TrainParams(controller_timing="legacy")


def test_worst_case_excursion_is_exact():
    e = worst_case_excursion(P.safety_model())
    # 82 + speed·(maxDelay + δ + procTime + δ + reactionTime) = 82 + 4.5, never attained
    assert e.sup_pos == Q(173, 2) and not e.attained
    assert e.clearance == Q(23, 2) and not e.collision_possible
    assert e.latency.render() == "(0, 7/2)"


@pytest.mark.parametrize("timing,sup", [("legacy", Q(173, 2)), ("window", Q(87)),
                                        ("swsemantics", Q(86) + Q(5, 6))])
def test_each_controller_reading(timing, sup):
    assert worst_case_excursion(P.with_(controller_timing=timing).safety_model()).sup_pos == sup


def test_invariant_is_proved_by_both_solvers_and_a_wrong_bound_is_not():
    m = P.safety_model()
    qs = TrainAutomaton(m, Q(173, 2)).obligations()
    assert all(decide(q, "z3").proves for q in qs)
    assert all(decide(q, "cvc5").proves for q in qs)
    # a bound below the true supremum must fail the clearance obligations
    bad = TrainAutomaton(m, Q(86)).obligations()
    failing = {q.name for q in bad if not decide(q, "z3").proves}
    assert any(n.startswith("jump:REACT") or n.startswith("clearance") for n in failing)


def test_restart_policy_invariant_not_inductive():
    m = P.with_(motor_policy="restart").safety_model()
    assert worst_case_excursion(m).sup_pos is None
    qs = TrainAutomaton(m, Q(173, 2)).obligations()
    assert {q.name for q in qs if decide(q, "z3").status == "sat"} == {
        "jump:REACT_R->REACT_R", "jump:REACT_L->REACT_L"}


def test_certificate_proved_with_witness_and_campaign():
    c = certify(P, campaign_runs=5)
    assert c.verdict == "proved"
    assert c.witness_ok and c.witness is not None
    assert set(c.witness.sides_reached) == {"left", "right"}
    assert c.campaign is not None and c.campaign.runs == 5 and c.campaign.violations == 0
    assert Q(86) < c.campaign.best.max_abs_pos < Q(173, 2)
    # the label comes from the kernel: a Proved bound with the witness attached
    assert c.proof is not None and c.proof.label == "proved" and c.proof.witness is not None
    assert c.proof.claim.bound == Q(173, 2) and not c.proof.claim.attained
    assert dict(c.proof.claim.properties) == {"TrainSafe": Q(95)}
    assert len(c.proof.claim.solver_tags()) == 2   # z3 and cvc5 both refuted every obligation
    j = c.to_json()
    assert j["reachability"]["label"] == j["invariant"]["label"] == "proved"
    assert j["reachability"]["min_clearance_to_wall"] == "23/2"
    assert j["invariant"]["z3_all_unsat"] and j["invariant"]["cvc5_all_unsat"]
    json.dumps(j)
    # provenance, named as in the iCreate certificate (docs/certificate-format.md)
    assert j["schema"] == "roscert.train-certificate/2"
    assert set(j["versions"]) == {"python-flint", "z3", "cvc5", "numpy", "python"}
    assert j["roscert_version"] and j["created"].endswith("+00:00")
    src = (Path(train_program.__file__)).read_bytes()
    assert j["program_sha256"] == hashlib.sha256(src).hexdigest()
    assert j["params_sha256"] == params_sha256(P) != params_sha256(P.with_(alert_dist=Q(20)))
    assert j["proof"]["bound"] == "173/2" and j["proof"]["strict"]
    assert j["proof"]["properties"] == {"TrainSafe": "95"}


def test_a_train_that_never_moves_is_proved_not_vacuous():
    # initial_vel = 0: the resting run passes CPS.check, so the specs are satisfiable; the
    # bound holds for it (issue 12: vacuous only with a proof that no run exists)
    c = certify(P.with_(initial_vel=Q(0)), campaign_runs=0)
    assert c.verdict == "proved" and c.witness is not None and c.witness.events == 0
    assert c.witness.check().ok and c.proof is not None and c.proof.label == "proved"
    assert not c.to_json()["witness"]["violations"]


def test_spacing_is_proved_with_a_growing_delay_witness():
    # reactionTime < gap between motor receives: midpoint delays break it (alerts < maxDelay
    # apart), but late alerts with delays growing from alert to alert satisfy it: a moving,
    # alerting run passes CPS.check, so the answer is proved, never vacuous
    p = P.with_(motor_policy="spacing")
    assert worst_case_excursion(p.safety_model()).sup_pos == Q(173, 2)
    c = certify(p, campaign_runs=0, cross_check=False)
    assert c.verdict == "proved" and c.witness_ok and c.witness is not None
    assert c.witness.check().ok and set(c.witness.sides_reached) == {"left", "right"}
    motor = [e.time for e in c.witness.execution.trace.at("BASEMOTOR")]
    assert len(motor) >= 4
    assert all(b - a > p.reaction_time for a, b in zip(motor, motor[1:], strict=False))
    # the nominal plant's run breaks the spacing hypothesis (both sides of the reading)
    gaps = simulate_run(p, "nominal").check().violations["agent:BASEMOTOR"]
    assert gaps and all(v.axiom == "reactionTimeGap" for v in gaps)


@pytest.mark.parametrize("plant", ["nominal", "random", "adversarial"])
def test_sim_runs_pass_cps_check_and_stay_inside_the_proved_bound(plant):
    for seed in range(2):
        r = simulate_run(P, plant, seed=seed)
        assert r.check().ok and r.sides_reached == ("right", "left")
        assert r.max_abs_pos < Q(173, 2) and r.horizon == run_horizon(P, 2)


def test_adversarial_search_approaches_the_bound():
    s = adversarial_search(P, 8, seed=1)
    # choices that leave a later event no admissible time are skipped by the search
    assert s.runs + s.infeasible == 8 and s.runs >= 1 and s.violations == 0
    assert s.best.check().ok
    assert Q(864, 10) < s.best.max_abs_pos < Q(173, 2)
    with pytest.raises(InputError, match="visits"):
        run_horizon(P, 40)   # visits would overlap


def test_a_tampered_run_fails_cps_check():
    from roscert.cps import Execution
    from roscert.loe import Event, Trace

    r = simulate_run(P, "nominal")
    evs = [e for e in r.execution.trace if not (e.loc == "BASEMOTOR" and e.index == 0)]
    evs = [Event(e.loc, e.index - (1 if e.loc == "BASEMOTOR" else 0), e.time, e.kind, e.message,
                 e.start_index, e.cause) for e in evs]
    bad = Execution(r.execution.physics, Trace(evs))
    from roscert.robots.train import train_cps

    assert not train_cps(P, horizon=r.horizon).check(bad).ok


def test_mutant_refuted_with_a_shrunk_counterexample(tmp_path):
    mutant = P.with_(alert_dist=Q(4))
    e = worst_case_excursion(mutant.safety_model())
    assert e.clearance == Q(-1, 2) and e.collision_possible
    found = find_counterexample(mutant, shrink_budget=40)
    assert found is not None
    run = found.run
    assert run.collided and run.check().ok
    assert found.steps >= 1 and found.shrink.final_key < found.shrink.initial_key
    # the shrunk schedule replays the same collision
    ex, _ = found.schedule.replay()
    assert ex.trace.by_time() == run.execution.trace.by_time()
    # the unmodified nominal plant does not collide: the kept choices are what matters
    assert not simulate_run(mutant, "nominal", visits=1).collided
    files = write_counterexample_pictures(run, tmp_path)
    assert files[0].read_text().startswith("<") and files[1].read_bytes()[:4] == b"\x89PNG"


def test_params_validation_and_toml(tmp_path):
    with pytest.raises(InputError, match="alert_dist"):
        TrainParams(alert_dist=Q(100))
    with pytest.raises(InputError, match="motor_policy"):
        params_from_mapping({"motor_policy": "sometimes"})
    with pytest.raises(InputError, match="float"):
        params_from_mapping({"speed": 0.5})
    with pytest.raises(InputError, match="unknown parameter"):
        params_from_mapping({"sped": 1})
    f = tmp_path / "p.toml"
    f.write_text('[train]\nproc_time = "1/4"\nalert_dist = 20\n')
    p = load_params(f)
    assert p.proc_time == Q(1, 4) and p.alert_dist == 20
    with pytest.raises(AssumptionError, match="boundary"):
        TrainParams(boundary=Q(8), alert_dist=Q(4), half_width=Q(2)).safety_model()\
            .check_hypotheses()


def test_cli(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("alert_dist = 200\n")
    assert main(["certify", "train", "--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "alert_dist" in err and "allowed" in err and err.count("\n") == 1
    assert main(["certify", "train", "--json", "--campaign", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "proved"
    mutant = tmp_path / "mutant.toml"
    mutant.write_text("alert_dist = 4\n")
    out = tmp_path / "cx"
    assert main(["certify", "train", "--params", str(mutant), "--json", "--out", str(out)]) == 1
    cx = json.loads(capsys.readouterr().out)
    assert cx["verdict"] == "refuted" and cx["counterexample"]["choices"]
    assert sorted(p.name for p in out.iterdir()) == ["train-counterexample.png",
                                                     "train-counterexample.svg"]
    assert main(["simulate", "train", "--runs", "2", "--plant", "random", "--seed", "3",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["runs"]) == 2 and all(not r["collided"] for r in out["runs"])


def test_motor_starts_a_phase_only_for_a_new_command_under_ignore_repeats():
    from roscert.loe import Event, EventKind, mk_imm_mesg
    from roscert.robots.train import MOTOR, SlowMotorQ

    def recv(i, t, v):
        return Event("BASEMOTOR", i, Q(t), EventKind.RECEIVE, mk_imm_mesg(MOTOR, Q(v)))

    evs = [recv(0, 1, -1), recv(1, 2, -1), recv(2, 3, 1)]
    m = SlowMotorQ(Q(1), Q(1), "ignore_repeats")
    assert [m.starts_phase(evs[:k]) for k in (1, 2, 3)] == [True, False, True]
    assert not m.starts_phase([recv(0, 1, 1)])          # a repeat of initialVel
    assert SlowMotorQ(Q(1), Q(1), "restart").starts_phase(evs[:2])
    ph = m.phases_for(Q(1), None, Q(-1), [Q(1)])["velX"]
    assert (ph.target, ph.reaction_time, ph.start.lo) == (-1, 1, 1)
