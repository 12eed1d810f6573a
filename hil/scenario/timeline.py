"""Play a scenario's driver and road timeline into the plant's inputs, step by step.

:meth:`TimelinePlayer.apply` is called every bench step with the time the *next* step starts
from; between changes it compares one number, and during a ramp it writes one float per ramping
input.  Ramps start from whatever the input held when the ramp began (so ``pedal_pct: 0,
ramp_s: 0.5`` releases the pedal from wherever it was).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .model import InputChange

__all__ = ["TimelinePlayer"]


@dataclass
class _Ramp:
    channel: str
    start_ns: int
    end_ns: int
    start_value: float
    end_value: float


class TimelinePlayer:
    """Applies :class:`InputChange` s to an object with the plant input fields."""

    def __init__(
        self,
        changes: Sequence[InputChange],
        initial: Sequence[tuple[str, float]] = (),
        *,
        defaults: Mapping[str, float] | None = None,
    ) -> None:
        self._changes = tuple(sorted(changes, key=lambda c: c.at_ns))
        self._initial = tuple(initial)
        self._defaults = dict(defaults or {})
        """Where an input left at None means "the vehicle's own value" (adhesion), what a ramp
        on it starts from."""
        self._next = 0
        self._next_ns = self._changes[0].at_ns if self._changes else None
        self._ramps: list[_Ramp] = []
        self._due_ns: float = 0
        """From when :meth:`apply` has something to do: the next change, or every step while
        a ramp runs (0), or never (inf)."""

    def start(self, inputs: object) -> None:
        """Set the t = 0 values (call once, before the first step)."""
        for channel, value in self._initial:
            setattr(inputs, channel, _typed(channel, value))
        self.apply(inputs, 0)

    def apply(self, inputs: object, t_ns: int) -> None:
        """Bring ``inputs`` to their timeline values at ``t_ns`` (between changes, outside
        ramps: one comparison)."""
        if t_ns >= self._due_ns:
            self._update(inputs, t_ns)

    def _update(self, inputs: object, t_ns: int) -> None:
        if self._next_ns is not None and t_ns >= self._next_ns:
            self._fire(inputs, t_ns)
        if self._ramps:
            self._ramp(inputs, t_ns)
        if self._ramps:
            self._due_ns = 0
        else:
            self._due_ns = math.inf if self._next_ns is None else self._next_ns

    def _fire(self, inputs: object, t_ns: int) -> None:
        changes = self._changes
        i = self._next
        while i < len(changes) and changes[i].at_ns <= t_ns:
            c = changes[i]
            # a new change of a channel ends any ramp still running on it
            self._ramps = [r for r in self._ramps if r.channel != c.channel]
            if c.ramp_ns > 0:
                present = getattr(inputs, c.channel)
                if present is None:
                    present = self._defaults.get(c.channel, 0.0)
                start_value = float(present)
                self._ramps.append(
                    _Ramp(c.channel, c.at_ns, c.at_ns + c.ramp_ns, start_value, c.value)
                )
            else:
                setattr(inputs, c.channel, _typed(c.channel, c.value))
            i += 1
        self._next = i
        self._next_ns = changes[i].at_ns if i < len(changes) else None

    def _ramp(self, inputs: object, t_ns: int) -> None:
        finished = False
        for r in self._ramps:
            if t_ns >= r.end_ns:
                setattr(inputs, r.channel, r.end_value)
                finished = True
            else:
                share = (t_ns - r.start_ns) / (r.end_ns - r.start_ns)
                setattr(inputs, r.channel, r.start_value + (r.end_value - r.start_value) * share)
        if finished:
            self._ramps = [r for r in self._ramps if t_ns < r.end_ns]


def _typed(channel: str, value: float) -> float | int:
    """The lever and paddles are integer codes in :class:`~plant.interface.PlantInputs`."""
    if channel in ("selector", "paddle_up", "paddle_down", "ignition"):
        return int(value)
    return value
