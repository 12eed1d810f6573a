"""What a check is read against: the section, the fault labels its window may name, the
instants the ignition goes off (a calibrated window counts drive cycles), the timeline's UDS
requests; and, collected while one check is read, the TCU status signals its conditions name
that the signal map does not observe."""

from __future__ import annotations

from collections.abc import Sequence

from ..expressions import Expression, ExpressionError, parse_expression
from ..source import Node
from ..uds_actions import UdsAction
from .context import FaultRef, Section

__all__ = ["CheckScope"]


class CheckScope:
    """The checks' view of the rest of the scenario (read before the checks)."""

    def __init__(
        self,
        section: Section,
        fault_refs: dict[str, FaultRef],
        ignition_offs: tuple[int, ...],
        uds_actions: Sequence[UdsAction],
    ) -> None:
        self.section = section
        self.duration_ns = section.duration_ns
        self.fault_refs = fault_refs
        self.ignition_offs = ignition_offs
        self.uds_labels = [a.label for a in uds_actions if a.label]
        self.unobserved: set[str] = set()
        """TCU status signals the check being read names that the signal map does not observe."""

    def time(self, node: Node) -> int:
        return self.section.time(node)

    def fault(self, node: Node) -> FaultRef:
        """The fault whose label ``node`` gives."""
        label = node.string()
        ref = self.fault_refs.get(label)
        if ref is None:
            known = ", ".join(sorted(self.fault_refs)) or "none; give a fault a 'label:'"
            node.fail(f"no fault labelled {label!r} (labels: {known})")
        return ref

    def take_unobserved(self) -> tuple[str, ...]:
        """The unobserved status signals collected since the last call (sorted), and forget them."""
        found, self.unobserved = tuple(sorted(self.unobserved)), set()
        return found

    def expression(self, node: Node) -> Expression:
        if not isinstance(node.value, str):
            node.fail(f"expected a condition such as 'gear == 3', got {node.value!r}")
        return self.parse_expression(node.value, node)

    def parse_expression(self, text: str, node: Node) -> Expression:
        """Parse ``text`` against the signal map's names.  A TCU status signal of the library
        (``tcu_active_dtc`` ...) the map does not observe is accepted and noted: the check is
        not applicable on that matrix (its TCU map carries no such field), not bad input."""
        from ..applicability import STATUS_SIGNALS

        names = self.section.names

        def known(name: str) -> bool:
            if names.known(name):
                return True
            if name in STATUS_SIGNALS:
                self.unobserved.add(name)
                return True
            return False

        try:
            return parse_expression(text, known)
        except ExpressionError as exc:
            node.fail(str(exc))
