"""The multiplexed Mech_Messwerte_01: each page encodes and decodes its own signals (through
cantools, with the VW CRC over the packed payload), and on the bench every page should go out
in turn at the message's cycle."""

from __future__ import annotations

import itertools

import pytest

from hil.bench import Bench, BenchConfig
from hil.can.codec import BusDatabase
from hil.clock import VirtualClock
from tests.bench.fake_tcu import FakeTcu
from tests.foreign.conftest import FOREIGN_MAP
from tests.foreign.test_foreign_bench import foreign_commands

MS = 1_000_000
PAGES = {
    0: ("MX_MW_T_Oel", "MX_MW_p_System"),
    1: ("MX_MW_T_K1", "MX_MW_p_K1"),
    2: ("MX_MW_T_K2", "MX_MW_p_K2"),
}
VALUES = {
    "MX_MW_T_Oel": 91.37,
    "MX_MW_p_System": 12.345,
    "MX_MW_T_K1": 153.21,
    "MX_MW_p_K1": 3.21,
    "MX_MW_T_K2": 88.88,
    "MX_MW_p_K2": 0.456,
}


@pytest.mark.parametrize("page", sorted(PAGES))
def test_each_page_round_trips(mechatronik_db: BusDatabase, page: int) -> None:
    codec = mechatronik_db.by_name("Mech_Messwerte_01")
    assert codec.uses_cantools
    data = codec.encode({**VALUES, "MX_MW_Seite": page}, 11)
    assert codec.check_e2e(data) == (True, 11)
    decoded = codec.decode(data)
    assert decoded["MX_MW_Seite"] == page
    carried = {n for n in decoded if n.startswith("MX_MW_") and n != "MX_MW_Seite"}
    assert carried == set(PAGES[page])
    for name in PAGES[page]:
        assert decoded[name] == pytest.approx(VALUES[name], abs=codec.layouts[name].scale / 2)


def test_an_undefined_page_is_a_value_error(mechatronik_db: BusDatabase) -> None:
    codec = mechatronik_db.by_name("Mech_Messwerte_01")
    with pytest.raises(ValueError, match="Mech_Messwerte_01"):
        codec.encode({"MX_MW_Seite": 7}, 0)


def test_the_bench_sends_every_page_in_turn() -> None:
    with Bench(BenchConfig(signal_map=FOREIGN_MAP, run_tag="mux-pages"), VirtualClock()) as b:
        tcu = FakeTcu(b, foreign_commands())
        b.add_node(tcu)
        b.run(200 * MS)
        tcu.close()
    codec = b.map.buses["plant"].db.by_name("Mech_Messwerte_01")
    frames = [(t, codec.decode(d)) for t, bus, fid, d in tcu.received if fid == codec.frame_id]
    assert {t2 - t1 for (t1, _), (t2, _) in itertools.pairwise(frames)} == {20 * MS}
    pages = [int(v["MX_MW_Seite"]) for _, v in frames]
    assert pages[:6] == [0, 1, 2, 0, 1, 2]
