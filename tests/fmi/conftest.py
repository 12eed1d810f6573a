"""Fixtures for the FMI tests: test FMUs built from tests/fmi/can_node (skipped without cc)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from .fmu_build import build_node_fmu, compiler


@pytest.fixture
def node_fmu(tmp_path: Path) -> Callable[..., Path]:
    """Build a variant of the test node: ``node_fmu("name", defines=[...], step="0.001")``."""
    if compiler() is None:
        pytest.skip("no C compiler (cc/gcc) to build the test FMU")
    pytest.importorskip("fmpy")

    def build(name: str = "node", **kwargs: object) -> Path:
        return build_node_fmu(tmp_path / "fmus" / f"{name}.fmu", **kwargs)  # type: ignore[arg-type]

    return build
