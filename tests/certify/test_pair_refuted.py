"""Issue 12's pair case: a coordinator wait that is too short is refuted with a run that passes
CPS.check (the tutorial's cart: ``tests/verify/test_mutants.py``)."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest

from roscert.robots.pair import pair_system


@pytest.mark.parametrize("wait", [Q(13, 2), Q(7), Q(15, 2)])
def test_pair_waits_too_short_are_refuted(wait):
    c = pair_system(wait=wait).certify()
    assert c.label == "refuted", c.reason
    assert c.counterexample is not None and c.counterexample_margin is not None
    assert c.counterexample_margin[1] < 0
    assert pair_system(wait=wait).cps.check(c.counterexample).ok
