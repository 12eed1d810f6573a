"""Bench time: one injected clock object, virtual or real, and timing statistics.

Logic never reads the wall clock; it asks its :class:`Clock`.  Time is an integer number of
nanoseconds since the start of the run, so virtual runs are exact and deterministic and floats
appear only at the edges (logs, reports).  As in simpy, the real-time clock differs from the
virtual one only in how it waits: :class:`VirtualClock` jumps to a deadline, while
:class:`RealTimeClock` sleeps until shortly before it and spins the rest of the way, because
``time.sleep`` on a desktop OS overshoots by 0.1-1 ms (and now and then by far more).
"""

from __future__ import annotations

import os
import sys
import threading
import time
from array import array
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Protocol

__all__ = [
    "Clock",
    "ProcessPriority",
    "RealTimeClock",
    "TimingStats",
    "VirtualClock",
    "apply_process_priority",
    "default_fair_slice",
    "set_fair_slice",
    "set_timer_slack",
]


class Clock(Protocol):
    """What the bench and the TCU need from time."""

    is_virtual: bool

    def now_ns(self) -> int:
        """Nanoseconds since the start of the run."""
        ...

    def wait_until(self, deadline_ns: int) -> int:
        """Return once ``now_ns() >= deadline_ns``; how late that was, in ns (>= 0)."""
        ...


class VirtualClock:
    """Integer virtual time that moves only when told: deterministic and as fast as the CPU."""

    is_virtual = True

    def __init__(self, start_ns: int = 0) -> None:
        self._now = int(start_ns)

    def __repr__(self) -> str:
        return f"VirtualClock(now_ns={self._now})"

    def now_ns(self) -> int:
        return self._now

    def wait_until(self, deadline_ns: int) -> int:
        """Jump forward to ``deadline_ns`` (never backwards); always on time (0)."""
        if deadline_ns > self._now:
            self._now = deadline_ns
        return 0

    def advance(self, delta_ns: int) -> int:
        """Move time forward by ``delta_ns``; the new time."""
        if delta_ns < 0:
            raise ValueError("a virtual clock never runs backwards")
        self._now += delta_ns
        return self._now


class RealTimeClock:
    """Monotonic time (``time.perf_counter_ns``) with t = 0 at construction.

    How :meth:`wait_until` waits is ``wait``:

    * ``"adaptive"`` (the default): one sleep (``time.sleep``, an absolute
      ``clock_nanosleep`` on Linux) to ``spin`` before the deadline, then a busy-wait without a
      system call for the rest.  ``spin`` follows the OS's wake-up overshoot: after each sleep
      it moves up by 9 µs when the sleep woke later than ``spin`` would have covered and down
      by 1 µs otherwise, so it settles near the overshoot's 90th percentile, between 0 and
      ``spin_margin_ns`` (starting at ``spin_guard_ns``).  An overshoot beyond the margin is a
      stall (the process was preempted), which no spin within the margin would have covered:
      it leaves ``spin`` alone, so a loaded machine does not make the bench spin more (and so
      lose more of the CPU to the scheduler's fairness).  On a quiet machine with 1 µs of timer
      slack that is a few tens of µs of spinning per wait.
    * ``"naps"`` (what the bench did before 2026-12-16): sleep until ``spin_margin_ns`` before
      the deadline, then yield in short naps (``sleep(0)``) until ``spin_guard_ns`` before it,
      and busy-wait the rest.

    Why adaptive: a process that spins is no sleeper to the Linux scheduler.  Measured on a
    loaded 2-core VM (``benchmarks/bench_realtime.py``): the naps' 300 µs of yielding and
    spinning per 1 ms step made the bench use ≈ 0.3 core more than its work, and under
    contention the fair scheduler (EEVDF) then let a CPU-bound competitor run first when the
    bench woke, while python-can's ``send_periodic`` (threads that only sleep to absolute
    times) kept its schedule.  ``time.sleep``'s overshoot there is p50 ≈ 85 µs, p99 ≈ 250 µs
    with Linux's default 50 µs timer slack (p50 ≈ 40 µs, p99 ≈ 200 µs with 1 µs), hence
    ``timer_slack_ns``: on Linux the constructing thread's timer slack is set to it (the thread
    that waits; None leaves it alone).  ``clock_ns`` and ``sleep`` are injectable for tests.

    ``fair_slice_ns`` (100 µs; None leaves it alone): the constructing thread asks Linux's fair
    scheduler for that time slice (:func:`default_fair_slice`: not when the thread runs under
    another policy, SCHED_FIFO say, nor when a slice was asked for already, ``--rt-slice``).
    Why by default (2026-12-24, ``benchmarks/bench_realtime.py``, load 0.8-1.8 beside one
    CPU-bound competitor, three runs each, alternating): with the kernel's default slice a
    waking bench waited for the competitor's slice to end and kept 88.6-90.6 % of its frames
    within 100 µs against ``send_periodic``'s 92.9-94.6 % (step lateness p99 2.9-3.0 ms, 4.5-5.3
    % of steps overrun); with 100 µs, 98.4-98.9 % against 94.5-97.7 % (p99 38-336 µs, 0.4-0.6 %).
    No privilege is needed (EEVDF, kernel 6.12 and later; elsewhere the request is refused and
    nothing changes).
    """

    is_virtual = False
    #: How far ``spin`` moves after a sleep (adaptive): up when the sleep overshot it, down
    #: when not; the 9:1 ratio puts it near the overshoot's 90th percentile.
    SPIN_UP_NS = 9_000
    SPIN_DOWN_NS = 1_000

    def __init__(
        self,
        *,
        spin_margin_ns: int = 300_000,
        spin_guard_ns: int = 100_000,
        timer_slack_ns: int | None = 1_000,
        fair_slice_ns: int | None = 100_000,
        wait: str = "adaptive",
        clock_ns: Callable[[], int] = time.perf_counter_ns,
        sleep: Callable[[float], object] = time.sleep,
    ) -> None:
        if spin_margin_ns < 0 or spin_guard_ns < 0:
            raise ValueError("spin_margin_ns and spin_guard_ns must be >= 0")
        if wait not in ("adaptive", "naps"):
            raise ValueError(f"wait {wait!r}: must be 'adaptive' or 'naps'")
        self.spin_margin_ns = spin_margin_ns
        self.spin_guard_ns = min(spin_guard_ns, spin_margin_ns)
        self.wait = wait
        self.spin_ns = self.spin_guard_ns
        """Adaptive: how long before a deadline the sleep ends (the busy-wait that follows)."""
        self._clock_ns = clock_ns
        self._sleep = sleep
        if timer_slack_ns is not None and sleep is time.sleep:
            set_timer_slack(timer_slack_ns)
        if fair_slice_ns is not None and sleep is time.sleep:
            default_fair_slice(fair_slice_ns)
        self._t0 = clock_ns()

    def __repr__(self) -> str:
        return (
            f"RealTimeClock(wait={self.wait!r}, spin_margin_ns={self.spin_margin_ns}, "
            f"spin_guard_ns={self.spin_guard_ns})"
        )

    def now_ns(self) -> int:
        return self._clock_ns() - self._t0

    def wait_until(self, deadline_ns: int) -> int:
        if self.wait == "naps":
            return self._wait_with_naps(deadline_ns)
        clock_ns, t0 = self._clock_ns, self._t0
        now = clock_ns() - t0
        spin = self.spin_ns
        wake = deadline_ns - spin
        if now < wake:
            self._sleep((wake - now) / 1e9)
            now = clock_ns() - t0
            overshoot = now - wake
            if overshoot > self.spin_margin_ns:
                pass  # a stall (preempted, not timer slack): no spin within the margin helps
            elif overshoot > spin:  # late: a longer busy-wait would have covered it
                self.spin_ns = min(self.spin_margin_ns, spin + self.SPIN_UP_NS)
            else:
                self.spin_ns = max(0, spin - self.SPIN_DOWN_NS)
        while now < deadline_ns:
            now = clock_ns() - t0
        return now - deadline_ns

    def _wait_with_naps(self, deadline_ns: int) -> int:
        clock_ns, t0 = self._clock_ns, self._t0
        now = clock_ns() - t0
        remaining = deadline_ns - now
        sleep = self._sleep
        if remaining > self.spin_margin_ns:
            sleep((remaining - self.spin_margin_ns) / 1e9)
            now = clock_ns() - t0
        nap_until = deadline_ns - self.spin_guard_ns
        while now < nap_until:
            sleep(0)  # yields the GIL (and naps a few tens of µs)
            now = clock_ns() - t0
        while now < deadline_ns:
            now = clock_ns() - t0
        return now - deadline_ns


_PR_SET_TIMERSLACK = 29


def set_timer_slack(slack_ns: int) -> bool:
    """Set the calling thread's Linux timer slack (how late the kernel may wake a sleep, 50 µs by
    default); False where that is not possible (not Linux, no libc)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return bool(libc.prctl(_PR_SET_TIMERSLACK, int(slack_ns), 0, 0, 0) == 0)
    except (OSError, AttributeError):
        return False


_SYS_SCHED_SETATTR = {"x86_64": 314, "aarch64": 274, "arm64": 274}


def set_fair_slice(slice_ns: int) -> str | None:
    """Ask Linux's fair scheduler (EEVDF, kernel 6.12 and later) for a time slice of
    ``slice_ns`` for the calling thread (``sched_setattr`` with ``SCHED_OTHER`` and
    ``sched_runtime``; the kernel clamps it to 0.1-100 ms).  A task with a short slice gets an
    early virtual deadline, so when it wakes it preempts a CPU-bound task running there
    instead of waiting for that task's slice (3 ms by default) to end.  No privilege needed.
    None when done, else why not (one short phrase)."""
    import platform

    number = _SYS_SCHED_SETATTR.get(platform.machine())
    if not sys.platform.startswith("linux") or number is None:
        return "not Linux on x86_64/aarch64"
    try:
        import ctypes

        class SchedAttr(ctypes.Structure):
            _fields_ = [
                ("size", ctypes.c_uint32),
                ("sched_policy", ctypes.c_uint32),
                ("sched_flags", ctypes.c_uint64),
                ("sched_nice", ctypes.c_int32),
                ("sched_priority", ctypes.c_uint32),
                ("sched_runtime", ctypes.c_uint64),
                ("sched_deadline", ctypes.c_uint64),
                ("sched_period", ctypes.c_uint64),
            ]

        libc = ctypes.CDLL(None, use_errno=True)
        attr = SchedAttr(size=ctypes.sizeof(SchedAttr), sched_policy=0, sched_runtime=slice_ns)
        attr.sched_nice = os.getpriority(os.PRIO_PROCESS, 0)  # keep the nice value
        if libc.syscall(number, 0, ctypes.byref(attr), 0) == 0:
            _SLICED_THREADS.add(threading.get_native_id())
            return None
        return os.strerror(ctypes.get_errno())
    except (OSError, AttributeError) as exc:
        return _why(exc)


_SLICED_THREADS: set[int] = set()
"""Threads (native ids) whose fair-scheduler slice :func:`set_fair_slice` has set."""


def default_fair_slice(slice_ns: int) -> str | None:
    """:func:`set_fair_slice` for the calling thread unless it runs under another policy than
    SCHED_OTHER (``sched_setattr`` would put a SCHED_FIFO thread back under the fair scheduler)
    or a slice was set for it already (``--rt-slice`` wins); None when set, else why not."""
    if threading.get_native_id() in _SLICED_THREADS:
        return "a slice was asked for already"
    try:
        if os.sched_getscheduler(0) != os.SCHED_OTHER:
            return "not under the fair scheduler"
    except (OSError, AttributeError) as exc:
        return _why(exc)
    return set_fair_slice(slice_ns)


class TimingStats:
    """Lateness of periodic steps in bounded memory: a 1 µs histogram up to 100 ms.

    Percentiles are nearest-rank over the histogram, reported as the lower edge of their bin
    (so exact to 1 µs); a sample beyond the histogram counts in an overflow bin (a percentile
    falling there reports the maximum).  The maximum is exact.  ``overruns`` counts samples
    later than a whole step.
    """

    def __init__(
        self,
        step_ns: int,
        *,
        resolution_ns: int = 1_000,
        range_ns: int = 100_000_000,
        within_ns: int = 100_000,
    ) -> None:
        if step_ns <= 0 or resolution_ns <= 0 or range_ns < resolution_ns:
            raise ValueError("step_ns, resolution_ns and range_ns must be positive")
        self.step_ns = step_ns
        self.resolution_ns = resolution_ns
        self.within_ns = within_ns
        self._bins = array("Q", bytes(8 * (range_ns // resolution_ns)))
        self._nbins = len(self._bins)
        self.samples = 0
        self.overruns = 0
        self.within = 0
        self.overflow = 0
        self.max_ns = 0

    def __repr__(self) -> str:
        return f"TimingStats(samples={self.samples}, max_ns={self.max_ns})"

    def record(self, lateness_ns: int) -> None:
        """Add one step's lateness (negative values count as 0)."""
        if lateness_ns < 0:
            lateness_ns = 0
        self.samples += 1
        if lateness_ns > self.max_ns:
            self.max_ns = lateness_ns
        if lateness_ns > self.step_ns:
            self.overruns += 1
        if lateness_ns <= self.within_ns:
            self.within += 1
        index = lateness_ns // self.resolution_ns
        if index < self._nbins:
            self._bins[index] += 1
        else:
            self.overflow += 1

    def extend(self, lateness_ns: Iterable[int]) -> None:
        for value in lateness_ns:
            self.record(value)

    def percentile_ns(self, q: float) -> int | None:
        """Nearest-rank ``q`` quantile (0 < q <= 1) in ns, at histogram resolution."""
        if not 0 < q <= 1:
            raise ValueError("q must be in (0, 1]")
        if self.samples == 0:
            return None
        # nearest rank = ceil(q * n), computed in integers so 0.99 * 100 is 99, not 100
        rank = max(1, -(-round(q * self.samples * 1_000_000) // 1_000_000))
        seen = 0
        for index, count in enumerate(self._bins):
            if count:
                seen += count
                if seen >= rank:
                    return index * self.resolution_ns
        return self.max_ns

    def as_dict(self) -> dict[str, float | int | None]:
        """``lateness_p50_us``, ``lateness_p99_us``, ``lateness_max_us``, ``overruns``,
        ``within_100us_share``, ``samples`` (percentiles None before the first sample)."""
        p50, p99 = self.percentile_ns(0.5), self.percentile_ns(0.99)
        return {
            "lateness_p50_us": None if p50 is None else p50 / 1000,
            "lateness_p99_us": None if p99 is None else p99 / 1000,
            "lateness_max_us": None if self.samples == 0 else self.max_ns / 1000,
            "overruns": self.overruns,
            "within_100us_share": None if self.samples == 0 else self.within / self.samples,
            "samples": self.samples,
        }


@dataclass(frozen=True)
class ProcessPriority:
    """What a real-time run may ask of the OS for its process (all off by default).

    ``fifo_priority``: run under ``SCHED_FIFO`` at that priority (1-99), so a ready bench
    thread preempts every normal process instead of waiting for its time slice;
    ``lock_memory``: ``mlockall`` (current and future pages), so no page fault stalls a step;
    ``cpus``: pin the process to these CPUs (``sched_setaffinity``).  Each needs the right
    privilege (root or ``CAP_SYS_NICE`` / ``CAP_IPC_LOCK``, an RLIMIT_RTPRIO / RLIMIT_MEMLOCK
    that allows it); ``slice_us``: a fair-scheduler time slice (:func:`set_fair_slice`, no
    privilege).  :func:`apply_process_priority` says in one line what was refused.
    """

    fifo_priority: int | None = None
    lock_memory: bool = False
    cpus: tuple[int, ...] | None = None
    slice_us: int | None = None

    def __post_init__(self) -> None:
        if self.fifo_priority is not None and not 1 <= self.fifo_priority <= 99:
            raise ValueError(f"SCHED_FIFO priority {self.fifo_priority}: must be 1-99")
        if self.cpus is not None and (not self.cpus or min(self.cpus) < 0):
            raise ValueError(f"CPUs {self.cpus}: must be CPU numbers >= 0")
        if self.slice_us is not None and not 100 <= self.slice_us <= 100_000:
            raise ValueError(f"time slice {self.slice_us} µs: must be 100-100000")

    @property
    def any(self) -> bool:
        return (
            self.fifo_priority is not None
            or self.lock_memory
            or self.cpus is not None
            or self.slice_us is not None
        )


_MCL_CURRENT = 1
_MCL_FUTURE = 2


def apply_process_priority(priority: ProcessPriority) -> list[str]:
    """Apply ``priority`` to the calling process; one line per request saying what happened
    (``realtime: ...``), so a refusal is never silent and never fatal."""
    lines: list[str] = []
    if priority.cpus is not None:
        try:
            os.sched_setaffinity(0, set(priority.cpus))
            lines.append(f"realtime: pinned to CPU {','.join(map(str, priority.cpus))}")
        except (OSError, AttributeError) as exc:
            lines.append(f"realtime: CPU affinity {priority.cpus} refused ({_why(exc)})")
    if priority.lock_memory:
        lines.append(_mlockall())
    if priority.slice_us is not None:
        refused = set_fair_slice(priority.slice_us * 1_000)
        if refused is None:
            lines.append(f"realtime: fair-scheduler time slice {priority.slice_us} µs")
        else:
            lines.append(
                f"realtime: fair-scheduler time slice {priority.slice_us} µs refused ({refused}); "
                "running with the default slice"
            )
    if priority.fifo_priority is not None:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority.fifo_priority))
            lines.append(f"realtime: SCHED_FIFO priority {priority.fifo_priority}")
        except (OSError, AttributeError) as exc:
            lines.append(
                f"realtime: SCHED_FIFO priority {priority.fifo_priority} refused ({_why(exc)}); "
                "running under the normal scheduler"
            )
    return lines


def _mlockall() -> str:
    if not sys.platform.startswith("linux"):
        return "realtime: mlockall refused (not Linux); memory may be paged"
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0:
            return "realtime: memory locked (mlockall)"
        err = ctypes.get_errno()
        return f"realtime: mlockall refused ({os.strerror(err)}); memory may be paged"
    except (OSError, AttributeError) as exc:
        return f"realtime: mlockall refused ({_why(exc)}); memory may be paged"


def _why(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__
