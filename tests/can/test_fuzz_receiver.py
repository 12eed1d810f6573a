"""Fuzz the receive path: 120,000 hostile frames, no exception, every frame counted once."""

from __future__ import annotations

import random

import can

from hil.can.codec import BusDatabase, MessageCodec
from hil.can.supervision import BusReceiver, RxReason

FRAMES = 120_000


def hostile_frames(rng: random.Random, codecs: list[MessageCodec], n: int) -> list[can.Message]:
    """Good frames mixed with every kind of bad one, in a seeded order."""
    counters = {c.frame_id: 0 for c in codecs}
    real_ids = [c.frame_id for c in codecs]
    out = []
    for _ in range(n):
        kind = rng.random()
        codec = rng.choice(codecs)
        fid = codec.frame_id
        ext = codec.is_extended
        fd = codec.is_fd
        if kind < 0.30:  # good frame, next counter (sometimes one lost)
            counters[fid] = (counters[fid] + rng.choice((1, 1, 1, 2))) % 15
            values = {n: rng.uniform(-1e5, 1e5) for n in codec.signal_names}
            try:
                data = codec.encode(values, counters[fid])
            except ValueError:  # a multiplexer value the DBC does not define
                data = codec.encode({}, counters[fid])
        elif kind < 0.40:  # stale counter (repeat) or a jump
            data = codec.encode({}, (counters[fid] + rng.choice((0, 3, 7))) % 15)
        elif kind < 0.50:  # bad CRC
            data = codec.encode({}, counters[fid], corrupt_crc=True)
        elif kind < 0.65:  # random payload of the right length
            data = rng.randbytes(codec.length)
        elif kind < 0.80:  # random length 0-8 or 64 (FD), any real id
            length = rng.choice((*range(9), 12, 64))
            data = rng.randbytes(length)
            fd = length > 8 or rng.random() < 0.1
        elif kind < 0.90:  # random id, sometimes extended
            fid = rng.randrange(0x800) if rng.random() < 0.7 else rng.randrange(1 << 29)
            ext = fid > 0x7FF or rng.random() < 0.2
            data = rng.randbytes(rng.randrange(9))
            fd = False
        elif kind < 0.95:
            out.append(
                can.Message(
                    arbitration_id=fid,
                    is_extended_id=ext,
                    is_remote_frame=True,
                    dlc=rng.randrange(9),
                    is_fd=False,
                    check=False,
                )
            )
            continue
        else:
            out.append(
                can.Message(
                    is_error_frame=True,
                    arbitration_id=rng.choice(real_ids),
                    data=rng.randbytes(rng.randrange(9)),
                    check=False,
                )
            )
            continue
        out.append(
            can.Message(arbitration_id=fid, is_extended_id=ext, data=data, is_fd=fd, check=False)
        )
    return out


def fuzz(db: BusDatabase, seed: int, n: int) -> BusReceiver:
    codecs = list(db.codecs.values())
    rx_ids = [c.frame_id for c in codecs[::2]] + [c.frame_id for c in codecs if c.is_fd]
    receiver = BusReceiver("fuzz", db, dict.fromkeys(rx_ids))
    rng = random.Random(seed)
    t = 0
    for msg in hostile_frames(rng, codecs, n):
        t += rng.randrange(0, 2_000_000)
        result = receiver.accept(msg, t)
        if result is not None:
            codec, values = result
            assert set(values) <= set(codec.signal_names)
        if rng.random() < 0.05:
            receiver.poll(t)
    return receiver


def check_counts(receiver: BusReceiver, n: int) -> dict[str, int]:
    counts = receiver.counts
    rejected: dict[str, int] = counts["rejected"]  # type: ignore[assignment]
    assert counts["received"] == n
    assert counts["accepted"] + sum(rejected.values()) == n  # type: ignore[operator]
    assert set(rejected) <= {r.value for r in RxReason}
    per_message: dict[str, dict[str, object]] = counts["messages"]  # type: ignore[assignment]
    assert sum(m["accepted"] for m in per_message.values()) == counts["accepted"]  # type: ignore[misc]
    return rejected


def test_fuzz_default_bus(vehicle_db: BusDatabase, plant_db: BusDatabase) -> None:
    n = FRAMES // 3
    seen: set[str] = set()
    accepted = 0
    for seed, db in enumerate((vehicle_db, plant_db)):
        receiver = fuzz(db, seed, n)
        seen |= set(check_counts(receiver, n))
        accepted += receiver.accepted
        assert receiver.event_count  # validity did change along the way
    expected = {r.value for r in RxReason} - {
        "ok",
        "timeout",
        "fd_mismatch",
        "wrong_id_type",
        "undecodable",
        "malformed",  # only the bus side (recv raising, an unloggable frame) counts these
    }
    assert expected <= seen, expected - seen
    assert accepted > n // 10


def test_fuzz_fd_extended_motorola(motorola_db: BusDatabase) -> None:
    n = FRAMES - 2 * (FRAMES // 3)
    rejected = check_counts(fuzz(motorola_db, 7, n), n)
    assert {"fd_mismatch", "wrong_id_type", "bad_dlc", "bad_crc", "undecodable"} <= set(rejected)
