"""roscert.distributed.prove_region: a fixed exact split, worst sub-box, same on 2 workers."""

from __future__ import annotations

import operator
from fractions import Fraction as F
from typing import Any

import pytest

from roscert.distributed import grid, prove_region
from roscert.errors import InputError

BOX = ((F(-1), F(2)), (F(0), F(1, 3)))


def test_grid_is_exact_row_major_and_covers_the_box() -> None:
    boxes = grid(BOX, (3, 2))
    assert len(boxes) == 6
    assert boxes[0] == ((F(-1), F(0)), (F(0), F(1, 6)))
    assert boxes[1] == ((F(-1), F(0)), (F(1, 6), F(1, 3)))  # last axis fastest
    assert boxes[-1] == ((F(1), F(2)), (F(1, 6), F(1, 3)))
    area = sum((bx[1] - bx[0]) * (by[1] - by[0]) for bx, by in boxes)
    assert area == 3 * F(1, 3)
    assert grid(BOX, 1) == [BOX]


@pytest.mark.parametrize("box, splits, field", [(((1, 0),), 2, "box[0]"), ((), 2, "box"),
                                                 (BOX, (2,), "splits"), (BOX, 0, "splits")])
def test_bad_region_names_the_field(box: Any, splits: Any, field: str) -> None:
    with pytest.raises(InputError) as exc:
        grid(box, splits)
    assert exc.value.field == field


def test_worst_sub_box_in_process_and_on_two_workers(client: Any) -> None:
    # prove = max: the sub-box's interval with the largest lower end; key: that lower end. Ties
    # (every sub-box of the top row has the same max) must resolve to the first in grid order.
    key = operator.itemgetter(0)
    one = prove_region(max, BOX, (3, 2), key=key)
    ticks: list[int] = []
    two = prove_region(max, BOX, (3, 2), key=key, client=client, on_done=ticks.append)
    assert one == two and sum(ticks) == 6
    assert one.worst == (F(1), F(2)) and one.worst_index == 4
    assert one.worst_box == ((F(1), F(2)), (F(0), F(1, 6)))
