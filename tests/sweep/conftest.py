"""A LocalCluster of two worker processes on loopback, shared by the module's tests."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from sweep.runner import local_cluster


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    with local_cluster(2) as c:
        c.wait_for_workers(2, timeout=60)
        yield c
