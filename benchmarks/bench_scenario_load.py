"""Loading a huge scenario: time and peak memory beside bare PyYAML on the same text.

A scenario with ``--entries`` timeline entries (default 40,000, about 1.4 MB; ``--fill-cap``
makes as many as fit under the scenario size cap) is generated into a temporary file and loaded,
in this one process, by:

* ``hil load_scenario``: this tree's whole load (read, compose with the guards, validate, the
  :class:`~hil.scenario.model.Scenario` with every timeline change), libyaml events when
  PyYAML has them;
* ``hil compose``: only the guarded composition into line-tracking values, libyaml events;
* ``hil compose, pure``: the same composition on PyYAML's pure-Python parser (what runs where
  libyaml is missing, and for a file libyaml refuses);
* the peers, bare PyYAML on the same text with no guards and no line numbers:
  ``yaml.load(text, Loader=yaml.CSafeLoader)`` and ``yaml.load(text, Loader=yaml.SafeLoader)``.

Time is CPU time (``time.process_time``), the best of ``--repeat`` loads; peak memory is
tracemalloc's peak over one more load (tracemalloc off while timing).  Only the ratios mean
something on a shared machine.

    python benchmarks/bench_scenario_load.py [--entries 40000] [--fill-cap] [--repeat 3]
"""

from __future__ import annotations

import argparse
import gc
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import yaml

from hil.scenario.loader import load_scenario
from hil.scenario.source import MAX_SCENARIO_BYTES, load_yaml_text

_HEAD = "scenario: big_timeline\nduration_s: {duration}\ntimeline:\n"
_TAIL = (
    "checks:\n  - name: engine never stalls\n    never: engine_speed_rpm < 500\n    from_s: 1.0\n"
)


def timeline_entry(i: int) -> str:
    """Entry ``i`` of the generated drive: every 100 ms a pedal change, some ramped, a lever
    change now and then (a typical recorded drive replayed as a timeline)."""
    at = i / 10
    if i % 50 == 0:
        return f"  - {{at_s: {at:.1f}, selector: {'D' if i % 100 == 0 else 'S'}}}\n"
    if i % 7 == 0:
        return f"  - {{at_s: {at:.1f}, pedal_pct: {(i * 37) % 100}, ramp_s: 0.05}}\n"
    return f"  - {{at_s: {at:.1f}, pedal_pct: {(i * 37) % 100}.5}}\n"


def scenario_text(entries: int) -> str:
    body = "".join(timeline_entry(i) for i in range(entries))
    return _HEAD.format(duration=entries // 10 + 1) + body + _TAIL


def entries_under_cap() -> int:
    """The most entries whose generated file stays within :data:`MAX_SCENARIO_BYTES`."""
    per_entry = len(scenario_text(10_000)) / 10_000
    n = int(MAX_SCENARIO_BYTES / per_entry)
    while len(scenario_text(n).encode()) > MAX_SCENARIO_BYTES:
        n -= 1_000
    return n


def measure(load: Callable[[], object], repeat: int) -> tuple[float, int]:
    """(best CPU seconds of ``repeat`` loads, tracemalloc peak bytes of one more)."""
    best = float("inf")
    for _ in range(repeat):
        gc.collect()
        t0 = time.process_time()
        load()
        best = min(best, time.process_time() - t0)
    gc.collect()
    tracemalloc.start()
    try:
        load()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return best, peak


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--entries", type=int, default=40_000)
    parser.add_argument("--fill-cap", action="store_true", help="as many entries as the cap")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    entries = entries_under_cap() if args.fill_cap else args.entries
    text = scenario_text(entries)
    size = len(text.encode())
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "big_timeline.yaml"
        path.write_text(text, encoding="utf-8")
        scenario = load_scenario(path)
        print(
            f"{entries:,} timeline entries, {size / 1e6:.2f} MB "
            f"(cap {MAX_SCENARIO_BYTES / 1e6:.2f} MB); {len(scenario.changes):,} changes; "
            f"libyaml {'yes' if getattr(yaml, '__with_libyaml__', False) else 'no'}"
        )
        cases: list[tuple[str, Callable[[], object]]] = [
            ("hil load_scenario", lambda: load_scenario(path)),
            ("hil compose", lambda: load_yaml_text(text, str(path))),
            ("hil compose, pure", lambda: load_yaml_text(text, str(path), libyaml=False)),
            ("peer yaml.load CSafeLoader", lambda: yaml.load(text, Loader=yaml.CSafeLoader)),
            ("peer yaml.load SafeLoader", lambda: yaml.load(text, Loader=yaml.SafeLoader)),
        ]
        if not getattr(yaml, "__with_libyaml__", False):
            cases = [c for c in cases if "CSafeLoader" not in c[0]]
        results = {name: measure(load, args.repeat) for name, load in cases}
    peer_s, peer_b = results.get("peer yaml.load CSafeLoader", results["peer yaml.load SafeLoader"])
    print(f"{'':28s} {'CPU s':>7s} {'x peer':>7s} {'peak MB':>8s} {'x peer':>7s} {'x file':>7s}")
    for name, (seconds, peak) in results.items():
        print(
            f"{name:28s} {seconds:7.2f} {seconds / peer_s:7.2f} {peak / 1e6:8.1f} "
            f"{peak / peer_b:7.2f} {peak / size:7.1f}"
        )
    print("(x peer: against bare yaml.load with CSafeLoader, measured above in this run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
