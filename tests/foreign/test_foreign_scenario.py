"""launch_and_shift with the reference TCU on the foreign example, checked exactly as on the
default DBCs.

The scenario selects the bench's signal map (``signal_map:``), but the runner starts the
reference TCU with its default TCU map; until it can be told the TCU map (see the report), this
test hands the foreign one to ``TcuNode`` through a subclass.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from tests.foreign.conftest import FOREIGN_MAP, FOREIGN_TCU_MAP

runner = pytest.importorskip("hil.scenario.runner")
node = pytest.importorskip("hil.tcu.node")
loader = pytest.importorskip("hil.scenario.loader")

SCENARIO = Path(__file__).parents[2] / "scenarios" / "launch_and_shift.yaml"


def test_launch_and_shift_passes_on_the_foreign_dbcs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    base = node.TcuNode

    class ForeignTcuNode(base):  # type: ignore[misc, valid-type]
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            kwargs.setdefault("tcu_map", FOREIGN_TCU_MAP)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(node, "TcuNode", ForeignTcuNode)
    text = SCENARIO.read_text(encoding="utf-8") + f"\nsignal_map: {FOREIGN_MAP}\n"
    scenario = loader.load_scenario_text(text, SCENARIO)
    assert scenario.signal_map == FOREIGN_MAP
    result = runner.run_scenario(scenario, tmp_path / "run")
    summary = result.summary()
    failed = [c for c in summary["checks"] if not c["passed"]]
    assert not failed
    assert summary["passed"]
    assert [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]] == [(1, 2), (2, 3)]
    assert (tmp_path / "run").is_dir()
