"""Write-then-read round trip for each bag format, and reading a bag with Debian's rosbag."""

from __future__ import annotations

import subprocess
from fractions import Fraction
from pathlib import Path

import pytest

from roscert.geometry import Cart2D, Polar2D
from roscert.ros._bag import BagMessage, bag_format, read_bag, write_bag
from roscert.ros._convert import OdomSample, odometry_sample, pose_stamped_cart2d, twist_polar2d


def _messages() -> list[BagMessage]:
    odom = odometry_sample().to_ros(OdomSample(Fraction(1, 2), Fraction(-1, 4), Fraction(1, 8),
                                               Fraction(1, 10), Fraction(0), 1_700_000_000_5))
    return [
        BagMessage("/move_base_simple/goal", "geometry_msgs/PoseStamped", 1_000,
                   pose_stamped_cart2d().to_ros(Cart2D(Fraction(1), Fraction(-1)))),
        BagMessage("/cmd_vel", "geometry_msgs/Twist", 2_000,
                   twist_polar2d().to_ros(Polar2D(Fraction(1, 10), Fraction(1, 2)))),
        BagMessage("/icreate_vel", "geometry_msgs/Vector3", 3_000, {"x": 0.1, "y": 0.0, "z": 0.0}),
        BagMessage("/odom", "nav_msgs/Odometry", 4_000, odom),
    ]


@pytest.mark.parametrize("name,fmt", [("run.bag", "rosbag1"), ("run.mcap", "mcap"),
                                      ("run_bag2", "rosbag2")])
def test_round_trip(tmp_path: Path, name: str, fmt: str) -> None:
    path = tmp_path / name
    assert bag_format(path) == fmt
    msgs = _messages()
    assert write_bag(path, msgs) == len(msgs)
    back = read_bag(path)
    assert back == msgs
    assert odometry_sample().from_ros(back[-1].data).x == Fraction(1, 2)


def test_existing_path_refused(tmp_path: Path) -> None:
    from roscert.errors import InputError

    (tmp_path / "x.bag").write_bytes(b"")
    with pytest.raises(InputError, match="exists"):
        write_bag(tmp_path / "x.bag", _messages())


def test_debian_rosbag_reads_our_bag(tmp_path: Path) -> None:
    path = tmp_path / "run.bag"
    write_bag(path, _messages())
    out = subprocess.run(["/usr/bin/python3", "-c",
                          "import rosbag,sys; b=rosbag.Bag(sys.argv[1]); "
                          "print(sorted(b.get_type_and_topic_info().topics)); "
                          "print([m.linear.x for _, m, _ in b.read_messages(['/cmd_vel'])])",
                          str(path)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    assert "'/cmd_vel', '/icreate_vel', '/move_base_simple/goal', '/odom'" in out.stdout
    assert "[0.1]" in out.stdout
