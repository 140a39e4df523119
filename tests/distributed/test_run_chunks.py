"""roscert.distributed: chunking, ordering and equality of 1-process and 2-worker Dask runs."""

from __future__ import annotations

import urllib.error
import urllib.request
from typing import Any

import numpy as np
import pytest

from roscert.distributed import (
    chunk_seeds,
    map_seed_ranges,
    probe,
    run_chunks,
    seed_ranges,
    unicycle_campaign_chunked,
    worst,
)
from roscert.errors import InputError

# iCreate-like schedule: turn, stop, drive, stop (target (1, 1), rotspeed 1/2, linspeed 1/10)
CMDS = [(0.0, 0.5), (0.0, 0.0), (0.1, 0.0), (0.0, 0.0)]
TIMES = [(1.0, 1.02), (2.571, 2.591), (3.571, 3.591), (17.713, 17.733)]
EPS = [(0.002, 0.01), (0.0, 0.0), (0.002, 0.005), (0.0, 0.0)]


def test_seed_ranges_cut_is_fixed() -> None:
    assert seed_ranges(5, 7, 3) == [range(5, 8), range(8, 11), range(11, 12)]
    assert seed_ranges(0, 0, 4) == []
    for bad in ({"first": 0, "n": -1, "size": 1}, {"first": 0, "n": 3, "size": 0},
                {"first": 1.5, "n": 3, "size": 1}):
        with pytest.raises(InputError):
            seed_ranges(**bad)  # type: ignore[arg-type]


def test_chunk_seeds_depend_only_on_seed_and_size() -> None:
    a = chunk_seeds(7, 5000, 2048)
    assert [k for k, _ in a] == [2048, 2048, 904]
    assert a == chunk_seeds(7, 5000, 2048)
    assert chunk_seeds(8, 5000, 2048) != a
    assert len({s for _, s in a}) == 3
    with pytest.raises(InputError, match="seed"):
        chunk_seeds(-1, 10, 5)


def test_in_process_order_and_hook() -> None:
    seen: list[int] = []
    assert run_chunks(abs, [-3, 1, -2], on_done=seen.append) == [3, 1, 2]
    assert seen == [0, 1, 2]
    assert run_chunks(probe, [(7, 0.0)]) == [7]


@pytest.mark.parametrize("kwargs", [{"scheduler": "tcp://127.0.0.1:1", "workers": 2},
                                    {"workers": 0}, {"workers": True}, {"scheduler": " "}])
def test_bad_target_names_the_option(kwargs: dict[str, Any]) -> None:
    with pytest.raises(InputError) as exc:
        run_chunks(abs, [1], **kwargs)
    assert exc.value.field is not None and exc.value.field.startswith("--")


def test_worst_picks_first_of_ties() -> None:
    assert worst([1, 5, 2, 5], key=lambda v: v) == (1, 5)
    with pytest.raises(InputError):
        worst([], key=lambda v: v)


def test_map_seed_ranges_checks_result_count() -> None:
    with pytest.raises(InputError, match="one result per seed"):
        map_seed_ranges(lambda r: [0], 0, 4, chunk_size=2)


def test_two_workers_keep_chunk_order(client: Any) -> None:
    done: list[int] = []
    # chunk 0 finishes last: the merge must still put it first
    chunks = [("a", 1.0), ("b", 0.0), ("c", 0.0), ("d", 0.0)]
    assert run_chunks(probe, chunks, client=client, on_done=done.append) == ["a", "b", "c", "d"]
    assert sorted(done) == [0, 1, 2, 3]
    assert done[0] != 0  # the slow chunk really finished late, and was still merged first


def test_two_worker_campaign_equals_single_process(client: Any) -> None:
    kw = dict(strategy="adversarial", seed=11, chunk_size=300)
    one = unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, 1000, 18.0, **kw)
    runs: list[int] = []
    two = unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, 1000, 18.0, client=client,
                                    on_done=runs.append, **kw)
    assert one.n == two.n == 1000
    assert sorted(runs) == [100, 300, 300, 300]
    for a, b in ((one.x, two.x), (one.y, two.y), (one.theta, two.theta)):
        assert np.array_equal(a, b)
    # and the chunks are different draws (not one chunk repeated)
    assert not np.array_equal(one.x[:300], one.x[300:600])


def test_seed_campaign_on_scheduler_address(client: Any) -> None:
    addr = client.scheduler.address
    assert map_seed_ranges(list, 3, 10, chunk_size=4, scheduler=addr) == list(range(3, 13))
    kw = dict(strategy="random", seed=5, chunk_size=64)
    one = unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, 200, 18.0, **kw)
    two = unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, 200, 18.0, scheduler=addr, **kw)
    assert np.array_equal(one.x, two.x) and np.array_equal(one.theta, two.theta)


def test_worker_exception_is_raised_here(client: Any) -> None:
    with pytest.raises(InputError, match="strategy"):
        unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, 10, 18.0, strategy="sideways",
                                  client=client)


def test_local_cluster_is_loopback_only_without_dashboard(client: Any) -> None:
    info = client.scheduler_info()
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    assert len(info["workers"]) == 2
    assert all(addr.startswith("tcp://127.0.0.1:") for addr in info["workers"])
    # Only the scheduler's health/metrics server listens (on loopback); the dashboard's pages
    # are not served.
    port = info["services"]["dashboard"]
    assert urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=10).status == 200
    with pytest.raises(urllib.error.HTTPError) as exc:
        urllib.request.urlopen(f"http://127.0.0.1:{port}/status", timeout=10)
    assert exc.value.code == 404
