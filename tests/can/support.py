"""Shared constants of the CAN-layer tests."""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, settings

FILES = Path(__file__).parent / "files"
MOTOROLA_DBC = FILES / "motorola.dbc"

#: Deterministic hypothesis runs: derandomized, no example database, no deadline.
HYPOTHESIS = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=150,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
