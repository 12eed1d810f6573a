"""Every library check can fail (issue 13, Why bullet 5).

kickdown's "requested within 300 ms" reported 0 ms: the reference TCU asks for the downshift at
91.5 % pedal, before the 95 % trigger, so the check proved nothing.  A latency measured from an
event must see the reaction after the event, and a trigger must become true inside its window.
clutch_cmd_stop's limp home left the engine on the 5000 rpm fuel cut for about 3 s with open
clutches and passed; it now checks what a real TCU must do (keep the unloaded engine off it).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.resources import scenarios_dir
from hil.scenario.loader import load_scenario
from hil.scenario.runner import run_scenario
from hil.tcu.engine_guard import OpenEngineGuard
from tests.scenario.test_checks import run_checks


def test_a_reaction_before_its_trigger_fails() -> None:
    pedal = lambda t: min(100.0, max(15.0, 15.0 + (t - 2.0) * 850.0))  # noqa: E731
    target = lambda t: 3.0 if 15.0 + (t - 2.0) * 850.0 >= 91.5 else 4.0  # noqa: E731
    r = run_checks(
        "  - {name: late, eventually: tcu_gear_target < 4, after: pedal_pct > 95,"
        " within_ms: 300}\n"
        "  - {name: early, eventually: tcu_gear_target < 4, after: pedal_pct > 20,"
        " within_ms: 300}\n",
        {"pedal_pct": pedal, "tcu_gear_target": target},
    )
    assert not r["late"].passed
    assert "before what it is timed from" in r["late"].detail
    assert r["early"].passed and r["early"].value == pytest.approx(84.0, abs=1.5)


def test_a_latency_true_when_its_fault_starts_fails() -> None:
    r = run_checks(
        "  - {name: x, eventually: tcu_limp_home == 1, after_fault: f, within_ms: 200}\n",
        {"tcu_limp_home": lambda t: 1.0},
    )
    assert not r["x"].passed and "already true" in r["x"].detail


def test_a_trigger_already_true_when_its_window_opens_fails() -> None:
    r = run_checks(
        "  - {name: x, always: gear == 3, after: speed_kmh > 50, from_s: 2.0, within_ms: 500}\n"
        "  - {name: y, always: gear == 3, after: speed_kmh > 50, from_s: 0.5, within_ms: 500}\n",
        {"speed_kmh": lambda t: 30.0 * t, "gear": lambda t: 3.0},
    )
    assert not r["x"].passed and "was already true when its search window opened" in r["x"].detail
    assert r["y"].passed


def _run(tmp_path: Path, name: str, replace: tuple[str, str] | None = None) -> dict[str, object]:
    text = (scenarios_dir() / name).read_text(encoding="utf-8")
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace)
    path = tmp_path / Path(name).name
    path.write_text(text, encoding="utf-8")
    result = run_scenario(
        load_scenario(path),
        tmp_path / "run",
    )
    return {m.name: m for m in result.checks}


def test_kickdown_timed_from_95_percent_proves_nothing_and_fails(tmp_path: Path) -> None:
    checks = _run(
        tmp_path,
        "kickdown.yaml",
        ("    after: pedal_pct > 20\n    from_s: 13.0\n", "    after: pedal_pct > 95\n"),
    )
    check = checks["downshift requested within 300 ms of the kickdown"]
    assert not check.passed and check.value == 0.0  # type: ignore[attr-defined]


def test_limp_home_that_holds_the_engine_on_its_fuel_cut_fails(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The reference TCU without its open-clutch engine limit: the new checks catch it."""
    monkeypatch.setattr(OpenEngineGuard, "apply", lambda self, *args: None)
    checks = _run(tmp_path, "faults/clutch_cmd_stop.yaml")
    assert not checks["engine not held on the fuel cut"].passed  # type: ignore[attr-defined]
    assert not checks["engine limited while the drive is lost"].passed  # type: ignore[attr-defined]
