"""``checks:``: what the run must show, each entry one kind (a metric, a condition that holds
``always``/``never``/``eventually``, a ``measure``d statistic, a ``dtc`` in the TCU status, or
a UDS check read by :mod:`.uds`), with its limit and window."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, cast

from ..metrics import metric_info, valid_shift_filter
from ..model import Check, ConditionCheck, MeasureCheck, MetricCheck
from ..source import Node
from .header import read_requires
from .limits import VALIDATOR_KEYS, read_validator
from .scope import CheckScope
from .uds import read_uds_check
from .windows import CALIBRATED_KEYS, WINDOW_KEYS, calibrated, fault_class, window

__all__ = ["CHECK_KINDS", "STATS", "Checks", "read_checks"]

CHECK_KINDS = (
    "metric",
    "always",
    "never",
    "eventually",
    "measure",
    "dtc",
    "uds_dtc",
    "uds_did",
    "uds_response",
)
STATS = ("min", "max", "mean", "first", "last", "range")


@dataclass(frozen=True)
class Checks:
    """The checks in the order written, and what the applicability rules need to know of
    them (hil.scenario.applicability decides before the run which ones apply)."""

    checks: tuple[Check, ...]
    requires: tuple[tuple[str, tuple[str, ...]], ...]
    """(check name, capabilities) of the checks with their own ``requires:``."""
    unobserved: tuple[tuple[str, tuple[str, ...]], ...]
    """(check name, TCU status signals it reads that the signal map does not observe)."""


def read_checks(node: Node | None, scope: CheckScope) -> Checks:
    """``checks:``; names are unique (a default name is made from the check's kind and
    expression, so two unnamed checks alike must be told apart with ``name:``)."""
    if node is None:
        return Checks((), (), ())
    checks: list[Check] = []
    requires: dict[str, tuple[str, ...]] = {}
    unobserved: dict[str, tuple[str, ...]] = {}
    seen: dict[str, int] = {}
    for entry in node.sequence():
        check = _check(entry, scope)
        if check.name in seen:
            where = entry.mapping().get("name", entry)
            where.fail(
                f"check name {check.name!r} is used twice (first on line "
                f"{seen[check.name]}); give one a 'name:'"
            )
        seen[check.name] = entry.line
        checks.append(check)
        if scope.unobserved:
            unobserved[check.name] = scope.take_unobserved()
        own = entry.mapping().get("requires")
        if own is not None:
            requires[check.name] = read_requires(own)
    return Checks(tuple(checks), tuple(requires.items()), tuple(unobserved.items()))


def _check(entry: Node, scope: CheckScope) -> Check:
    """One entry: its kind decides the keys it may have (checked before any value is read)."""
    m = entry.mapping()
    kinds = [k for k in CHECK_KINDS if k in m]
    if len(kinds) != 1:
        entry.fail(
            f"a check needs exactly one of {', '.join(CHECK_KINDS)}"
            + (f" (got {', '.join(kinds)})" if kinds else "")
        )
    kind = kinds[0]
    name = m["name"].string() if "name" in m else None
    if kind.startswith("uds_"):
        return read_uds_check(kind, m, entry, name, scope)
    if kind == "metric":
        entry.mapping(("metric", "name", "requires", "shifts", *VALIDATOR_KEYS))
        return _metric_check(m, entry, name)
    if kind == "measure":
        entry.mapping(
            ("measure", "name", "requires", "stat", "unit", *VALIDATOR_KEYS, *WINDOW_KEYS)
        )
        return _measure_check(m, entry, name, scope)
    if kind == "dtc":
        entry.mapping(
            (kind, "name", "requires", "reported", "latched", *WINDOW_KEYS, *CALIBRATED_KEYS)
        )
        return _dtc_check(m, entry, name, scope)
    entry.mapping((kind, "name", "requires", *WINDOW_KEYS))
    expression = scope.expression(m[kind])
    mode = cast(Literal["always", "never", "eventually"], kind)
    start, end, latency, trigger = window(scope, m, entry, mode)
    default = f"{kind} {expression.text}"
    return ConditionCheck(name or default, mode, expression, start, end, latency, trigger)


def _metric_check(m: dict[str, Node], entry: Node, name: str | None) -> MetricCheck:
    metric = m["metric"].string()
    info = metric_info(metric)
    if info is None:
        from ..metrics import METRICS

        hint = ", ".join(sorted(METRICS)) + ", gear_N_speed_kmh, gear_N_time_s"
        m["metric"].fail(f"unknown metric {metric!r} (known: {hint})")
    shifts = None
    if "shifts" in m:
        if not info.per_shift:
            m["shifts"].fail(f"metric {metric!r} is not per shift; 'shifts' does not apply")
        shifts = str(m["shifts"].value)
        if not valid_shift_filter(shifts):
            m["shifts"].fail(f"{shifts!r} must be 'N-M' (gears 1-6), 'up', 'down' or 'any'")
    validator = read_validator(m, entry)
    default = metric if shifts is None else f"{metric}[{shifts}]"
    return MetricCheck(name or default, metric, info.unit, validator, shifts)


def _measure_check(
    m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope
) -> MeasureCheck:
    expression = scope.expression(m["measure"])
    stat = m["stat"].choice(STATS) if "stat" in m else "mean"
    unit = str(m["unit"].value) if "unit" in m and m["unit"].value is not None else ""
    validator = read_validator(m, entry)
    start, end, _, trigger = window(scope, m, entry, "measure")
    default = f"{stat} {expression.text}"
    return MeasureCheck(
        name or default,
        expression,
        cast(Literal["min", "max", "mean", "first", "last", "range"], stat),
        unit,
        validator,
        start,
        end,
        trigger,
    )


def _dtc_check(
    m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope
) -> ConditionCheck:
    """``dtc: CLASS|[CLASS, ...]|CODE|any|none``: the TCU status's active DTC code
    (``tcu_active_dtc``).  A fault class compares it with the status codes the TCU
    description gives that class's DTCs (once resolved); ``reported: false`` checks it
    never shows, ``latched: true`` that it shows at every sample of the window (for DTCs
    the description declares latched).  A map without ``tcu_active_dtc`` makes the check
    not applicable (see :meth:`CheckScope.parse_expression`)."""
    node = m["dtc"]
    classes: tuple[str, ...] = ()
    if isinstance(node.value, list):
        found = [fault_class(item) for item in node.sequence()]
        if not found or any(c is None for c in found):
            node.fail("a list of DTCs names fault classes of the library")
        classes = tuple(c for c in found if c is not None)
    elif (named := fault_class(node)) is not None:
        classes = (named,)
    if node.value in ("any", "none") or classes:
        text = "tcu_active_dtc != 0"  # a class's codes replace it once resolved
        label = str(node.value) if not classes else "/".join(classes)
    else:
        code = node.integer(minimum=1, maximum=0xFFFFFFFF)
        text = f"tcu_active_dtc == 0x{code:04X}"
        label = f"0x{code:04X}"
    for key in ("reported", "latched"):
        if key in m and not classes:
            m[key].fail(f"'{key}:' goes with 'dtc: CLASS' (for any or none, use dtc: none)")
    reported = m["reported"].boolean() if "reported" in m else True
    latched = m["latched"].boolean() if "latched" in m else False
    if latched and not reported:
        m["latched"].fail("a DTC that is not reported cannot be latched")
    expression = scope.parse_expression(text, node)
    mode: Literal["always", "never", "eventually"] = "eventually"
    if node.value == "none" or not reported:
        mode = "never"
    elif latched:
        mode = "always"
    cal = calibrated(scope, m, entry, mode, classes[0] if classes else None)
    if cal is not None:
        start, end, latency, trigger = cal.fault_start_ns, scope.duration_ns, cal.latency, None
    else:
        start, end, latency, trigger = window(scope, m, entry, mode)
    what = {"never": "not ", "always": "latched ", "eventually": ""}[mode]
    default = "dtc none" if node.value == "none" else f"dtc {what}{label}"
    return ConditionCheck(
        name or default, mode, expression, start, end, latency, trigger,
        dtc_classes=classes, window=cal, latched=latched,
    )  # fmt: skip
