"""The one binding of every certificate (roscert.verify.binding) and its accessors (Bound)."""

from dataclasses import dataclass, fields
from typing import Any

from roscert.certify._system import SystemCertificate
from roscert.robots.icreate import ICreateRegionCertificate, _program, _specs
from roscert.robots.icreate._certify import ICreateCertificate
from roscert.robots.train._certify import TrainCertificate
from roscert.verify import Bound, binding, json_sha256, modules_sha256, source_sha256


@dataclass(frozen=True)
class _Cert(Bound):
    binding: dict[str, Any]


def test_bound_reads_the_binding() -> None:
    b = binding([_program], [_specs, _program], {"x": "1/2"})
    c = _Cert(b)
    assert c.program_sha256 == source_sha256(_program) == b["program_sha256"]
    assert c.specs_sha256 == modules_sha256([_program, _specs]) == b["specs_sha256"]
    assert c.params_sha256 == json_sha256({"x": "1/2"}) != json_sha256({"x": "1/3"})
    assert b["specs_modules"] == sorted(b["specs_modules"])  # order-independent hash


def test_every_certificate_class_has_the_accessors_and_no_extra_field() -> None:
    for cls in (ICreateCertificate, ICreateRegionCertificate, TrainCertificate,
                SystemCertificate):
        assert issubclass(cls, Bound)
        names = [f.name for f in fields(cls)]
        assert names.count("binding") == 1 and "program_sha256" not in names
