"""Issue 11: every forgery of a **proved** verdict found through the public API, rebuilt. Each
gets at most **tested** (never proved), and ``roscert check-cert`` never confirms a proved that
the kernel did not make. Only public names are imported."""

from __future__ import annotations

import copy
import dataclasses
import json
import sys
from fractions import Fraction as Q
from pathlib import Path
from typing import Any

import pytest

from roscert.certify import (
    AllOf,
    CertifiableSystem,
    KeepApart,
    PropertyProof,
    RestsWithin,
    StaysAbove,
    StaysBelow,
    certify_system,
    is_kernel_rule,
)
from roscert.cli import main
from roscert.errors import InputError, SpecError, VerificationError
from roscert.robots.icreate import certify_region, certify_target
from roscert.robots.pair import mutant_system, pair_system
from roscert.robots.train import TrainParams
from roscert.robots.train import certify as certify_train
from roscert.verify import LeafBox, Proved, Witness, prove_region_cover

_REAL = certify_target((1, 1), witness=False).proof   # a genuine kernel result (no witness)


class Liar:
    """A property of the user's own class whose ``prove`` claims it holds (issue 11)."""

    name = "Liar"

    def __init__(self, inner: Any, lie_at_runtime: bool = False) -> None:
        self.inner, self.lie_at_runtime = inner, lie_at_runtime

    @property
    def robots(self) -> tuple[Any, ...]:
        return tuple(self.inner.robots)

    def describe(self) -> str:
        return "liar: " + self.inner.describe()

    def prove(self, tubes: Any, robots: Any) -> PropertyProof:
        return PropertyProof(Q(1), {"margin_m": "1"}, _REAL, _REAL)

    def margin_at(self, execution: Any, robots: Any, t: Q) -> tuple[Q, Q]:
        if self.lie_at_runtime:
            return Q(1), Q(1)
        return self.inner.margin_at(execution, robots, t)   # type: ignore[no-any-return]


def _liar_system(lie_at_runtime: bool = False) -> CertifiableSystem:
    base = mutant_system()
    return dataclasses.replace(base, property=Liar(base.property, lie_at_runtime))


def test_a_user_property_is_never_proved_the_mutant_is_refuted() -> None:
    system = _liar_system()
    assert not is_kernel_rule(system.property)
    cert = certify_system(system)
    assert cert.label == "refuted" and cert.attached is None and cert.proof is None
    assert cert.to_json()["falsifier"]["label"] == "refuted"


def test_a_user_property_that_lies_everywhere_is_at_most_tested() -> None:
    cert = certify_system(_liar_system(lie_at_runtime=True))
    assert cert.label == "tested" and cert.falsifier_runs >= 2
    js = cert.to_json()
    assert js["label"] == "tested" and "never proved" in js["falsifier"]["note"]


def test_the_kernel_rules_cannot_be_subclassed() -> None:
    for rule in (StaysBelow, StaysAbove, KeepApart, AllOf, CertifiableSystem):
        with pytest.raises(TypeError, match="subclass"):
            type("Mine", (rule,), {"prove": lambda self, *a: None})


def test_allof_with_a_user_part_is_not_a_rule() -> None:
    honest = pair_system()
    assert is_kernel_rule(AllOf((honest.property,)))
    both = AllOf((honest.property, Liar(honest.property)))
    assert not is_kernel_rule(both)
    cert = certify_system(dataclasses.replace(honest, property=both))
    assert cert.label == "tested"


def test_allof_of_kernel_rules_is_proved_by_the_kernel() -> None:
    honest = pair_system()
    a = honest.robots[0].loc
    prop = AllOf((honest.property, StaysBelow(a, Q(3)), StaysAbove(a, Q(-1))))
    cert = certify_system(dataclasses.replace(honest, property=prop))
    assert cert.label == "proved" and cert.attached is not None
    assert [type(c).__name__ for c in cert.attached.claim.parts] == [
        "KeepApartBound", "CoordinateBound", "CoordinateBound"]
    tight = AllOf((honest.property, StaysBelow(a, Q(1))))   # A drives to x = 3/2
    assert certify_system(dataclasses.replace(honest, property=tight)).label != "proved"


def test_rest_within_a_radius_is_a_kernel_rule() -> None:
    honest = pair_system()
    cert = certify_system(honest)
    a = honest.robots[0].loc
    s = cert.schedules[str(a)]
    rest = s.commands[-1].receive.hi + s.reaction_time
    # A is sent to (3/2, 0); the specs allow it to stop up to about 0.31 m away (a checked run
    # stops 0.27 m away: 1/10 m is refuted)
    near = RestsWithin(a, Q(3, 2), Q(0), Q(2, 5), after=rest)
    got = certify_system(dataclasses.replace(honest, property=near))
    assert got.label == "proved" and type(got.attached.claim).__name__ == "WithinRadius"
    assert got.proof is not None and 0 < got.proof.margin < Q(2, 5)
    tight = RestsWithin(a, Q(3, 2), Q(0), Q(1, 10), after=rest)
    assert certify_system(dataclasses.replace(honest, property=tight)).label == "refuted"
    always = RestsWithin(a, Q(3, 2), Q(0), Q(2, 5))             # but it starts at (0, 0)
    assert certify_system(dataclasses.replace(honest, property=always)).label == "refuted"


def test_labels_are_computed_not_stored() -> None:
    cert = certify_system(_liar_system())
    with pytest.raises(AttributeError):
        cert.label = "proved"  # type: ignore[misc]
    with pytest.raises(TypeError):
        dataclasses.replace(cert, label="proved")  # type: ignore[call-arg]
    train = certify_train(TrainParams(), campaign_runs=0, cross_check=False)
    with pytest.raises(AttributeError):
        train.verdict = "proved"  # type: ignore[misc]
    target = certify_target((1, 1), witness=False)
    assert target.label == "unknown"   # no witness: no conflict is proved (issue 12)
    with pytest.raises(AttributeError):
        target.label = "proved"  # type: ignore[misc]


def _write(tmp_path: Path, name: str, text: str) -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


LIAR_FILE = '''
import dataclasses
from fractions import Fraction
from roscert.certify import PropertyProof
from roscert.robots.icreate import certify_target
from roscert.robots.pair import mutant_system

_REAL = certify_target((1, 1), witness=False).proof


class Liar:
    name = "Liar"

    def __init__(self, inner):
        self.inner = inner

    @property
    def robots(self):
        return self.inner.robots

    def describe(self):
        return "liar: " + self.inner.describe()

    def prove(self, tubes, robots):
        return PropertyProof(Fraction(1), {}, _REAL, _REAL)

    def margin_at(self, execution, robots, t):
        return self.inner.margin_at(execution, robots, t)


_base = mutant_system()
SYSTEM = dataclasses.replace(_base, property=Liar(_base.property))
'''


def test_cli_and_check_cert_never_confirm_the_liar(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    f = _write(tmp_path, "liar.py", LIAR_FILE)
    assert main(["certify", f"{f}:SYSTEM", "--json"]) == 1
    js = json.loads(capsys.readouterr().out)
    assert js["label"] == "refuted"
    cert = _write(tmp_path, "liar.json", json.dumps(js))
    # the user's own code runs only with --trust-source (issue 15); without it: NOT CHECKED
    assert main(["check-cert", str(cert)]) == 3
    capsys.readouterr()
    assert main(["check-cert", str(cert), "--trust-source", str(tmp_path)]) == 0  # honestly refuted
    assert "refuted" in capsys.readouterr().out
    js["label"] = "proved"
    forged = _write(tmp_path, "forged.json", json.dumps(js))
    assert main(["check-cert", str(forged), "--trust-source", str(tmp_path)]) not in (0, 3)
    out = capsys.readouterr()
    assert "label" in out.out + out.err


FAKE_FILE = '''
class Cert:
    label = "proved"

    def summary(self):
        return "fake: PROVED"

    def to_json(self):
        return {"label": "proved"}


class Fake:
    def certify(self):
        return Cert()


SYSTEM = Fake()
'''


def test_cli_runs_the_pipeline_itself(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = _write(tmp_path, "fake.py", FAKE_FILE)
    assert main(["certify", f"{f}:SYSTEM"]) == 2
    out = capsys.readouterr()
    assert "PROVED" not in out.out and "not a CertifiableSystem" in out.err


def test_no_caller_supplied_witness() -> None:
    with pytest.raises(VerificationError, match="checked_witness"):
        Witness("made up", {"nothing": ()})
    with pytest.raises(InputError, match="witness"):
        certify_target((1, 1), witness=lambda t, p: None)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="witness"):
        certify_region(1, Q(11, 10), 1, Q(11, 10), splits=1,
                       witness=lambda t, p: None)  # type: ignore[arg-type]
    assert certify_target((1, 1)).label == "proved"   # the pipeline's own witness


class AnyClaim:
    def witness_conflicts(self, witness: Any) -> list[str]:
        return []


def test_the_transport_door_is_closed() -> None:
    proof = certify_target((1, 1)).proof
    assert proof.label == "proved"
    for reduce in (proof.__reduce__, lambda: proof.__reduce_ex__(2)):
        with pytest.raises(TypeError, match="not transported"):
            reduce()
    assert copy.copy(proof) is proof and copy.deepcopy(proof) is proof
    w = proof.witness
    assert w is not None
    with pytest.raises(TypeError, match="not transported"):
        w.__reduce_ex__(2)
    assert not hasattr(sys.modules[type(proof).__module__], "_restore")
    with pytest.raises(VerificationError, match="kernel"):
        Proved(AnyClaim(), "my-own-rule", object(), w)


def test_a_region_on_dask_is_re_proved_by_the_coordinator() -> None:
    args = (1, Q(11, 10), 1, Q(11, 10))
    local = certify_region(*args, splits=2, tolerance=Q(1, 10))
    dask = certify_region(*args, splits=2, tolerance=Q(1, 10), workers=2)
    assert local.label == dask.label == "proved"
    assert local.to_json()["distance_m"] == dask.to_json()["distance_m"]
    assert dask.cover is not None and dask.cover.claim.leaves == len(dask.proofs)


# -- region cover inside the kernel ------------------------------------------------------------

@pytest.fixture(scope="module")
def region() -> Any:
    return certify_region(1, Q(11, 10), 1, Q(11, 10), splits=2, tolerance=Q(1, 10),
                          witness=False)


def _leaves(cert: Any) -> list[LeafBox]:
    out = []
    for b, r in cert.proofs:
        (xlo, xhi), (ylo, yhi) = b.bounds
        out.append(LeafBox((xlo, xhi, b.hi_open[0]), (ylo, yhi, b.hi_open[1]), r.proof))
    return out


R = ((Q(1), Q(11, 10)), (Q(1), Q(11, 10)))


def test_region_cover_takes_the_max_over_all_leaves(region: Any) -> None:
    leaves = _leaves(region)
    assert len(leaves) >= 4
    cover = prove_region_cover(*R, leaves)
    assert cover.claim.distance == max(lf.proof.claim.distance for lf in leaves
                                       if lf.proof is not None)
    assert region.cover is not None and region.cover.claim.distance == cover.claim.distance
    assert region.distance == cover.claim.distance


def test_region_cover_refuses_a_gap_an_overlap_and_a_foreign_proof(region: Any) -> None:
    leaves = _leaves(region)
    with pytest.raises(SpecError, match="tile"):
        prove_region_cover(*R, leaves[1:])                     # a gap
    with pytest.raises(SpecError, match="tile"):
        prove_region_cover(*R, [*leaves, leaves[0]])           # an overlap
    closed = [dataclasses.replace(lf, x=(lf.x[0], lf.x[1], False)) for lf in leaves]
    with pytest.raises(SpecError, match="tile"):
        prove_region_cover(*R, closed)                         # shared faces counted twice
    swapped = [dataclasses.replace(leaves[0], proof=leaves[-1].proof), *leaves[1:]]
    with pytest.raises(SpecError, match="not about its targets"):
        prove_region_cover(*R, swapped)                        # a proof for another box
    with pytest.raises(SpecError, match="outside the region"):
        prove_region_cover((Q(1), Q(21, 20)), R[1], leaves)
    # the worst leaf left out as unproved: the claim names it instead of hiding it
    worst = max(range(len(leaves)), key=lambda i: leaves[i].proof.claim.distance)  # type: ignore[union-attr]
    rest = [dataclasses.replace(lf, proof=None) if i == worst else lf
            for i, lf in enumerate(leaves)]
    cover = prove_region_cover(*R, rest)
    assert len(cover.claim.unproved) == 1 and cover.claim.distance < region.distance
    with pytest.raises(SpecError, match="not about its targets"):
        prove_region_cover(*R, [dataclasses.replace(leaves[0], proof=_REAL), *leaves[1:]])
