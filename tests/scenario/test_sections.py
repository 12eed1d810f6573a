"""The scenario's sections read one at a time (hil.scenario.sections), from small objects.

Each section module reads its part of the file against a :class:`Section` (path, duration,
signal map) and what the earlier sections found, passed in explicitly; these tests build those
directly, without a whole scenario, and pin the order the loader reads the sections in (the
first problem of a file with several is the one reported).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.errors import ScenarioError
from hil.faults import CanFault
from hil.scenario.loader import load_scenario_text
from hil.scenario.model import ConditionCheck, MeasureCheck
from hil.scenario.sections.checks import read_checks
from hil.scenario.sections.context import NS, Section
from hil.scenario.sections.faults import read_faults
from hil.scenario.sections.scope import CheckScope
from hil.scenario.sections.timeline import read_timeline
from hil.scenario.signals import SignalNames
from hil.scenario.source import Node, load_yaml_text
from hil.signal_map import load_signal_map


@pytest.fixture(scope="module")
def section() -> Section:
    bench_map = load_signal_map()
    names = SignalNames(bench_map.observed_names(), bench_map.received_names())
    return Section(Path("s.yaml"), 5 * NS, bench_map, names)


def _node(text: str) -> Node:
    return load_yaml_text(text, "s.yaml")


def test_the_timeline_section_sorts_changes_and_keeps_the_requests(section: Section) -> None:
    node = _node(
        "- {at_s: 1.0, paddle: up, paddle_hold_s: 0.5}\n"
        "- {at_s: 1.2, uds: read_did, did: software_version, label: sw}\n"
        "- {at_s: 1.2, pedal_pct: 30}\n"
    )
    changes, actions = read_timeline(node, section)
    assert [(c.channel, c.at_ns, c.value) for c in changes] == [
        ("paddle_up", 1_000_000_000, 1.0),
        ("pedal_pct", 1_200_000_000, 30.0),
        ("paddle_up", 1_500_000_000, 0.0),  # the release, sorted among the later changes
    ]
    assert [(a.label, a.at_ns) for a in actions] == [("sw", 1_200_000_000)]


def test_the_timeline_section_checks_times_against_the_sections_duration(
    section: Section,
) -> None:
    with pytest.raises(ScenarioError, match=r"s.yaml: line 1: \[0\].at_s: 6 s is beyond the run"):
        read_timeline(_node("- {at_s: 6, pedal_pct: 10}\n"), section)


def test_fault_labels_are_what_the_checks_windows_name(section: Section) -> None:
    faults, refs = read_faults(
        _node("- {can: stop, message: ENG_1, start_s: 2, duration_s: 1, label: lost}\n"), section
    )
    assert isinstance(faults[0], CanFault) and faults[0].bus == "vehicle"
    assert refs["lost"].start_ns == 2 * NS and refs["lost"].end_ns == 3 * NS
    checks_node = _node(
        "- {never: engine_speed_rpm < 500, during_fault: lost}\n"
        "- {measure: speed_kmh, stat: max, at_most: 300, after_fault: lost}\n"
    )
    checks = read_checks(checks_node, CheckScope(section, refs, (), ())).checks
    assert isinstance(checks[0], ConditionCheck) and isinstance(checks[1], MeasureCheck)
    assert (checks[0].start_ns, checks[0].end_ns) == (2 * NS, 3 * NS)
    assert (checks[1].start_ns, checks[1].end_ns) == (2 * NS, 5 * NS)
    with pytest.raises(ScenarioError, match=r"no fault labelled 'lost' \(labels: none"):
        read_checks(checks_node, CheckScope(section, {}, (), ()))


def test_a_status_signal_the_map_lacks_is_noted_per_check(section: Section) -> None:
    """On a map that observes nothing, a TCU status signal is accepted and noted (the check is
    not applicable there); read_checks files it under the check that named it."""
    blind = Section(section.path, section.duration_ns, section.map, SignalNames(()))
    node = _node("- {name: a, always: tcu_gear_actual >= 0}\n- {name: b, always: 1 > 0}\n")
    checks = read_checks(node, CheckScope(blind, {}, (), ()))
    assert checks.unobserved == (("a", ("tcu_gear_actual",)),)
    with pytest.raises(ScenarioError, match=r"\[1\].always: unknown signal 'no_such'"):
        read_checks(_node("- {always: 1 > 0}\n- {always: no_such > 0}\n"),
                    CheckScope(blind, {}, (), ()))  # fmt: skip


def test_sections_are_read_in_order_so_the_first_problem_is_reported() -> None:
    """The tcu before the timeline before the faults before the checks, wherever the file
    writes them: a file broken in all four (written in the reverse order) names its tcu:,
    then, with that mended, its timeline, its faults and its checks."""
    broken = {
        "tcu": "tcu: {type: nonsense}\n",
        "timeline": "timeline:\n  - {at_s: 1, pedal_pct: 500}\n",
        "faults": "faults:\n  - {can: stop, message: NO_SUCH, start_s: 1}\n",
        "checks": "checks:\n  - {always: no_such_signal > 0}\n",
    }
    order = list(broken)
    for i, first in enumerate(order):
        text = "scenario: t\nduration_s: 5\n" + "".join(broken[k] for k in reversed(order[i:]))
        with pytest.raises(ScenarioError, match=rf": line \d+: {first}"):
            load_scenario_text(text)
