"""A ``can: delay`` keeps a message's frames in order, also when the fault ends.

While the fault lasts every frame of the message leaves ``delay_ms`` late; when it ends, the
fresh frames used to go out at once, overtaking the delayed ones still held, so the receiver
saw counter errors the fault never asked for.  Now a fresh frame waits behind the frames still
delayed and leaves with the last of them (a queue that drains), on the send side (bench to TCU)
and on the receive side (TCU to bench) alike.
"""

from __future__ import annotations

import itertools

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.faults import CanFault, Window
from tests.bench.fake_tcu import FakeTcu, commands

MS = 1_000_000


def test_a_sent_message_keeps_its_order_when_the_delay_ends() -> None:
    fault = CanFault("delay", "vehicle", Window(100 * MS, 200 * MS), message="ENG_1", delay_ms=35)
    with Bench(BenchConfig(run_tag="delay-order-tx"), VirtualClock(), faults=[fault]) as bench:
        eng_1 = bench.map.buses["vehicle"].db.by_name("ENG_1")
        tcu = FakeTcu(bench, commands())  # it hears the vehicle bus: the receiver here
        bench.add_node(tcu)
        bench.run(400 * MS)
        tcu.close()
    heard = [(t, data) for t, bus, frame_id, data in tcu.received if frame_id == eng_1.frame_id]
    counters = [data[1] & 0x0F for _, data in heard]  # ENG_1_Counter: bits 8..11
    assert eng_1.e2e is not None
    modulo = eng_1.e2e.counter_modulo
    assert len(counters) == 40  # every frame of the 400 ms (10 ms cycle), none lost
    assert all((b - a) % modulo == 1 for a, b in itertools.pairwise(counters)), counters
    times = [t // MS for t, _ in heard]
    # sent at 1, 11, ..., 91; the frames of 101..191 heard 35 ms late; the fresh ones of 201,
    # 211 and 221 wait for the last delayed one (191 + 35 = 226) and leave with it, in order
    assert times[:10] == list(range(1, 100, 10))
    assert times[10:20] == [t + 35 for t in range(101, 200, 10)]
    assert times[20:23] == [226, 226, 226]
    assert times[23:] == list(range(231, 400, 10))


def test_a_received_message_keeps_its_order_when_the_delay_ends() -> None:
    # 15 ms late: within TCU_RAIL_CMD's 30 ms timeout, so only an overtaking frame could make
    # the bench's supervision see something wrong
    fault = CanFault(
        "delay", "plant", Window(150 * MS, 200 * MS), message="TCU_RAIL_CMD", delay_ms=15
    )
    with Bench(BenchConfig(run_tag="delay-order-rx"), VirtualClock(), faults=[fault]) as bench:
        tcu = FakeTcu(bench, commands())
        bench.add_node(tcu)
        bench.run(400 * MS)
        tcu.close()
        rail = bench.rx_counts()["plant"]["messages"]["TCU_RAIL_CMD"]  # type: ignore[index]
        events = [e for e in bench.events if e.message == "TCU_RAIL_CMD" and not e.valid]
    sent = sum(1 for _, bus, frame_id, _ in tcu.sent if frame_id == 0x290)
    assert events == []  # no counter error, no timeout
    assert rail["accepted"] == sent  # every frame, each in its turn
