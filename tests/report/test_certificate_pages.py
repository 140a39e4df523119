import copy
import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from roscert.errors import InputError
from roscert.report import (
    Interval,
    campaign_from_extremes,
    page_from_certificate,
    plot_boxes_from_certificate,
    render_html,
    write_report,
)

F = Fraction


def box(instant: str, xp: tuple[str, str], time: tuple[str, str] | None = ("2088/125", "8417/500")
        ) -> dict[str, Any]:
    exact = {"x": ["3/4", "6/5"], "y": ["3/4", "6/5"], "theta": ["1/2", "1"], "xp": list(xp),
             "yp": ["-1/4", "1/4"], "phi": ["-3/10", "3/10"]}
    out: dict[str, Any] = {"instant": instant, "exact": exact,
                           **{k: ["0", "0"] for k in exact}}  # decimal copies are not read
    if time is not None:
        out["time"] = list(time)
    return out


ICREATE: dict[str, Any] = {
    "schema": "roscert.icreate-certificate/1", "cps": "icreateMoveToLoc", "target": ["1", "1"],
    "label": "proved", "program_sha256": "ab" * 32, "params_sha256": "cd" * 32,
    "params": {"rotspeed": "1/2", "motor_prec": {"kind": "affine", "lin_per_lin": "1/50"},
               "<script>": "x"},
    "assumptions": ["motorPrec0", "delayLargeEnough"],
    "commands": [{"delay": "0", "linear": "0", "angular": "1/2", "eps": ["13/10000", "1/100"]},
                 {"delay": "1571/1000", "linear": "0", "angular": "0", "eps": ["0", "0"]}],
    "receive_times": {"origin": "T0", "intervals": [["0", "21/1000"], ["781/500", "199/125"]]},
    "final_box": box("rest", ("69/50", "29/20")),
    "mt3_box": box("mt3", ("67/50", "143/100"), ("2088/125", "8367/500")),
    "event_boxes": {"mt1": box("mt1", ("-1/500", "1/500")), "mt3": box("mt3", ("67/50", "143/100"))},
    "paper_box": {**box("mt3", ("32/25", "29/20"), None), "label": "paper (…)"},
    "proof": {"method": "unicycle-tube-integration", "pieces": 409,
              "refinement_slack_m": "1/1000000"},
    "witness": {"source": "roscert.sim nominal plant", "ok": True, "violations": {}},
    "seconds": 0.35,
}

TRAIN: dict[str, Any] = {
    "schema": "roscert.train-certificate/1", "robot": "train",
    "params": {"boundary": "100", "speed": "1", "controller_timing": "legacy"},
    "verdict": "proved",
    "assumptions": {"motor_policy": "spacing", "network": "0 < delta < 1"},
    "reachability": {"label": "proved", "command_latency": "(0, 7/2)",
                     "stages": {"sensor": "(0, 1)"}, "sup_abs_pos": "173/2", "attained": False,
                     "min_clearance_to_wall": "23/2", "TrainSafe_bound": "95", "TrainSafe": True},
    "invariant": {"obligations": 49, "z3_all_unsat": True, "cvc5_all_unsat": True,
                  "solvers": ["cvc5 1.4.2", "z3 5.5.0"], "not_unsat": []},
    "seconds": {"reachability": "0.0004", "smt_z3": "0.1874"},
    "witness": {"label": "checked", "events": 48, "max_pos": "84", "min_pos": "-84"},
    "campaign": {"label": "tested", "strategy": "adversarial", "runs": 3, "violations": 0,
                 "max_abs_pos": "86"},
}


def test_icreate_page_shows_every_box_with_its_instant_and_label() -> None:
    page = page_from_certificate(ICREATE)
    assert page.label == "proved"
    by = {(r.name, r.frame): r for r in page.numbers}
    rest = by[("final pose at rest", "target")]
    assert rest.instant == "rest" and rest.label == "proved"
    assert dict(rest.coords)["X'"].lo == F(69, 50)  # from the exact field, not the decimal copy
    assert rest.time is not None and rest.time.hi == F(8417, 500)
    assert by[("paper's box", "target")].label == "paper"
    assert ("pose at mt1", "world") in by
    assert sum(1 for r in page.numbers if r.instant == "mt3") == 4  # mt3 world+target, paper x2
    html = render_html(page)
    assert "§ PAPER (cited)" in html and "✔ PROVED" in html
    assert "ab" * 32 in html and "cd" * 32 in html
    assert "&lt;script&gt;" in html and "<script" not in html
    assert "1571/1000" in html  # the program's exact delay
    assert "not at rest" in html


def test_vacuous_icreate_certificate_says_so() -> None:
    d = copy.deepcopy(ICREATE)
    d["label"], d["witness"] = "vacuous", None
    page = page_from_certificate(d)
    assert {r.label for r in page.numbers} == {"vacuous", "paper"}
    assert any("No witness" in n for n in page.notes)
    assert "∅ VACUOUS" in render_html(page)


def test_train_page_numbers_campaign_and_missing_hash() -> None:
    page = page_from_certificate(TRAIN)
    assert page.label == "proved" and page.program_sha256 is None
    (reach, witness) = page.numbers
    assert reach.label == "proved" and dict(reach.coords)["posX"].hi == F(173, 2)
    assert witness.label == "checked"
    (camp,) = page.campaigns
    assert camp.runs == 3 and camp.label == "tested"
    assert page.seconds == F(1878, 10000)
    html = render_html(page)
    assert "not recorded" in html and "≈ TESTED" in html and "✓ CHECKED" in html
    unknown = page_from_certificate({**TRAIN, "verdict": "unknown"})
    assert "? UNKNOWN" in render_html(unknown)


def test_boxes_for_the_trajectory_plot_come_from_exact_fields() -> None:
    boxes, paper, target = plot_boxes_from_certificate(ICREATE)
    assert target == (1, 1)
    assert [(b.instant, b.label, b.frame) for b in boxes] == [("rest", "proved", "target"),
                                                              ("mt3", "proved", "target")]
    assert paper is not None and paper.label == "paper"
    c = 2 ** -0.5
    x0, y0 = boxes[0].corners()[0]  # (X', Y') = (69/50, -1/4) rotated by 45°
    assert x0 == pytest.approx(c * (1.38 + 0.25)) and y0 == pytest.approx(c * (1.38 - 0.25))
    world, _, _ = plot_boxes_from_certificate(ICREATE, frame="world")
    assert world[0].corners()[0] == pytest.approx((0.75, 0.75))


def test_bad_certificates_name_the_field(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="schema"):
        page_from_certificate({"schema": "other/9"})
    bad = copy.deepcopy(ICREATE)
    del bad["final_box"]["exact"]
    with pytest.raises(InputError, match="final_box.exact"):
        page_from_certificate(bad)
    bad = copy.deepcopy(ICREATE)
    bad["final_box"]["exact"]["xp"] = ["1.5e", "2"]
    with pytest.raises(InputError, match="final_box.exact.xp"):
        page_from_certificate(bad)
    with pytest.raises(InputError, match="schema"):
        plot_boxes_from_certificate(TRAIN)
    # the certificate is written verbatim next to the page
    path = write_report(tmp_path, page_from_certificate(ICREATE))
    assert json.loads((path.parent / "certificate.json").read_text()) == ICREATE


def test_campaign_summary_against_the_proved_box() -> None:
    camp = campaign_from_extremes(ICREATE, {"xp": (1.40, 1.43), "yp": (-0.2, 0.2)}, runs=64,
                                  plant="adversarial (bang-bang)")
    assert camp.label == "tested" and camp.runs == 64
    xp, yp = camp.spreads
    assert xp.proved == Interval(F(69, 50), F(29, 20)) and xp.proved_label == "proved"
    assert xp.tightness == pytest.approx((1.45 - 1.38) / 0.03)
    assert yp.tightness == pytest.approx(0.5 / 0.4)
    html = render_html(page_from_certificate(ICREATE, campaigns=[camp]))
    assert "X&#x27; at rest" in html and "2.333" in html
    with pytest.raises(InputError, match="instant"):
        campaign_from_extremes(ICREATE, {}, runs=1, plant="p", instant="mt9")
    with pytest.raises(InputError, match="extremes.q"):
        campaign_from_extremes(ICREATE, {"q": (0, 1)}, runs=1, plant="p")


def test_the_train_emitters_json_renders() -> None:
    from roscert.robots.train import TrainParams, certify

    data = certify(TrainParams(), campaign_runs=0, cross_check=False).to_json()
    page = page_from_certificate(json.loads(json.dumps(data)))  # as read back from a file
    assert page.label == data["verdict"]
    assert any(r.label == data["reachability"]["label"] for r in page.numbers)
    assert "TrainSafe" in render_html(page)
