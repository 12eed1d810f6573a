"""The run's one lifetime (hil.scenario.run_parts.RunStack) and its start-up window
(hil.interrupts.starting_up): what every part of a run relies on when it is closed."""

from __future__ import annotations

import pytest

from hil import interrupts
from hil.scenario.run_parts import RunStack


def test_parts_close_in_reverse_and_all_close_whatever_one_raises() -> None:
    closed: list[str] = []

    def close(name: str, fail: bool = False) -> None:
        closed.append(name)
        if fail:
            raise OSError(f"{name}: No space left on device")

    with pytest.raises(OSError, match="trace: No space") as caught, RunStack() as stack:
        stack.close_with(close, "recorder", True)
        stack.close_with(close, "bench")
        stack.close_with(close, "trace", True)
    assert closed == ["trace", "bench", "recorder"]
    assert "recorder" not in str(caught.value)  # the first failure is the one reported


def test_a_close_that_fails_replaces_what_ended_the_run_and_none_hides_it() -> None:
    def fail() -> None:
        raise OSError("log: No space left on device")

    with pytest.raises(OSError, match="log"), RunStack() as stack:
        stack.close_with(fail)
        raise KeyboardInterrupt  # the run stopped; closing then failed: the disk is reported
    with pytest.raises(KeyboardInterrupt), RunStack() as stack:
        stack.close_with(lambda: None)
        raise KeyboardInterrupt


def test_signals_stop_the_start_up_at_once_and_are_held_after_it() -> None:
    with interrupts.deferred():
        with pytest.raises(KeyboardInterrupt), interrupts.starting_up():
            assert interrupts._at_once[0]
            raise KeyboardInterrupt  # as _note raises it for a signal while starting up
        assert not interrupts._at_once[0]  # closing the parts opened so far: held
        with interrupts.starting_up():
            pass
        assert not interrupts._at_once[0]  # the run's steps: held, taken between two steps
