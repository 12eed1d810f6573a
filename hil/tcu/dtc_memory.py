"""The reference TCU's fault memory: ISO 14229-1 DTC status bits over operation cycles.

A monitor reports *test results*: :meth:`DtcMemory.fail` (its debounce qualified a failure) or
:meth:`DtcMemory.passed` (it ran and found nothing wrong).  The memory keeps, per code, the
status byte with udsoncan's :class:`udsoncan.Dtc.Status` meaning of each bit, an occurrence
counter, an aging counter and the snapshot taken at the first failure.  It survives everything
but a clear: a new strategy after ignition on or an ECU reset keeps it (it stands for the
EEPROM), so DTCs and their counters carry over operation cycles as in a car.

Rules (bit names as in udsoncan):

* ``fail``: test_failed, test_failed_this_operation_cycle, pending and
  test_failed_since_last_clear set; both "test not completed" bits cleared; the occurrence
  counter counts each 0 -> 1 of test_failed (saturating at 255); the aging counter restarts;
  confirmed is set once the code has failed in ``confirm_cycles`` operation cycles (1: at the
  first failure); warning_indicator_requested while failed, for the codes of
  :data:`~hil.tcu.dtc.WARNING_LAMP`; the snapshot is taken at the first failure since the
  last clear only;
* ``passed``: test_failed cleared (a latched code ignores passes until the cycle ends: the
  TCU keeps its reaction), the "not completed" bits cleared, warning indicator off;
* an operation cycle is an ignition cycle.  :meth:`end_cycle` (ignition off): pending is
  cleared if the test completed this cycle without failing; a confirmed code that completed
  the cycle without failing ages by one, and after ``aging_cycles`` such cycles it is erased
  (status back to 0x50, counters and snapshot gone).  :meth:`start_cycle` (ignition on): the
  this-cycle bits restart (test_failed_this_operation_cycle 0,
  test_not_completed_this_operation_cycle 1) and test_failed, which the TCU keeps in RAM, is 0
  until the test fails again (ISO 14229-1 allows bit 0 to be volatile);
* :meth:`clear` (0x14 FFFFFF): every code back to 0x50 (not completed since the last clear
  and this cycle), counters and snapshots erased.

``active`` lists the codes whose test_failed is set, oldest first (TCU_STATUS ActiveDtc is the
newest); ``count`` the codes stored (failed since the last clear and not aged out).
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, field

from udsoncan import Dtc as UdsDtc

from hil.tcu.dtc import LATCHED, UDS_NUMBERS, WARNING_LAMP, Dtc

__all__ = ["INITIAL_STATUS", "STATUS_AVAILABILITY", "DtcMemory", "DtcRecord"]

INITIAL_STATUS = 0x50
"""testNotCompletedSinceLastClear | testNotCompletedThisOperationCycle."""
STATUS_AVAILABILITY = 0xFF
"""Every status bit is supported."""

SnapshotFn = Callable[[], Mapping[int, bytes]]


@dataclass
class DtcRecord:
    code: Dtc
    status: UdsDtc.Status = field(default_factory=lambda: UdsDtc.Status.from_byte(INITIAL_STATUS))
    occurrence: int = 0
    """Times test_failed went from 0 to 1 since the last clear."""
    aging: int = 0
    """Operation cycles completed without failure since the last one that failed."""
    failed_cycles: int = 0
    """Operation cycles in which the test failed (towards confirmation)."""
    snapshot: dict[int, bytes] | None = None
    """DID -> encoded value at the first failure since the last clear."""
    first_failed_ns: int | None = None

    @property
    def number(self) -> int:
        return UDS_NUMBERS[self.code]

    @property
    def status_byte(self) -> int:
        return self.status.get_byte_as_int()

    def erase(self) -> None:
        self.status = UdsDtc.Status.from_byte(INITIAL_STATUS)
        self.occurrence = self.aging = self.failed_cycles = 0
        self.snapshot = None
        self.first_failed_ns = None


class DtcMemory:
    """Every supported code's record (see the module docstring for the rules)."""

    def __init__(
        self,
        codes: Iterable[Dtc] = tuple(Dtc),
        *,
        confirm_cycles: int = 1,
        aging_cycles: int = 3,
    ) -> None:
        if confirm_cycles < 1 or aging_cycles < 1:
            raise ValueError("confirm_cycles and aging_cycles must be at least 1")
        self.confirm_cycles = confirm_cycles
        self.aging_cycles = aging_cycles
        self.records: dict[Dtc, DtcRecord] = {code: DtcRecord(code) for code in codes}
        self.active: list[Dtc] = []
        self.raised_ns: dict[Dtc, int] = {}
        """When each code's test_failed last went from 0 to 1."""
        self._order: list[Dtc] = []
        """Codes in the order they were first stored since the last clear."""
        self._count = 0
        self._awaiting_pass: set[Dtc] = set(self.records)
        """Codes a passed result would change (test failed now, or not completed this cycle or
        since the last clear; every code at 0x50).  Kept with each change of a status, so a pass
        of a healthy monitor, every cycle, is one set lookup."""
        self.cycles = 0
        """Operation cycles started."""
        self.clears = 0

    # ------------------------------------------------------------------ test results
    def fail(self, code: Dtc, now_ns: int, snapshot: SnapshotFn | None = None) -> None:
        rec = self.records[code]
        st = rec.status
        if st.test_failed and st.confirmed:  # still failing: nothing changes but the aging
            rec.aging = 0
            return
        if not st.test_failed:
            rec.occurrence = min(rec.occurrence + 1, 255)
            self.active.append(code)
            self.raised_ns[code] = now_ns
        if not st.test_failed_since_last_clear:
            self._count += 1
            if code not in self._order:
                self._order.append(code)
        if not st.test_failed_this_operation_cycle:
            rec.failed_cycles += 1
        st.test_failed = True
        st.test_failed_this_operation_cycle = True
        st.pending = True
        st.test_failed_since_last_clear = True
        st.test_not_completed_since_last_clear = False
        st.test_not_completed_this_operation_cycle = False
        if rec.failed_cycles >= self.confirm_cycles:
            st.confirmed = True
        st.warning_indicator_requested = code in WARNING_LAMP
        rec.aging = 0
        self._awaiting_pass.add(code)
        if rec.first_failed_ns is None:
            rec.first_failed_ns = now_ns
            rec.snapshot = dict(snapshot()) if snapshot is not None else None

    def passed(self, code: Dtc) -> None:
        if code not in self._awaiting_pass:
            return  # the common case, every cycle of every healthy monitor: nothing changes
        st = self.records[code].status
        if st.test_failed and code in LATCHED:
            return
        if st.test_failed:
            st.test_failed = False
            self.active.remove(code)
        st.warning_indicator_requested = False
        st.test_not_completed_since_last_clear = False
        st.test_not_completed_this_operation_cycle = False
        self._awaiting_pass.discard(code)

    # the names the monitors used before the status model (a raise is a failed test result)
    def raise_(self, code: Dtc, now_ns: int, snapshot: SnapshotFn | None = None) -> None:
        self.fail(code, now_ns, snapshot)

    def heal(self, code: Dtc) -> None:
        self.passed(code)

    # ------------------------------------------------------------------ cycles and clear
    def end_cycle(self) -> None:
        """Ignition off: pending and aging from this cycle's results."""
        for rec in self.records.values():
            st = rec.status
            completed = not st.test_not_completed_this_operation_cycle
            if not completed or st.test_failed_this_operation_cycle:
                continue
            st.pending = False
            if st.confirmed:
                rec.aging += 1
                if rec.aging >= self.aging_cycles:
                    rec.erase()
                    self._count -= 1
                    if rec.code in self._order:
                        self._order.remove(rec.code)
                    rec.status.test_not_completed_since_last_clear = False
                    self._awaiting_pass.add(rec.code)  # not completed this cycle (0x40)

    def start_cycle(self) -> None:
        """Ignition on: a new operation cycle."""
        self.cycles += 1
        self.active.clear()
        for rec in self.records.values():
            st = rec.status
            st.test_failed = False
            st.test_failed_this_operation_cycle = False
            st.test_not_completed_this_operation_cycle = True
            st.warning_indicator_requested = False
        self._awaiting_pass.update(self.records)

    def clear(self) -> None:
        """ClearDiagnosticInformation: every code as after a clear (0x50)."""
        self.clears += 1
        self.active.clear()
        self._order.clear()
        self._count = 0
        for rec in self.records.values():
            rec.erase()
        self._awaiting_pass.update(self.records)

    # ------------------------------------------------------------------ queries
    def is_active(self, code: Dtc) -> bool:
        return self.records[code].status.test_failed

    def settled(self, codes: Collection[Dtc]) -> bool:
        """True if a passed result of any of ``codes`` would change nothing (none failed, each
        tested this cycle and since the last clear): a monitor that has passed them may skip
        reporting the same result again."""
        return self._awaiting_pass.isdisjoint(codes)

    @property
    def active_dtc(self) -> int:
        return int(self.active[-1]) if self.active else 0

    @property
    def stored(self) -> list[Dtc]:
        """Codes failed since the last clear and not aged out, in the order first stored."""
        return [c for c in self._order if self.records[c].status.test_failed_since_last_clear]

    @property
    def count(self) -> int:
        return self._count

    def matching(self, mask: int) -> list[DtcRecord]:
        """Records whose status has any bit of ``mask`` set (0x19 0x01/0x02), by DTC number."""
        return sorted(
            (r for r in self.records.values() if r.status_byte & mask), key=lambda r: r.number
        )

    def by_number(self, number: int) -> DtcRecord | None:
        for rec in self.records.values():
            if rec.number == number:
                return rec
        return None
