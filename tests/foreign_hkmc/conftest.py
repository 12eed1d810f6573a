"""Paths of the two foreign examples (VW MQB-like and Hyundai/Kia-like) and the scenario library."""

from __future__ import annotations

from pathlib import Path

from hil.resources import dbc_dir, scenarios_dir

HKMC = dbc_dir() / "foreign_hkmc"
HKMC_MAP = HKMC / "hkmc_map.yaml"
HKMC_TCU_MAP = HKMC / "hkmc_tcu_map.yaml"
MQB_MAP = dbc_dir() / "foreign" / "mqb_map.yaml"
MQB_TCU_MAP = dbc_dir() / "foreign" / "mqb_tcu_map.yaml"
MATRICES = {"mqb": (MQB_MAP, MQB_TCU_MAP), "hkmc": (HKMC_MAP, HKMC_TCU_MAP)}
LIBRARY = sorted(Path(scenarios_dir()).rglob("*.yaml"))
