import io
import math
import struct
from fractions import Fraction
from typing import Any

import pytest

from roscert.errors import InputError
from roscert.report import (
    NumberRow,
    PlotBox,
    Polyline,
    PositionDensity,
    position_time_png,
    trajectory_figure,
    trajectory_png,
)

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
    # the rest box edge (green) and the mt3 box edge (magenta) are both present
    assert (0x2E, 0x7D, 0x32) in colours
    assert (0xD8, 0x1B, 0x60) in colours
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


# the certificate's boxes for target (1, 1): mt3 shares three faces with rest to within 3 mm
# and lies 1 cm inside its far face (X' hi), a few pixels at the zoom that shows the whole box
REST_11 = PlotBox(("1.34408", "1.45775"), ("-0.273978", "0.271428"), instant="rest",
                  frame="target", target=(1, 1), name="final pose at rest")
MT3_11 = PlotBox(("1.34408", "1.44755"), ("-0.270982", "0.26845"), instant="mt3",
                 frame="target", target=(1, 1), name="pose at mt3")
PAPER_11 = PlotBox(("1.28753", "1.44783"), ("-0.49832", "0.49832"), instant="mt3",
                   frame="target", target=(1, 1), name="paper's box", label="paper")


def drawn_boxes(fig: Any) -> dict[str, list[tuple[Any, Any]]]:
    """gid → [(axes, polygon)] of every drawn box."""
    out: dict[str, list[tuple[Any, Any]]] = {}
    for ax in fig.axes:
        for p in ax.patches:
            if (p.get_gid() or "").startswith("box:"):
                out.setdefault(p.get_gid(), []).append((ax, p))
    return out


def pixel_corners(ax: Any, poly: Any) -> list[tuple[float, float]]:
    return [tuple(q) for q in ax.transData.transform(poly.get_xy()[:4])]


def test_every_box_in_the_legend_can_be_seen() -> None:
    fig = trajectory_figure([Polyline(straight_run(14), "nominal")], [REST_11, MT3_11],
                            paper_box=PAPER_11, target=(1, 1))
    fig.canvas.draw()  # final limits and aspect, so transData maps to real pixels
    boxes = drawn_boxes(fig)
    assert sorted(boxes) == ["box:0", "box:1", "box:paper"]
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    for name in ("final pose at rest", "pose at mt3", "paper's box"):
        assert sum(name in t for t in legend) == 1
    # outlines only: no fill can hide another box; each box has its own colour and dashes
    styles = set()
    for entries in boxes.values():
        _, p = entries[0]
        assert not p.get_fill()
        styles.add((p.get_edgecolor(), str(p.get_linestyle())))
        assert len({(q.get_edgecolor(), str(q.get_linestyle())) for _, q in entries}) == 1
    # three colours and three dash patterns (solid, dashed, dash-dotted)
    assert len({s[0] for s in styles}) == 3 and len({s[1] for s in styles}) == 3
    # each pair of boxes is drawn at least 12 px apart somewhere inside some panel's view
    for a, b in (("box:0", "box:1"), ("box:0", "box:paper"), ("box:1", "box:paper")):
        best = 0.0
        for (ax, pa), (ax2, pb) in zip(boxes[a], boxes[b], strict=True):
            assert ax is ax2
            box = ax.get_window_extent()
            for (xa, ya), (xb, yb) in zip(pixel_corners(ax, pa), pixel_corners(ax, pb),
                                          strict=True):
                if all(box.x0 <= x <= box.x1 and box.y0 <= y <= box.y1
                       for x, y in ((xa, ya), (xb, yb))):
                    best = max(best, math.hypot(xa - xb, ya - yb))
        assert best >= 12, f"{a} and {b} are never more than {best:.1f} px apart"
    # ... which for rest and mt3 takes the detail panel: in the zoom on the whole box they
    # differ by a few pixels only (the bug this test guards against)
    zoom_ax, rest = boxes["box:0"][1]
    _, mt3 = boxes["box:1"][1]
    assert max(math.dist(p, q) for p, q in zip(pixel_corners(zoom_ax, rest),
                                               pixel_corners(zoom_ax, mt3), strict=True)) < 12
    assert len(fig.axes) == 3


def test_one_box_or_identical_boxes_get_no_detail_panel() -> None:
    assert len(trajectory_figure([], [REST_11], target=(1, 1)).axes) == 2
    assert len(trajectory_figure([], [REST_11, REST_11], target=(1, 1)).axes) == 2
    assert len(trajectory_figure([], [REST_11, MT3_11], zoom=False).axes) == 1


def test_density_bins_chunk_by_chunk_in_bounded_memory() -> None:
    np = pytest.importorskip("numpy")
    d = PositionDensity.around(REST_11, 100_000, name="final positions")
    before = d.nbytes
    assert before <= 240 * 240 * 8
    rng = np.random.default_rng(1)
    a = math.atan2(1, 1)
    for _ in range(10):  # ten chunks of 10,000 runs, each dropped after binning
        u = rng.uniform(1.35, 1.45, 10_000)
        v = rng.uniform(-0.26, 0.26, 10_000)
        d.add(math.cos(a) * u - math.sin(a) * v, math.sin(a) * u + math.cos(a) * v)
    assert d.nbytes == before
    assert d.runs == 100_000 and d.outside == 0 and int(d.counts.sum()) == 100_000
    # the grid is aligned with the target-frame box: (1, 1) is inside (X' = √2, Y' = 0),
    # the start and a far point are outside and counted as such
    d.add(np.array([5.0, 0.0, 1.0]), np.array([5.0, 0.0, 1.0]))
    assert d.runs == 100_003 and d.outside == 2 and int(d.counts.sum()) == 100_001
    xs, ys = d.cell_corners()
    assert xs.shape == (d.counts.shape[0] + 1, d.counts.shape[1] + 1) == ys.shape
    with pytest.raises(InputError, match="y"):
        d.add([1.0, 2.0], [1.0])
    with pytest.raises(InputError, match="u_bins"):
        PositionDensity((0, 1), (0, 1), 0, 5)
    with pytest.raises(InputError, match="runs"):
        PositionDensity.around(REST_11, 0)


def test_the_density_of_the_runs_is_drawn_under_the_boxes() -> None:
    np = pytest.importorskip("numpy")
    d = PositionDensity.around(REST_11, 2000, name="final positions of 2000 runs")
    rng = np.random.default_rng(2)
    u, v = rng.uniform(1.35, 1.45, 2000), rng.uniform(-0.26, 0.26, 2000)
    c = math.cos(math.pi / 4)
    d.add(c * (u - v), c * (u + v))
    fig = trajectory_figure([], [REST_11, MT3_11], target=(1, 1), densities=[d])
    meshes = [m for ax in fig.axes for m in ax.collections if m.get_gid() == "density:0"]
    assert len(meshes) == 2  # the whole run and the zoom (the detail is finer than a cell)
    shaded = meshes[0].get_array()
    assert int(shaded.count()) == int((d.counts > 0).sum())  # empty cells are not painted
    boxes = drawn_boxes(fig)
    assert all(p.get_zorder() > meshes[0].get_zorder() for v in boxes.values() for _, p in v)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("final positions of 2000 runs" in t for t in legend)
    png = trajectory_png([], [REST_11], target=(1, 1), densities=[d], width=500, height=300)
    assert (0x2E, 0x7D, 0x32) in png_colours(png)
