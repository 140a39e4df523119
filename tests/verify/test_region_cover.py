"""The kernel's region-cover rule (``prove_region_cover``) on random guillotine partitions of a
region into half-open boxes: every exact partition is accepted with the bound the maximum over
all leaves; dropping, duplicating, closing a shared face or moving one cut is refused."""

from __future__ import annotations

import dataclasses
import functools
from fractions import Fraction as Q
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roscert.errors import SpecError
from roscert.robots.icreate import certify_region
from roscert.verify import LeafBox, prove_region_cover

X, Y = (Q(1), Q(11, 10)), (Q(1), Q(11, 10))


@functools.cache
def _proof() -> Any:
    """One real kernel result whose target box is the whole region (valid for any sub-box)."""
    cert = certify_region(*X, *Y, splits=1, tolerance=Q(1, 2), witness=False)
    (box, res), = cert.proofs
    assert box.bounds == (X, Y)
    return res.proof


def _partition(draw: Any, x: tuple[Q, Q, bool], y: tuple[Q, Q, bool], depth: int
               ) -> list[tuple[tuple[Q, Q, bool], tuple[Q, Q, bool]]]:
    if depth == 0 or not draw(st.booleans()):
        return [(x, y)]
    axis = draw(st.sampled_from((0, 1)))
    side = (x, y)[axis]
    lo, hi, op = side
    k = draw(st.integers(1, 7))
    c = lo + (hi - lo) * Q(k, 8)
    low, up = (lo, c, True), (c, hi, op)
    parts = []
    for s in (low, up):
        box = [x, y]
        box[axis] = s
        parts += _partition(draw, box[0], box[1], depth - 1)
    return parts


@st.composite
def partitions(draw: Any) -> list[tuple[tuple[Q, Q, bool], tuple[Q, Q, bool]]]:
    return _partition(draw, (*X, False), (*Y, False), 6)


def _leaves(boxes: list[Any], proof: Any) -> list[LeafBox]:
    return [LeafBox(bx, by, proof) for bx, by in boxes]


@settings(max_examples=60, deadline=None)
@given(partitions(), st.data())
def test_exact_partitions_are_accepted_and_broken_ones_refused(boxes: list[Any],
                                                               data: Any) -> None:
    proof = _proof()
    leaves = _leaves(boxes, proof)
    cover = prove_region_cover(X, Y, leaves)
    assert cover.claim.distance == proof.claim.distance and cover.claim.leaves == len(leaves)
    i = data.draw(st.integers(0, len(leaves) - 1))
    # the same leaf without its proof: named as unproved, never silently covered
    if len(leaves) > 1:
        partial = prove_region_cover(X, Y, [dataclasses.replace(lf, proof=None) if j == i
                                            else lf for j, lf in enumerate(leaves)])
        assert len(partial.claim.unproved) == 1
    with pytest.raises(SpecError, match="tile"):
        prove_region_cover(X, Y, leaves[:i] + leaves[i + 1:]) if len(leaves) > 1 else \
            prove_region_cover(X, Y, [])
    with pytest.raises(SpecError, match="tile"):
        prove_region_cover(X, Y, [*leaves, leaves[i]])
    open_faces = [(j, a) for j, lf in enumerate(leaves) for a, s in enumerate((lf.x, lf.y))
                  if s[2]]
    if open_faces:
        j, a = data.draw(st.sampled_from(open_faces))
        lf = leaves[j]
        s = (lf.x, lf.y)[a]
        closed = dataclasses.replace(lf, **{"xy"[a]: (s[0], s[1], False)})
        with pytest.raises(SpecError, match="tile"):   # a shared face counted twice
            prove_region_cover(X, Y, [closed if k == j else o for k, o in enumerate(leaves)])
        shrunk = dataclasses.replace(lf, **{"xy"[a]: (s[0], s[1] - Q(1, 10**6), True)})
        with pytest.raises(SpecError, match="tile"):   # a gap
            prove_region_cover(X, Y, [shrunk if k == j else o for k, o in enumerate(leaves)])


def test_a_leaf_needs_a_proof_about_its_own_targets() -> None:
    proof = _proof()
    small = certify_region(Q(1), Q(21, 20), Q(1), Q(21, 20), splits=1, tolerance=Q(1, 2),
                           witness=False).proofs[0][1].proof
    halves = [LeafBox((Q(1), Q(21, 20), True), (*Y, False), small),
              LeafBox((Q(21, 20), Q(11, 10), False), (*Y, False), proof)]
    with pytest.raises(SpecError, match="not about its targets"):
        prove_region_cover(X, Y, halves)   # small's targets are only y <= 21/20
