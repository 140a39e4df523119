"""One 2-worker LocalCluster (127.0.0.1, processes) shared by the distributed tests."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from roscert.distributed import cluster


@pytest.fixture(scope="session")
def client() -> Iterator[Any]:
    with cluster(workers=2) as c:
        c.wait_for_workers(2, timeout=30)
        yield c
