"""Signal names: the row reader of the trace gives what the single getters give."""

from __future__ import annotations

import math

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.scenario.signals import SignalNames

MS = 1_000_000


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or (a == b and type(a) is type(b))


def test_the_row_reader_reads_every_source_in_the_order_asked() -> None:
    with Bench(BenchConfig(run_tag="row-reader"), VirtualClock()) as bench:
        names = SignalNames(bench.map.observed_names(), bench.map.received_names())
        observed = sorted(bench.map.observed_names())
        received = sorted(bench.map.received_names())
        wanted = [
            "speed_kmh",  # derived, computed alone
            "gear",
            "truth.engine_speed_rpm",
            "inputs.pedal_pct",  # a run of one field
            "sensors.line_pressure_bar",
            "sensors.oil_temp_c",
            "engine_speed_rpm",  # a holder seen again after another
            "pedal_pct",
            f"valid.{received[0]}",
            *observed[:2],
            "clutch1_locked",
            observed[-1],
        ]
        read_row = names.row_reader(bench, wanted)
        getters = names.getters(bench, wanted)
        bench.inputs.pedal_pct = 40.0
        bench.observed[observed[-1]] = 3.0
        for _ in range(5):
            bench.run(10 * MS)
            row = read_row()
            expected = [getters[n]() for n in wanted]
            assert len(row) == len(wanted)
            assert all(_same(a, b) for a, b in zip(row, expected, strict=True)), (row, expected)
        assert row[wanted.index("pedal_pct")] == 40.0
        assert row[wanted.index(observed[-1])] == 3.0
        assert row[0] == bench.plant.truth.vehicle_speed_mps * 3.6
        assert names.row_reader(bench, [])() == []
        assert names.row_reader(bench, ["gear"])() == [bench.plant.truth.gear]
