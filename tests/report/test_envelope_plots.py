import io
import math
import struct
from fractions import Fraction

import pytest

from roscert.errors import InputError
from roscert.report import NumberRow, PlotBox, Polyline, position_time_png, trajectory_png

F = Fraction
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    """Width and height from the IHDR chunk (the first chunk of every PNG)."""
    assert data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    return w, h


def png_colours(data: bytes) -> set[tuple[int, int, int]]:
    """The set of RGB colours in the image (decoded by Pillow, matplotlib's own dependency)."""
    from PIL import Image

    img = Image.open(io.BytesIO(data)).convert("RGB")
    return {c for _n, c in img.getcolors(maxcolors=1 << 20)}


def straight_run(n: int, wobble: float = 0.0) -> tuple[tuple[float, float], ...]:
    c = math.cos(math.pi / 4)
    return tuple((0.1 * k * c + wobble * k / n, 0.1 * k * c - wobble * k / n) for k in range(n + 1))


REST = PlotBox((F(69, 50), F(29, 20)), (F(-3, 100), F(3, 100)), instant="rest", frame="target",
               target=(1, 1), name="final pose", source="test")
MT3 = PlotBox((F(137, 100), F(36, 25)), (F(-1, 40), F(1, 40)), instant="mt3", frame="target",
              target=(1, 1))
PAPER = PlotBox((F(27, 20), F(147, 100)), (F(-1, 25), F(1, 25)), instant="mt3", frame="target",
                target=(1, 1), name="paper's box", source="paper §2.5", label="paper")
WORLD = PlotBox(("0.98", "1.02"), ("0.97", "1.03"), instant="rest", name="world box $x$")


@pytest.fixture(scope="module")
def planar_png() -> bytes:
    runs = [Polyline(straight_run(14), "nominal")]
    runs += [Polyline(straight_run(14, w), "adversarial") for w in (-0.01, 0.005, 0.01)]
    runs.append(Polyline(straight_run(14, 0.002), "random"))
    return trajectory_png(runs, [REST, MT3, WORLD], paper_box=PAPER, target=(1, 1),
                          title="iCreate to (1, 1)", width=640, height=360, dpi=80)


@pytest.fixture(scope="module")
def train_png() -> bytes:
    series = [Polyline(tuple((t / 2, 80 * math.sin(t / 20)) for t in range(200)), "nominal"),
              Polyline(tuple((t / 2, 90 * math.sin(t / 20)) for t in range(200)), "counterexample",
                       name="counterexample")]
    return position_time_png(series, walls=[-100, 100], alert_zones=[(-100, -82), (82, 100)],
                             bounds=[NumberRow("TrainSafe", "every t", "proved",
                                               (("posX", (-95, 95)),))],
                             title="train", width=500, height=300, dpi=100)


def test_trajectory_png_has_signature_and_requested_size(planar_png: bytes) -> None:
    assert planar_png.startswith(PNG_SIGNATURE)
    assert png_size(planar_png) == (640, 360)


def test_trajectory_png_draws_the_boxes_colours(planar_png: bytes) -> None:
    colours = png_colours(planar_png)
    # the rest box edge (green) and the mt3 box edge (blue) are both present
    assert (0x2E, 0x7D, 0x32) in colours
    assert (0x15, 0x65, 0xC0) in colours
    assert (0xC6, 0x28, 0x28) in colours  # the target star


def test_position_time_png_size(train_png: bytes) -> None:
    assert train_png.startswith(PNG_SIGNATURE)
    assert png_size(train_png) == (500, 300)


def test_target_frame_corners_are_rotated_into_the_world() -> None:
    c = PlotBox((1, 2), (-1, 1), instant="rest", frame="target", target=(0, 3)).corners()
    # target straight up: X' is world y, Y' is world -x
    expected = [(1.0, 1.0), (1.0, 2.0), (-1.0, 2.0), (-1.0, 1.0)]
    for (x, y), (ex, ey) in zip(c, expected, strict=True):
        assert x == pytest.approx(ex) and y == pytest.approx(ey)
    world = PlotBox((1, 2), (3, 4), instant="mt3").corners()
    assert world == [(1.0, 3.0), (2.0, 3.0), (2.0, 4.0), (1.0, 4.0)]


def test_plot_arguments_are_checked() -> None:
    with pytest.raises(InputError, match="width"):
        trajectory_png([], width=10)
    with pytest.raises(InputError, match="box.target"):
        PlotBox((1, 2), (0, 1), instant="rest", frame="target")
    with pytest.raises(InputError, match="box.target"):
        PlotBox((1, 2), (0, 1), instant="rest", frame="target", target=(0, 0))
    with pytest.raises(InputError, match="exact"):
        PlotBox((1.0, 2.0), (0, 1), instant="rest")
    with pytest.raises(InputError, match="bounds"):
        position_time_png([], bounds=[NumberRow("b", "t", "tested", (("a", (0, 1)), ("b", (0, 1))))])
