"""The bench's loader and codec held to cantools on cantools' own ARXML, CAN FD, KCD and SYM files.

Every message cantools loads from them loads in the bench and encodes and decodes bit for bit as
cantools does (random raw values inside each signal's range, random payloads); every file
cantools refuses is refused in one :class:`DbcError` line naming the file.
"""

from __future__ import annotations

import math
import random
from pathlib import Path

import cantools
import pytest

from hil.can.codec import BusDatabase, MessageCodec, MessageSettings
from hil.can.e2e import E2EConfig
from hil.errors import DbcError
from tests.can.support import FILES

CANTOOLS = FILES / "cantools"
FILES_UNDER_TEST = sorted(
    path
    for pattern in ("arxml/*.arxml", "dbc/*.dbc", "kcd/*.kcd", "sym/*.sym")
    for path in CANTOOLS.glob(pattern)
)
ROUNDS = 40


def _cantools(path: Path) -> cantools.database.can.Database | None:
    try:
        db = cantools.database.load_file(str(path), strict=False)
    except Exception:
        return None
    assert isinstance(db, cantools.database.can.Database)
    return db


def _ids(paths: list[Path]) -> list[str]:
    return [str(p.relative_to(CANTOOLS)) for p in paths]


LOADED = [p for p in FILES_UNDER_TEST if _cantools(p) is not None]
REFUSED = [p for p in FILES_UNDER_TEST if _cantools(p) is None]


def test_the_files_cover_arxml_fd_and_refusals() -> None:
    """The set holds what the issue names: ARXML that loads and that cantools refuses, FD DBCs."""
    assert len([p for p in LOADED if p.suffix == ".arxml"]) >= 7
    assert len([p for p in REFUSED if p.suffix == ".arxml"]) >= 7
    fd = [m for p in LOADED for m in (_cantools(p) or cantools.db.Database()).messages if m.is_fd]
    assert len(fd) >= 8
    arxml_and_fd = [
        m
        for p in LOADED
        if p.suffix == ".arxml" or "fd" in p.name
        for m in (_cantools(p) or cantools.db.Database()).messages
    ]
    assert len(arxml_and_fd) == 26  # the count the issue measured


@pytest.mark.parametrize("path", REFUSED, ids=_ids(REFUSED))
def test_a_file_cantools_refuses_is_refused_in_one_line(path: Path) -> None:
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"{path}: "), text
    assert len(text) < 400


def _raw_range(codec: MessageCodec, name: str) -> tuple[int, int]:
    lay = codec.layouts[name]
    return lay.raw_lo, lay.raw_hi


def _random_values(codec: MessageCodec, rng: random.Random) -> dict[str, float]:
    """Physical values cantools and the bench both encode exactly: raw values inside the range
    the bench saturates to, on one multiplexer page."""
    msg = codec.cantools_message
    chosen: dict[str, int] = {}  # multiplexer signal -> the page chosen
    for sig in msg.signals:
        if sig.is_multiplexer:
            pages = sorted(
                {
                    i
                    for s in msg.signals
                    if s.multiplexer_signal == sig.name
                    for i in (s.multiplexer_ids or ())
                }
            )
            chosen[sig.name] = rng.choice(pages) if pages else 0
    out: dict[str, float] = {}
    for sig in msg.signals:
        ids = sig.multiplexer_ids
        if ids and chosen.get(sig.multiplexer_signal or "") not in ids:
            continue
        lay = codec.layouts[sig.name]
        if sig.is_float:
            out[sig.name] = float(rng.randint(-1000, 1000)) / 8
            continue
        if sig.is_multiplexer:
            raw = chosen[sig.name]
        else:
            lo, hi = _raw_range(codec, sig.name)
            raw = rng.randint(lo, hi)
            while raw in lay.reserved and hi > lo:
                raw = rng.randint(lo, hi)
        out[sig.name] = raw * lay.scale + lay.offset
    return out


def _codecs(path: Path) -> list[MessageCodec]:
    db = BusDatabase.load(path)
    ct = _cantools(path)
    assert ct is not None
    names = {m.name for m in ct.messages}
    framed = [c for c in db.codecs.values() if c.container is None]
    # the bench keys messages by frame id; cantools keeps several of one id by name
    assert {c.name for c in framed} <= names
    assert len(framed) == len({(m.frame_id, m.is_extended_frame) for m in ct.messages})
    contained = [c for c in db.codecs.values() if c.container is not None]
    assert len(contained) == sum(len(m.contained_messages or ()) for m in ct.messages)
    return [c for c in framed if not c.is_container] + contained


@pytest.mark.parametrize("path", LOADED, ids=_ids(LOADED))
def test_every_message_encodes_as_cantools_encodes(path: Path) -> None:
    rng = random.Random(path.name)
    for codec in _codecs(path):
        msg = codec.cantools_message
        carrier = codec.container or msg  # a contained PDU travels in its container's frames
        assert codec.length == msg.length and codec.is_fd == carrier.is_fd, codec.name
        assert codec.frame_id == carrier.frame_id
        assert codec.is_extended == carrier.is_extended_frame
        for _ in range(ROUNDS):
            values = _random_values(codec, rng)
            expected = msg.encode(values, strict=False, padding=False)
            assert codec.encode(values) == expected, (codec.name, values)


@pytest.mark.parametrize("path", LOADED, ids=_ids(LOADED))
def test_every_message_decodes_as_cantools_decodes(path: Path) -> None:
    rng = random.Random(path.name)
    for codec in _codecs(path):
        msg = codec.cantools_message
        for _ in range(ROUNDS):
            data = rng.randbytes(codec.length)
            try:
                expected = msg.decode(data, decode_choices=False, allow_truncated=False)
            except cantools.database.DecodeError:
                with pytest.raises(ValueError):
                    codec.decode(data)
                continue
            assert isinstance(expected, dict)
            got = codec.decode(data)
            assert set(got) == set(expected), codec.name
            raws = msg.decode(data, decode_choices=False, scaling=False)
            assert isinstance(raws, dict)
            for name, value in expected.items():
                assert isinstance(value, (int, float))
                lay = codec.layouts[name]
                if math.isnan(got[name]):  # a reserved raw value (Init / Error / SNA)
                    assert raws[name] in lay.reserved or math.isnan(value), (codec.name, name)
                else:
                    assert got[name] == pytest.approx(value, rel=1e-12, abs=1e-12), (
                        codec.name,
                        name,
                    )


def test_arxml_cycle_times_units_and_value_tables_reach_the_codec() -> None:
    db = BusDatabase.load(CANTOOLS / "arxml" / "system-4.2.arxml")
    assert db.format == "arxml" and db.bitrate == 500_000 and db.data_bitrate == 2_000_000
    message2 = db.by_name("Message2")
    assert message2.cycle_time_ms == 200 and message2.is_fd and message2.is_extended
    signal1 = db.cantools_signal("Message1", "signal1")
    assert signal1.unit == "m"
    assert dict(db.cantools_signal("Message2", "signal4").choices or {}) == {1: "one", 2: "two"}


def test_an_arxml_e2e_profile_the_layout_cannot_take_is_refused_for_a_mapped_message() -> None:
    """cantools' Message1 is 'Profile2' with a 16-bit counter in byte 0: P02 cannot protect
    it.  Mapped, that is one line naming the message; unmapped (the database alone), the
    message loads unprotected and a warning says so."""
    path = CANTOOLS / "arxml" / "system-4.2.arxml"
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"Message1": MessageSettings()})
    text = str(info.value)
    assert "\n" not in text and "message Message1" in text and "autosar_p02" in text, text
    said: list[str] = []
    db = BusDatabase.load(path, warn=said.append)
    assert db.by_name("Message1").e2e is None
    assert any("Message1" in line and "unprotected" in line for line in said), said
    off = E2EConfig(profile="none")  # the map's own setting wins: none switches it off
    db = BusDatabase.load(path, messages={"Message1": MessageSettings(e2e=off)})
    assert db.by_name("Message1").e2e is None


def test_a_secoc_message_the_map_uses_is_refused_naming_it() -> None:
    path = CANTOOLS / "arxml" / "system-4.2.arxml"
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"Message3": MessageSettings()})
    text = str(info.value)
    assert "\n" not in text and "message Message3" in text and "SecOC" in text, text
    assert "KnockKnock" in text
    # unmapped, it loads (decoding what others send is harmless)
    assert BusDatabase.load(path, messages={}).by_name("Message3").name == "Message3"


def test_a_container_pdu_the_map_uses_is_refused_naming_its_pdus() -> None:
    path = CANTOOLS / "arxml" / "system-4.2.arxml"
    with pytest.raises(DbcError) as info:
        BusDatabase.load(path, messages={"OneToContainThemAll": MessageSettings()})
    text = str(info.value)
    assert "\n" not in text and "container PDU" in text and "message2" in text, text
