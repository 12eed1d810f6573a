"""The minimal independent TCU (python-can + cantools only) drives the bench in virtual time."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import cantools

from hil.bench import Bench, BenchConfig
from hil.can.channels import open_bus
from hil.clock import VirtualClock

ROOT = Path(__file__).resolve().parents[2]
MS = 1_000_000


def _minimal_tcu_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location(
        "minimal_tcu", ROOT / "examples" / "minimal_tcu.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["minimal_tcu"] = module
    spec.loader.exec_module(module)
    return module


def test_minimal_tcu_imports_nothing_of_dct_hil() -> None:
    source = (ROOT / "examples" / "minimal_tcu.py").read_text()
    assert "import hil" not in source and "from hil" not in source
    assert "plant" not in [
        line.split()[1] for line in source.splitlines() if line.startswith(("import ", "from "))
    ]


def test_minimal_tcu_launches_and_shifts_1_2_3() -> None:
    module = _minimal_tcu_module()
    dbs = {
        name: cantools.database.load_file(ROOT / "dbc" / f)
        for name, f in (("vehicle", "vehicle.dbc"), ("plant", "plant_io.dbc"))
    }
    with Bench(BenchConfig(run_tag="minimal-virtual"), VirtualClock()) as bench:
        tcu = module.MinimalTcu(buses={n: open_bus(s) for n, s in bench.bus_specs.items()}, dbs=dbs)
        bench.add_node(tcu)
        bench.inputs.selector = 3
        bench.inputs.brake_pressure_bar = 30.0
        gears: list[int] = []
        for ms in range(10_000):
            if ms == 800:
                bench.inputs.brake_pressure_bar = 0.0
            if ms == 1000:
                bench.inputs.pedal_pct = 30.0
            bench.run(MS)
            gear = bench.plant.truth.gear
            if gear and (not gears or gears[-1] != gear):
                gears.append(gear)
        for bus in tcu.buses.values():
            bus.shutdown()
        assert gears == [1, 2, 3]
        assert bench.plant.truth.vehicle_speed_mps * 3.6 > 30.0
        assert all(e.valid for e in bench.events)  # its frames were never rejected
        assert sum(c["rejected"] for c in bench.frame_counts().values()) == 0
