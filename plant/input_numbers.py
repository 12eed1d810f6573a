"""The one rule for a number read from an input file: 0, or between 1e-15 and 1e15 in magnitude.

Every file the bench reads (scenario, campaign, signal map, TCU map, calibration, vehicle file,
the numbers of a DBC, the timestamps of a log to replay) holds numbers that end up as integer
nanoseconds, raw CAN values, loop bounds or array sizes.  ``1e300`` seconds overflows the
nanoseconds, ``1e-320`` as a scale makes every raw value infinite, a 400-digit integer cannot
become a float at all, NaN compares false with every limit: each gave a traceback or a silent
nonsense somewhere downstream.  So each reader applies :func:`number_problem` where it turns
text into numbers (the YAML scalar, the DBC signal, the log frame) and reports the one line.

It lives at the bottom of the layers, in ``plant``, because the plant's vehicle loader uses it
and the plant imports nothing of ``hil``; ``hil``'s readers import it from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import yaml

__all__ = [
    "MAX_NUMBER",
    "MIN_NUMBER",
    "RANGE_TEXT",
    "NumberRangeError",
    "bound_numbers",
    "number_problem",
    "number_text",
]

MAX_NUMBER = 1e15
MIN_NUMBER = 1e-15
RANGE_TEXT = f"numbers lie between {MIN_NUMBER:g} and {MAX_NUMBER:g} in magnitude, or are 0"


def number_text(value: int | float) -> str:
    """``value`` as an error line shows it: a 400-digit integer by its first digits."""
    if isinstance(value, int) and not isinstance(value, bool):
        digits = str(abs(value)) if abs(value) < 10**4000 else ""
        if not digits or len(digits) > 20:
            sign = "-" if value < 0 else ""
            shown = digits[:12] if digits else "?"
            count = f"{len(digits)} digits" if digits else "over 4000 digits"
            return f"{sign}{shown}... ({count})"
        return str(value)
    return f"{value:g}"


def number_problem(value: object, *, limit: float = MAX_NUMBER) -> str | None:
    """None if ``value`` is a number an input file may hold (or not a number at all: types are
    the caller's business), else the reason in a few words (``the number 1e+300 is out of
    range (...)``).  ``limit`` raises the upper bound for a value that may legitimately be
    larger (a 64-bit DBC signal's maximum); the lower one stays."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value} is not a finite number"
    if isinstance(value, int):
        if -limit <= value <= limit:  # an int compared with a float: exact, never converted
            return None
    else:
        magnitude = abs(value)
        if not (magnitude > limit or 0.0 < magnitude < MIN_NUMBER):
            return None
    shown = RANGE_TEXT if limit == MAX_NUMBER else f"{RANGE_TEXT}; here at most {limit:g}"
    return f"the number {number_text(value)} is out of range ({shown})"


class NumberRangeError(yaml.MarkedYAMLError):
    """A YAML number :func:`number_problem` refuses, at the mark where it is written."""


def _bounded(construct: Callable[[Any, yaml.ScalarNode], Any]) -> Callable[..., Any]:
    def constructor(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
        problem: str | None
        try:
            value = construct(loader, node)
        except ValueError:  # an integer of thousands of digits (Python's conversion limit)
            value, problem = None, "a number too long to read"
        else:
            problem = number_problem(value)
        if problem is not None:
            raise NumberRangeError(problem=problem, problem_mark=node.start_mark)
        return value

    return constructor


def bound_numbers(loader: type[yaml.SafeLoader]) -> None:
    """Make ``loader`` (a SafeLoader subclass) refuse, with :class:`NumberRangeError`, every
    int or float scalar :func:`number_problem` refuses (``.nan``, ``.inf``, ``1e300``,
    ``1e-320``, 400 digits)."""
    constructor = yaml.constructor.SafeConstructor
    loader.add_constructor("tag:yaml.org,2002:int", _bounded(constructor.construct_yaml_int))
    loader.add_constructor("tag:yaml.org,2002:float", _bounded(constructor.construct_yaml_float))
