"""The scenario file read section by section, one module per section.

:mod:`hil.scenario.loader` composes them in the order the file's sections depend on each
other: the header (name, duration, steps) first, since every time is checked against the
duration; the signal map next, since messages, buses and names are checked against it; then
the TCU and its buses, the road and timeline, the faults (whose labels the checks' windows
name), the checks and the ``allow:`` entries, and last the diagnostics.  Each module reads its
section into model objects (:mod:`hil.scenario.model`) and fails with the one-line
``<file>: line N: <where>: <problem>`` of :class:`~hil.yaml_source.Node`; what a section needs
from the others is passed in explicitly (:class:`~.context.Section`, the fault labels, the
timeline's UDS requests), so no module reaches into another's state.
"""
