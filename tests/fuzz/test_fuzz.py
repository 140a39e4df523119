"""Fuzzing of every input surface (``surfaces.py``): a small hypothesis sample per surface in CI,
the corpus of interesting inputs replayed, and the harness itself shown to catch crashes and hangs.

``ROSCERT_FUZZ_EXAMPLES=N`` raises the per-surface sample (the 100,000-input campaign is
``benchmarks/fuzz_all.py``)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from surfaces import CORPUS, SURFACES, Surface, check_one, corpus_files, save_to_corpus

from roscert.errors import InputError

_N = int(os.environ.get("ROSCERT_FUZZ_EXAMPLES", "0"))
#: the surfaces' deadlines are for a quiet machine; CI's may have both cores busy
_SLACK = 5.0
#: CI sample per surface (the slow surfaces get fewer): ≈ 2,100 inputs, ≈ 20 s on this machine
_SAMPLE = {"expr": 400, "trace": 400, "bag": 120, "params": 200, "icreate_params": 200,
           "cert": 120, "cli": 120, "rosmsg": 500, "rosrunner": 60, "number": 400}


def _fuzz(name: str) -> None:
    surface = SURFACES[name]

    @settings(max_examples=_N or _SAMPLE[name], deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(surface.strategy)
    def run(x: object) -> None:
        out = check_one(surface, x, slack=_SLACK)
        assert out.kind in ("accepted", "rejected"), f"{out.kind} on {x!r}: {out.detail}"

    run()


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_fuzz_sample(name: str) -> None:
    _fuzz(name)


def _corpus() -> list[tuple[str, Path]]:
    return [(name, p) for name in sorted(SURFACES) for p in corpus_files(name)]


def test_corpus_covers_every_surface() -> None:
    have = {name for name, _ in _corpus()}
    assert have == set(SURFACES), f"no corpus for {set(SURFACES) - have}"


@pytest.mark.parametrize("name,path", _corpus(), ids=lambda v: v if isinstance(v, str) else v.name)
def test_corpus_replays_without_crash_or_hang(name: str, path: Path) -> None:
    surface = SURFACES[name]
    out = check_one(surface, surface.load(path.read_bytes()), slack=_SLACK)
    assert out.kind in ("accepted", "rejected"), f"{path}: {out.kind}: {out.detail}"


# -- the harness can fail ------------------------------------------------------------------------


def _raw(run: object, deadline: float = 0.3) -> Surface:
    return Surface("probe", st.just(0), run, lambda x: b"0", lambda b: 0, ".txt",  # type: ignore[arg-type]
                   deadline=deadline)


def test_harness_classifies_crashes_hangs_and_clear_rejections(tmp_path: Path) -> None:
    def crash(x: object) -> None:
        raise KeyError("payload")

    def multiline(x: object) -> None:
        raise InputError("two\nlines", field="x")

    def spin(x: object) -> None:
        while True:
            pass

    def slow_c(x: object) -> None:
        time.sleep(0.35)  # returns by itself, but after the deadline

    def reject(x: object) -> None:
        raise InputError("bad x", field="x", allowed="good x")

    assert check_one(_raw(crash), 0).kind == "crash"
    assert check_one(_raw(multiline), 0).kind == "crash"
    t0 = time.perf_counter()
    assert check_one(_raw(spin), 0).kind == "hang"
    assert time.perf_counter() - t0 < 1.0  # interrupted, not waited for
    assert check_one(_raw(slow_c), 0).kind == "hang"
    assert check_one(_raw(reject), 0).kind == "rejected"
    assert check_one(_raw(lambda x: None), 0).kind == "accepted"
    p = save_to_corpus(_raw(crash), 0, "crash", root=tmp_path)
    assert p.parent == tmp_path / "probe" and p.read_bytes() == b"0"
    assert CORPUS.name == "corpus"


def test_cert_surface_seeds_every_kind_and_each_checks() -> None:
    """The ``cert`` surface mutates a valid certificate of each kind check-cert knows (the
    region one a single sub-box, so that its re-run, a re-certification, is quick); each
    unmutated one checks."""
    from surfaces import CERT_KINDS, _cert, _dump_cert, _load_cert

    from roscert.integrity import check_certificate, kind_of

    kinds = {kind_of(_cert(k)) for k in CERT_KINDS}
    assert kinds == {"icreate", "icreate-region", "train", "pair", "file"}
    from surfaces import _user_file

    for k in CERT_KINDS:
        res = check_certificate(_cert(k), trust_source=_user_file().parent)
        assert res.valid, (k, res.failures)
    data = json.dumps(_cert("user")).encode()
    assert _load_cert(_dump_cert(data)) == data
    assert str(_user_file().parent).encode() not in data  # the certificate is portable
