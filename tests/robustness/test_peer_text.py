"""What an external TCU says (its name, a BYE reason, an ERROR line) is shown on one line.

The lock-step peer is data from anywhere: a BYE reason holding a newline and an escape sequence
printed the error across two lines and coloured the terminal.  The codec shows every character
that is not printable as its escape, so the bench's line stays one line whatever the TCU sends.
"""

from __future__ import annotations

import contextlib
import struct
import threading
from pathlib import Path

import pytest

from hil.cli import main
from hil.sil.client import (
    Bye,
    ErrorMessage,
    Hello,
    connect_socket,
    decode_message,
    encode_message,
    read_message,
)

HOSTILE = "{0}%s\n\x1b[31mred\r\tend"


@pytest.mark.parametrize(
    "message",
    [Bye(HOSTILE), ErrorMessage(7, HOSTILE), Hello(1_000_000, HOSTILE, ("vehicle",))],
)
def test_peer_text_is_printable(message: object) -> None:
    data = encode_message(message)  # type: ignore[arg-type]
    decoded = decode_message(data[4], data[5:])
    text = next(v for v in vars(decoded).values() if isinstance(v, str))
    assert text.isprintable(), text
    assert text == "{0}%s\\n\\x1b[31mred\\r\\tend"


def test_a_bye_reason_with_a_newline_and_an_escape_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sock_path = tmp_path / "t.sock"
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "scenario: s\nduration_s: 0.5\n"
        "tcu: {type: external, step_timeout_s: 30, connect_timeout_s: 30}\n"
        "timeline:\n  - {at_s: 0.0, selector: P}\n"
    )

    def leaving_tcu() -> None:
        with connect_socket(f"unix:{sock_path}", 30.0) as sock:
            sock.sendall(encode_message(Hello(10_000_000, "leaver", ("vehicle", "plant"))))
            read_message(sock)  # WELCOME
            read_message(sock)  # STEP 0
            reason = HOSTILE.encode()
            sock.sendall(struct.pack("<IBH", len(reason) + 3, 0x06, len(reason)) + reason)
            with contextlib.suppress(OSError):
                sock.recv(1)

    thread = threading.Thread(target=leaving_tcu, daemon=True)
    thread.start()
    out = tmp_path / "run"
    code = main(
        ["run", str(scenario), "--sil", f"unix:{sock_path}", "--out", str(out), "--no-plots"]
    )
    thread.join(30)
    assert not thread.is_alive()
    assert code == 2
    stderr = capsys.readouterr().err
    assert "\x1b" not in stderr and "\r" not in stderr
    err = [line for line in stderr.splitlines() if line.startswith("error")]
    assert len(err) == 1, stderr
    assert ": {0}%s\\n\\x1b[31mred\\r\\tend; run folder kept: " in err[0], err
    assert err[0].startswith("error: external TCU left at t = "), err
    # the next line is not the reason's tail
    assert not any(
        line.startswith("\\x1b") or "red" in line
        for line in stderr.splitlines()
        if not line.startswith("error")
    )
