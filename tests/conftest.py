"""Shared fixtures: a network namespace for cross-process tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.netns import NetNamespace, network_namespace


@pytest.fixture(scope="session")
def netns() -> Iterator[NetNamespace]:
    with network_namespace() as ns:
        if isinstance(ns, str):
            pytest.skip(ns)
        yield ns
