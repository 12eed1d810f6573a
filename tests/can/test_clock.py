"""Virtual clock determinism, the real-time clock's two ways of waiting (adaptive sleep-then-spin
and the older naps, on a fake clock), TimingStats percentiles against numpy on the same data,
and the process priority requests."""

from __future__ import annotations

import random

import numpy as np
import pytest

from hil.clock import Clock, RealTimeClock, TimingStats, VirtualClock

MS = 1_000_000


def run_virtual(clock: Clock, steps: int, step_ns: int) -> list[int]:
    seen = []
    deadline = clock.now_ns()
    for _ in range(steps):
        deadline += step_ns
        assert clock.wait_until(deadline) == 0
        seen.append(clock.now_ns())
    return seen


def test_virtual_clock_is_exact_and_deterministic() -> None:
    a = run_virtual(VirtualClock(), 1000, 333_333)
    b = run_virtual(VirtualClock(), 1000, 333_333)
    assert a == b
    assert a[-1] == 1000 * 333_333 and all(isinstance(t, int) for t in a)
    assert VirtualClock().is_virtual and not RealTimeClock().is_virtual


def test_virtual_clock_never_runs_backwards() -> None:
    clock = VirtualClock(start_ns=5 * MS)
    assert clock.wait_until(1 * MS) == 0 and clock.now_ns() == 5 * MS
    assert clock.advance(2 * MS) == 7 * MS
    with pytest.raises(ValueError):
        clock.advance(-1)


class FakeTime:
    """A monotonic clock that advances by ``tick_ns`` per reading and by the amount slept
    (plus ``oversleep_ns``): records every sleep request."""

    def __init__(self, tick_ns: int = 1_000, oversleep_ns: int = 0) -> None:
        self.t = 10**9
        self.tick_ns = tick_ns
        self.oversleep_ns = oversleep_ns
        self.sleeps: list[float] = []

    def clock_ns(self) -> int:
        self.t += self.tick_ns
        return self.t

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        if seconds > 0:
            self.t += int(seconds * 1e9) + self.oversleep_ns


def test_real_time_clock_naps_sleeps_to_margin_then_spins() -> None:
    fake = FakeTime(oversleep_ns=300_000)  # the OS wakes us 0.3 ms late
    clock = RealTimeClock(
        spin_margin_ns=1_500_000, wait="naps", clock_ns=fake.clock_ns, sleep=fake.sleep
    )
    start = clock.now_ns()
    deadline = start + 10 * MS
    lateness = clock.wait_until(deadline)
    long_sleeps = [s for s in fake.sleeps if s > 0]
    assert len(long_sleeps) == 1
    # asked to wake one margin (plus the time already read) before the deadline
    assert long_sleeps[0] * 1e9 <= 10 * MS - 1_500_000
    assert long_sleeps[0] * 1e9 >= 10 * MS - 1_500_000 - 5 * fake.tick_ns
    assert fake.sleeps.count(0) > 0  # then it spun (yielding)
    assert 0 <= lateness <= fake.tick_ns
    assert clock.now_ns() >= deadline


def test_real_time_clock_naps_short_wait_only_spins() -> None:
    fake = FakeTime()
    clock = RealTimeClock(
        spin_margin_ns=1_500_000, wait="naps", clock_ns=fake.clock_ns, sleep=fake.sleep
    )
    clock.wait_until(clock.now_ns() + 1 * MS)
    assert all(s == 0 for s in fake.sleeps)


def run_steps(clock: RealTimeClock, steps: int) -> list[int]:
    """Lateness of ``steps`` 1 ms waits on an absolute grid."""
    deadline = clock.now_ns()
    late = []
    for _ in range(steps):
        deadline += MS
        late.append(clock.wait_until(deadline))
    return late


def test_adaptive_wait_learns_how_late_the_os_wakes() -> None:
    """The OS wakes every sleep 0.3 ms late: the sleep ends earlier and earlier until the
    busy-wait covers the overshoot, then every step is on time (no naps, one sleep each)."""
    fake = FakeTime(oversleep_ns=300_000)
    clock = RealTimeClock(spin_margin_ns=500_000, clock_ns=fake.clock_ns, sleep=fake.sleep)
    assert clock.spin_ns == 100_000  # starts at the guard
    late = run_steps(clock, 200)
    assert late[0] > 150_000  # 0.3 ms overshoot, 0.1 ms of spin
    assert all(x <= fake.tick_ns for x in late[-100:])
    assert 300_000 <= clock.spin_ns <= 300_000 + RealTimeClock.SPIN_UP_NS
    assert all(s > 0 for s in fake.sleeps) and len(fake.sleeps) == 200
    # the last sleeps end one spin before the deadline
    assert fake.sleeps[-1] * 1e9 <= MS - 300_000


def test_adaptive_wait_spins_less_when_the_os_wakes_on_time() -> None:
    fake = FakeTime(oversleep_ns=0)
    clock = RealTimeClock(clock_ns=fake.clock_ns, sleep=fake.sleep)
    late = run_steps(clock, 150)
    assert clock.spin_ns == 0  # 1 µs less per punctual wake-up, down to 0
    assert all(x <= fake.tick_ns for x in late)
    assert fake.sleeps[-1] * 1e9 >= MS - 5 * fake.tick_ns  # it sleeps (nearly) to the deadline


def test_adaptive_wait_never_spins_more_than_the_margin() -> None:
    fake = FakeTime(oversleep_ns=190_000)
    clock = RealTimeClock(spin_margin_ns=150_000, clock_ns=fake.clock_ns, sleep=fake.sleep)
    run_steps(clock, 100)
    assert clock.spin_ns == 100_000  # overshoots beyond the margin are stalls: left alone
    fake.oversleep_ns = 140_000
    late = run_steps(clock, 100)
    assert 140_000 <= clock.spin_ns <= 150_000  # within it: up to cover it, no further
    assert all(x <= fake.tick_ns for x in late[-50:])


def test_adaptive_wait_is_not_taught_by_stalls() -> None:
    """A preempted sleep (5 ms late) says nothing about timer slack: the spin stays short."""
    fake = FakeTime(oversleep_ns=0)
    clock = RealTimeClock(clock_ns=fake.clock_ns, sleep=fake.sleep)
    run_steps(clock, 150)
    assert clock.spin_ns == 0
    fake.oversleep_ns = 5 * MS
    run_steps(clock, 20)
    assert clock.spin_ns == 0


def test_real_time_clock_rejects_an_unknown_way_of_waiting() -> None:
    with pytest.raises(ValueError, match="adaptive"):
        RealTimeClock(wait="spin")


def test_real_time_clock_reports_lateness_when_called_late() -> None:
    fake = FakeTime()
    clock = RealTimeClock(clock_ns=fake.clock_ns, sleep=fake.sleep)
    fake.t += 7 * MS
    lateness = clock.wait_until(2 * MS)
    assert lateness >= 5 * MS and fake.sleeps == []


def test_real_time_clock_on_the_real_clock() -> None:
    clock = RealTimeClock(spin_margin_ns=500_000)
    deadline = clock.now_ns() + 2 * MS
    lateness = clock.wait_until(deadline)
    assert lateness >= 0 and clock.now_ns() >= deadline


def nearest_rank_us(samples_ns: list[int], q: float) -> float:
    floored_us = np.floor_divide(np.array(samples_ns), 1000)
    return float(np.percentile(floored_us, q * 100, method="inverted_cdf"))


def test_timing_stats_percentiles_match_numpy() -> None:
    rng = random.Random(3)
    samples = [int(rng.expovariate(1 / 40_000)) for _ in range(20_000)]
    samples += [rng.randrange(1_000_000, 5_000_000) for _ in range(150)]  # overruns
    stats = TimingStats(step_ns=MS)
    stats.extend(samples)
    d = stats.as_dict()
    assert d["samples"] == len(samples)
    assert d["lateness_p50_us"] == nearest_rank_us(samples, 0.5)
    assert d["lateness_p99_us"] == nearest_rank_us(samples, 0.99)
    assert d["lateness_max_us"] == max(samples) / 1000
    assert d["overruns"] == sum(s > MS for s in samples)
    assert d["within_100us_share"] == sum(s <= 100_000 for s in samples) / len(samples)


def test_timing_stats_small_known_set() -> None:
    stats = TimingStats(step_ns=MS)
    stats.extend([k * 1000 + 400 for k in range(1, 101)])  # 1.4 .. 100.4 us
    assert stats.percentile_ns(0.5) == 50_000
    assert stats.percentile_ns(0.99) == 99_000
    assert stats.percentile_ns(1.0) == 100_000
    assert stats.as_dict()["within_100us_share"] == 0.99  # 100.4 us is over


def test_timing_stats_beyond_histogram_and_bounded_memory() -> None:
    stats = TimingStats(step_ns=MS)
    size = len(stats._bins)
    stats.extend([10] * 10)
    stats.extend([250 * MS] * 90)  # beyond the 100 ms histogram
    assert stats.percentile_ns(0.5) == 250 * MS  # falls in the overflow: reports the max
    assert stats.percentile_ns(0.05) == 0
    assert len(stats._bins) == size
    assert stats.overruns == 90


def test_timing_stats_empty() -> None:
    d = TimingStats(step_ns=MS).as_dict()
    assert d["samples"] == 0 and d["lateness_p50_us"] is None and d["overruns"] == 0


def test_process_priority_refusals_are_one_line_each() -> None:
    """An unprivileged process asking for SCHED_FIFO and mlockall gets a line per refusal."""
    import subprocess
    import sys

    code = (
        "import ctypes, os, resource\n"  # everything imported before root is dropped
        "from hil.clock import ProcessPriority, apply_process_priority\n"
        "resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))\n"
        "resource.setrlimit(resource.RLIMIT_MEMLOCK, (0, 0))\n"
        "if os.geteuid() == 0:\n"
        "    os.setgid(65534); os.setuid(65534)\n"  # no privilege: the requests are refused
        "print('\\n'.join(apply_process_priority(ProcessPriority(50, True))))\n"
        "print(os.sched_getscheduler(0) == os.SCHED_OTHER)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    lines = done.stdout.splitlines()
    assert lines[-1] == "True"
    assert any(line.startswith("realtime: mlockall refused (") for line in lines)
    assert any(line.startswith("realtime: SCHED_FIFO priority 50 refused (") for line in lines)


def test_process_priority_checks_its_values() -> None:
    import pytest

    from hil.clock import ProcessPriority

    with pytest.raises(ValueError, match="1-99"):
        ProcessPriority(fifo_priority=0)
    with pytest.raises(ValueError, match="CPU"):
        ProcessPriority(cpus=())
    with pytest.raises(ValueError, match="100-100000"):
        ProcessPriority(slice_us=50)
    assert not ProcessPriority().any
    assert ProcessPriority(slice_us=100).any


def test_fair_slice_needs_no_privilege() -> None:
    """An unprivileged process gets its fair-scheduler slice (where the kernel shows it)."""
    import subprocess
    import sys

    code = (
        "import ctypes, os, platform\n"  # everything imported before root is dropped
        "from hil.clock import ProcessPriority, apply_process_priority\n"
        "if os.geteuid() == 0:\n"
        "    os.setgid(65534); os.setuid(65534)\n"
        "print('\\n'.join(apply_process_priority(ProcessPriority(slice_us=250))))\n"
        "try:\n"
        "    print([l.split()[-1] for l in open('/proc/self/sched') if 'se.slice' in l])\n"
        "except OSError:\n"
        "    print([])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    lines = done.stdout.splitlines()
    if not sys.platform.startswith("linux"):
        assert lines[0].startswith("realtime: fair-scheduler time slice 250 µs refused (")
        return
    assert lines[0] == "realtime: fair-scheduler time slice 250 µs"
    assert lines[1] in ("[]", "['250000']")  # se.slice exists from Linux 6.6 on


def _in_a_fresh_process(code: str) -> list[str]:
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )
    return done.stdout.splitlines()


def _slice_line() -> str:
    return (
        "try:\n"
        "    print([l.split()[-1] for l in open('/proc/self/sched') if 'se.slice' in l])\n"
        "except OSError:\n"
        "    print([])\n"
    )


def test_real_time_clock_asks_for_a_short_fair_slice_without_privilege() -> None:
    """The thread that constructs a real-time clock gets a 100 µs fair-scheduler slice (the
    bench's lever against a CPU-bound competitor), unprivileged; a fake clock asks nothing."""
    import sys

    code = (
        "import ctypes, os, platform, threading\n"  # everything imported before root is dropped
        "import hil.clock\n"
        "from hil.clock import RealTimeClock, set_fair_slice\n"
        "if os.geteuid() == 0:\n"
        "    os.setgid(65534); os.setuid(65534)\n"
        # a known start (a child inherits its parent's slice), not counted as asked for
        "set_fair_slice(3_000_000); hil.clock._SLICED_THREADS.clear()\n"
        "RealTimeClock(sleep=lambda s: None)\n"
        + _slice_line()
        + "RealTimeClock()\n"
        + _slice_line()
    )
    lines = _in_a_fresh_process(code)
    if not sys.platform.startswith("linux") or lines == ["[]", "[]"]:
        pytest.skip("the kernel does not show a task's fair-scheduler slice (Linux < 6.6)")
    assert lines[0] == "['3000000']"  # the fake clock asked for nothing
    assert lines[1] == "['100000']"


def test_real_time_clock_keeps_a_slice_asked_for_and_a_fifo_policy() -> None:
    """``--rt-slice`` (set first) wins over the clock's default, and a SCHED_FIFO thread is
    never put back under the fair scheduler by it."""
    import os
    import sys

    code = (
        "import os\n"
        "from hil.clock import ProcessPriority, RealTimeClock, apply_process_priority\n"
        "apply_process_priority(ProcessPriority(slice_us=250))\n"
        "RealTimeClock()\n" + _slice_line() + "try:\n"
        "    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))\n"
        "except OSError:\n"
        "    print('no fifo')\n"
        "else:\n"
        "    RealTimeClock()\n"
        "    print(os.sched_getscheduler(0) == os.SCHED_FIFO)\n"
    )
    lines = _in_a_fresh_process(code)
    if not sys.platform.startswith("linux") or lines[0] == "[]":
        pytest.skip("the kernel does not show a task's fair-scheduler slice (Linux < 6.6)")
    assert lines[0] == "['250000']"
    if os.geteuid() == 0:
        assert lines[1] in ("True", "no fifo")  # a container may refuse FIFO even to root
