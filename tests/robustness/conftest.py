"""Fixtures for the robustness tests: tiny scenarios written into a temporary folder."""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def scenario_text(check: str = "speed_kmh < 500", name: str = "never fast", **extra: str) -> str:
    """A one-second scenario with one ``always`` check (fails with ``speed_kmh > 500``)."""
    lines = [f"{key}: {value}" for key, value in extra.items()]
    return textwrap.dedent(
        f"""\
        scenario: tiny
        duration_s: 1
        timeline:
          - {{at_s: 0.0, selector: D}}
        checks:
          - name: "{name}"
            always: {check}
        """
    ) + "".join(line + "\n" for line in lines)


@pytest.fixture
def write_scenario(tmp_path: Path) -> Callable[..., Path]:
    """Write a scenario (text, or the tiny one from keyword arguments) and return its path."""

    def write(text: str | None = None, file: str = "s.yaml", **kwargs: str) -> Path:
        path = tmp_path / file
        path.write_text(text if text is not None else scenario_text(**kwargs), encoding="utf-8")
        return path

    return write
