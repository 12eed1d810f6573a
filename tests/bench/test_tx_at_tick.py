"""Transmit at the tick: frames due at t carry the previous step's state and leave first."""

from __future__ import annotations

import pytest

from hil.bench import Bench, BenchConfig
from hil.can.channels import open_bus
from hil.clock import VirtualClock

MS = 1_000_000


def _engine_speed_frames(tx_at_tick: bool, tag: str) -> list[tuple[float, float, float]]:
    """Per step with an ENG frame: (engine speed sent, sensor before the step, sensor after)."""
    config = BenchConfig(run_tag=tag, tx_at_tick=tx_at_tick)
    with Bench(config, VirtualClock()) as bench:
        sm = next(
            s
            for bus in bench.map.buses.values()
            for s in bus.send
            if any(q == "engine_speed_rpm" for _, q in s.signals)
        )
        signal = next(sig for sig, q in sm.signals if q == "engine_speed_rpm")
        bus_name = next(n for n, b in bench.map.buses.items() if sm in b.send)
        listener = open_bus(bench.bus_specs[bus_name])
        bench.inputs.pedal_pct = 100.0  # clutches open: the engine runs up every step
        rows = []
        try:
            for k in range(1, 200):
                before = bench.plant.sensors().engine_speed_rpm
                bench.step_to(k * MS)
                after = bench.plant.sensors().engine_speed_rpm
                while (msg := listener.recv(0)) is not None:
                    if msg.arbitration_id == sm.codec.frame_id:
                        sent = sm.codec.decode(bytes(msg.data))[signal]
                        rows.append((sent, before, after))
        finally:
            listener.shutdown()
    return rows


@pytest.mark.parametrize("tx_at_tick", [True, False])
def test_frames_carry_the_state_of_their_side_of_the_step(tx_at_tick: bool) -> None:
    rows = _engine_speed_frames(tx_at_tick, f"tick-{tx_at_tick}")
    changing = [r for r in rows if r[1] != r[2]]
    assert len(changing) >= 5  # the engine speed moves within those steps: the test can fail
    for sent, before, after in rows:
        assert sent == pytest.approx(before if tx_at_tick else after, abs=1e-6)
