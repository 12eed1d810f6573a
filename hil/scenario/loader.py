"""Read a scenario file into a validated :class:`~hil.scenario.model.Scenario`.

Everything that can be checked without running is checked here, against the signal map the
scenario uses (messages, signals and observed names exist; a fault's message is one the bench
sends or receives on that bus), so a bad file fails in milliseconds with one line
``<file>: line N: <where>: <problem>`` and nothing has been opened or written.  The format is
documented in ``scenarios/README.md``.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal, cast

from udsoncan import DidCodec, Response

from hil.can.channels import BusSpec, parse_bus_spec, scenario_bus_problem
from hil.description.model import TcuDescription
from hil.errors import BusSpecError, DescriptionError, ScenarioError
from hil.faults import (
    ACTUATOR_FAULT_KINDS,
    CAN_FAULT_KINDS,
    SENSOR_FAULT_KINDS,
    ActuatorFault,
    CanFault,
    Fault,
    SensorFault,
    Window,
)
from hil.fmi.nodes import FmuNodeSpec
from hil.signal_map import SignalMap, load_signal_map
from hil.uds.addressing import UdsAddressing, parse_addressing
from hil.uds.description import Field, FieldCodec
from hil.uds.requests import status_mask, status_names
from hil.uds.tester import nrc_name
from plant.interface import RAIL_GEARS, Sensors, field_names

from .expressions import Expression, ExpressionError, parse_expression
from .measurements import (
    AtLeast,
    AtMost,
    Equals,
    InRange,
    Validator,
    WithinPercent,
    WithinTolerance,
)
from .metrics import metric_info, valid_shift_filter
from .model import (
    SELECTOR_CODES,
    Allowance,
    Check,
    ConditionCheck,
    InputChange,
    MeasureCheck,
    MetricCheck,
    Scenario,
    TcuSpec,
    Trigger,
)
from .signals import SignalNames
from .source import Node, excerpt, load_yaml_text, read_scenario_text, require
from .uds_actions import UdsAction, did_key, dtc_number, dtc_text, parse_uds_action
from .uds_checks import SnapshotLimit, UdsDidCheck, UdsDtcCheck, UdsResponseCheck
from .windows import CalibratedWindow, WindowKind

__all__ = ["is_scenario_file", "load_scenario", "load_scenario_text"]

_NS = 1_000_000_000
_MAX_DURATION_S = 24 * 3600.0
_SCENARIO_MARK = re.compile(r"^scenario\s*:", re.MULTILINE)

TOP_KEYS = (
    "scenario",
    "description",
    "duration_s",
    "seed",
    "step_ms",
    "trace_ms",
    "vehicle",
    "signal_map",
    "tcu",
    "buses",
    "road",
    "timeline",
    "faults",
    "checks",
    "allow",
    "tags",
    "requires",
    "xfail",
    "diagnostics",
    "fmus",
)
# Timeline inputs: key -> (plant input field, minimum, maximum).  Selector and paddle are discrete.
_CONTINUOUS: dict[str, tuple[str, float, float]] = {
    "pedal_pct": ("pedal_pct", 0.0, 100.0),
    "brake_pressure_bar": ("brake_pressure_bar", 0.0, 150.0),
    "grade_pct": ("grade_pct", -40.0, 40.0),
    "adhesion": ("adhesion", 0.05, 1.5),
}
_TIMELINE_KEYS = (
    *_CONTINUOUS,
    "at_s",
    "ramp_s",
    "selector",
    "paddle",
    "paddle_hold_s",
    "ignition",
    "note",
    "uds",
)
_DEFAULT_PADDLE_HOLD_S = 0.2

# Fault parameters per kind (besides the common start_s, duration_s, label).
_CAN_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    # kind: (required, optional)
    "drop": (("message",), ("bus", "probability")),
    "stop": (("message",), ("bus",)),
    "delay": (("message", "delay_ms"), ("bus",)),
    "freeze_payload": (("message",), ("bus",)),
    "freeze_counter": (("message",), ("bus",)),
    "skip_counter": (("message",), ("bus", "step")),
    "bad_crc": (("message",), ("bus",)),
    "bad_dlc": (("message",), ("bus", "length")),
    "cycle_time": (("message", "cycle_ms"), ("bus",)),
    "override_signal": (("message", "signal", "value"), ("bus",)),
    "flood": (("bus", "rate_hz"), ("frame_id",)),
    "silence": (("bus",), ()),
}
_SENSOR_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "stuck": (("quantity",), ()),
    "offset": (("quantity", "offset"), ()),
    "noise": (("quantity", "sigma"), ()),
    "dropout": (("quantity",), ()),
}
_ACTUATOR_PARAMS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "clutch_stuck": (("clutch",), ()),
    "clutch_weak": (("clutch", "factor"), ()),
    "sync_fail": ((), ("rail", "gear")),
    "line_pressure_loss": (("factor",), ()),
    "clutch_overheat": (("clutch", "heat_w"), ()),
}
_FAULT_COMMON = ("start_s", "duration_s", "label")
#: What the bench can do to a frame it receives from the TCU (hil/bench.py ``_rx_fault``).
_RX_KINDS = ("stop", "drop", "delay", "bad_crc", "bad_dlc")

_CHECK_KINDS = (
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
_VALIDATOR_KEYS = ("in_range", "at_most", "at_least", "equals", "within", "within_percent")
_WINDOW_KEYS = ("from_s", "to_s", "after_fault", "during_fault", "after", "skip_ms", "within_ms")
_CALIBRATED_KEYS = (
    "reaction_ms",
    "after_heal",
    "after_aging",
    "before_aging",
    "below_debounce",
    "fault_class",
)
"""Windows that follow the TCU's calibration (hil.scenario.windows): ``dtc:``/``uds_dtc:``."""
_STATS = ("min", "max", "mean", "first", "last", "range")


def is_scenario_file(path: Path) -> bool:
    """The collection rule: a ``.yaml``/``.yml`` file with a top-level ``scenario:`` line.

    Textual on purpose, so a scenario whose YAML is broken is still collected (and reported)
    rather than silently skipped; signal maps and calibrations have no such key.
    """
    if path.suffix not in (".yaml", ".yml"):
        return False
    try:
        head = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return False
    return bool(_SCENARIO_MARK.search(head))


def load_scenario(
    path: Path | str,
    *,
    tcu: str | None = None,
    buses: Sequence[BusSpec] = (),
    seed: int | None = None,
    signal_map: Path | str | None = None,
    tcu_map: Path | str | None = None,
    tcu_description: Path | str | None = None,
    fmu_nodes: Sequence[FmuNodeSpec] = (),
) -> Scenario:
    """Load and validate ``path``; ``tcu``, ``buses``, ``seed`` override the file (CLI options),
    as do ``signal_map`` and ``tcu_map`` (``--signal-map/--tcu-map``: the scenario runs on
    another matrix, its faults and ``valid.NAME`` resolved to that map's messages), and
    ``tcu_description`` (``--tcu-description``: a path from the working folder or
    ``builtin:NAME``) the scenario's ``tcu.description``.

    Raises :class:`~hil.errors.ScenarioError` (or another :class:`~hil.errors.ConfigError` for a
    broken signal map, calibration or bus spec) with one line naming the file and the problem.
    """
    path = Path(path)
    text = read_scenario_text(path)  # read once: the run folder's copy is what was loaded
    parser = _Parser(path, load_yaml_text(text, str(path)))
    parser.map_override = Path(signal_map) if signal_map is not None else None
    parser.tcu_map_override = str(tcu_map) if tcu_map is not None else None
    parser.description_override = tcu_description
    return replace(parser.parse(tcu=tcu, buses=buses, seed=seed, fmu_nodes=fmu_nodes), source=text)


def load_scenario_text(text: str, path: Path | str = "<scenario>") -> Scenario:
    """Like :func:`load_scenario` from text (tests; relative paths resolve against cwd)."""
    path = Path(path)
    return _Parser(path, load_yaml_text(text, str(path))).parse()


@functools.cache
def _reference_description() -> TcuDescription:
    """``builtin:reference``, read once per process (every reference-TCU scenario uses it)."""
    from hil.description.loader import load_description

    return load_description("builtin:reference")


@dataclass(frozen=True)
class _FaultRef:
    label: str
    start_ns: int
    end_ns: int | None


class _Parser:
    def __init__(self, path: Path, root: Node) -> None:
        self.path = path
        self.root = root
        self.duration_ns = 0
        self.names = SignalNames(())
        self.map: SignalMap | None = None
        self.map_override: Path | None = None
        self.tcu_map_override: str | None = None
        self.description_override: Path | str | None = None
        self.fault_refs: dict[str, _FaultRef] = {}
        self.ignition_offs: tuple[int, ...] = ()
        self.check_requires: dict[str, tuple[str, ...]] = {}
        self.unobserved: set[str] = set()
        """TCU status signals the checks read that the signal map does not observe."""
        self.check_unobserved: dict[str, tuple[str, ...]] = {}
        self.uds_actions: list[UdsAction] = []

    # ------------------------------------------------------------------ top level
    def parse(
        self,
        *,
        tcu: str | None = None,
        buses: Sequence[BusSpec] = (),
        seed: int | None = None,
        fmu_nodes: Sequence[FmuNodeSpec] = (),
    ) -> Scenario:
        if "scenario" not in self.root.mapping():  # before naming unknown keys: another kind
            self.root.fail("missing 'scenario: NAME' (the top-level key that makes a scenario)")
        top = self.root.mapping(TOP_KEYS)
        name = top["scenario"].string()
        if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,99}", name):
            top["scenario"].fail(
                f"scenario name {excerpt(name)!r} must be a word of at most 100 characters "
                "(letters, digits, '_', '-', '.')"
            )
        duration_node = require(top, "duration_s", self.root)
        duration_s = duration_node.number(positive=True, maximum=_MAX_DURATION_S)
        step_ms = top["step_ms"].number(minimum=0.1, maximum=10.0) if "step_ms" in top else 1.0
        step_ns = round(step_ms * 1_000_000)
        if step_ns % 100_000:
            top["step_ms"].fail("must be a multiple of 0.1 ms")
        self.duration_ns = _to_ns(duration_s)
        if self.duration_ns % step_ns:
            duration_node.fail(f"must be a whole number of steps ({step_ms:g} ms)")
        trace_ms = (
            top["trace_ms"].number(minimum=step_ms, maximum=1000.0)
            if "trace_ms" in top
            else max(10.0, step_ms)
        )
        if "trace_ms" in top and round(trace_ms * 1_000_000) % step_ns:
            top["trace_ms"].fail(f"must be a whole number of steps ({step_ms:g} ms)")
        description = top["description"].string() if "description" in top else ""
        file_seed = top["seed"].integer(minimum=0, maximum=2**32 - 1) if "seed" in top else 0
        vehicle = self._vehicle(top["vehicle"]) if "vehicle" in top else "paper_dsg"
        signal_map = self._relative(top["signal_map"]) if "signal_map" in top else None
        if self.map_override is not None:
            signal_map = self.map_override
        self.map = load_signal_map(signal_map)
        self.names = SignalNames(self.map.observed_names(), self.map.received_names())
        tcu_spec = self._tcu(top.get("tcu"))
        if tcu is not None and tcu.startswith("fmu:"):
            own = tcu_spec.description if tcu_spec.kind == "fmu" else None
            tcu_spec = replace(tcu_spec, kind="fmu", fmu=tcu.removeprefix("fmu:"), description=own)
        elif tcu is not None:
            if tcu not in ("reference", "external"):
                raise ScenarioError(
                    f"--tcu must be 'reference', 'external' or 'fmu:PATH', not {tcu!r}"
                )
            if tcu != tcu_spec.kind:  # the file's description describes the file's TCU
                tcu_spec = replace(tcu_spec, description=None)
            tcu_spec = replace(tcu_spec, kind=cast(Literal["reference", "external"], tcu))
        if self.tcu_map_override is not None:
            tcu_spec = replace(tcu_spec, tcu_map=self.tcu_map_override)
        tcu_spec = replace(tcu_spec, description=self._description(tcu_spec))
        bus_specs = self._buses(top.get("buses"), buses)
        fmus = self._fmus(top.get("fmus"), fmu_nodes)
        tags = tuple(t.string() for t in top["tags"].sequence()) if "tags" in top else ()
        requires = self._requires(top["requires"]) if "requires" in top else ()
        xfail = top["xfail"].string() if "xfail" in top else ""
        initial = self._road(top.get("road"))
        changes = self._timeline(top.get("timeline"))
        self.ignition_offs = tuple(
            c.at_ns for c in changes if c.channel == "ignition" and c.value == 0.0
        )
        faults = self._faults(top.get("faults"))
        checks = self._checks(top.get("checks"))
        allow = self._allow(top.get("allow"))
        diagnostics = self._diagnostics(top.get("diagnostics"))
        self._check_uds(checks, diagnostics)
        return Scenario(
            name=name,
            path=self.path,
            duration_ns=self.duration_ns,
            description=description.strip(),
            seed=file_seed if seed is None else seed,
            step_ns=step_ns,
            trace_ns=round(trace_ms * 1_000_000),
            vehicle=vehicle,
            signal_map=signal_map,
            tcu=tcu_spec,
            buses=bus_specs,
            fmus=fmus,
            initial=initial,
            changes=changes,
            faults=faults,
            checks=checks,
            allow=allow,
            tags=tags,
            requires=requires,
            check_requires=tuple(self.check_requires.items()),
            unobserved=tuple(self.check_unobserved.items()),
            xfail=xfail,
            uds_actions=tuple(self.uds_actions),
            diagnostics=diagnostics,
        )

    def _requires(self, node: Node) -> tuple[str, ...]:
        """``requires: [kickdown, {limp_home: [hold_gear, fixed_gear]}]``: capabilities of the
        library's vocabulary, and what the TCU's limp home must be (kept as
        ``limp_home=KIND|KIND``)."""
        from hil.description.vocabulary import CAPABILITIES, LIMP_HOME_KINDS

        names = []
        for item in node.sequence():
            if isinstance(item.value, dict):
                kinds_node = item.mapping(("limp_home",)).get("limp_home")
                if kinds_node is None:
                    item.fail("expected a capability or {limp_home: KIND or [KIND, ...]}")
                listed = isinstance(kinds_node.value, list)
                nodes = kinds_node.sequence() if listed else [kinds_node]
                kinds = [n.choice(tuple(LIMP_HOME_KINDS), "limp-home kind") for n in nodes]
                names.append("limp_home=" + "|".join(kinds))
                continue
            names.append(item.choice(tuple(CAPABILITIES), "capability of the library"))
        return tuple(dict.fromkeys(names))

    def _relative(self, node: Node) -> Path:
        p = Path(node.string())
        resolved = p if p.is_absolute() else (self.path.parent / p)
        try:
            found = resolved.is_file()
        except (OSError, ValueError) as exc:  # a name too long for the OS, a NUL in the path
            node.fail(f"file {excerpt(str(resolved))!r}: {getattr(exc, 'strerror', None) or exc}")
        if not found:
            what = "is not a regular file" if resolved.exists() else "not found"
            node.fail(f"file {excerpt(str(resolved))!r} {what}")
        return resolved

    def _vehicle(self, node: Node) -> str:
        """A shipped vehicle name, or a vehicle file relative to the scenario."""
        vehicle = node.string()
        if vehicle.endswith((".yaml", ".yml")) or "/" in vehicle:
            return str(self._relative(node))
        return vehicle

    def _time(self, node: Node, *, end_ok: bool = True) -> int:
        """A time in seconds inside the run; as integer ns."""
        t = node.number(minimum=0.0)
        ns = _to_ns(t)
        if ns > self.duration_ns or (not end_ok and ns == self.duration_ns):
            node.fail(f"{t:g} s is beyond the run's duration ({self.duration_ns / _NS:g} s)")
        return ns

    # ------------------------------------------------------------------ tcu and buses
    def _tcu(self, node: Node | None) -> TcuSpec:
        if node is None:
            return TcuSpec()
        if node.is_scalar:
            kind = node.choice(("reference", "external"))
            return TcuSpec(kind=cast(Literal["reference", "external"], kind))
        m = node.mapping(
            (
                "type",
                "calibration",
                "startup_timeout_s",
                "step_timeout_s",
                "connect_timeout_s",
                "tcu_map",
                "description",
                "fmu",
            )
        )
        kind = m["type"].choice(("reference", "external", "fmu")) if "type" in m else "reference"
        calibration = "paper_dsg"
        if "calibration" in m:
            calibration = m["calibration"].string()
            if calibration.endswith((".yaml", ".yml")) or "/" in calibration:
                calibration = str(self._relative(m["calibration"]))
            else:
                self._check_calibration(m["calibration"], calibration)
        timeout = 2.0
        if "startup_timeout_s" in m:
            timeout = m["startup_timeout_s"].number(positive=True, maximum=60.0)
        defaults = TcuSpec()
        step_timeout, connect_timeout = (
            m[key].number(positive=True, maximum=3600.0) if key in m else default
            for key, default in (
                ("step_timeout_s", defaults.step_timeout_s),
                ("connect_timeout_s", defaults.connect_timeout_s),
            )
        )
        tcu_map: str | None = None
        if "tcu_map" in m:
            tcu_map = str(self._relative(m["tcu_map"]))
        description = None
        if "description" in m:
            description = self._load_description(m["description"])
        fmu: str | None = None
        if kind == "fmu":
            fmu = str(self._relative(require(m, "fmu", node)))
        elif "fmu" in m:
            m["fmu"].fail("fmu: names the TCU's FMU; it needs type: fmu")
        return TcuSpec(
            kind=cast(Literal["reference", "external", "fmu"], kind),
            fmu=fmu,
            calibration=calibration,
            startup_timeout_s=timeout,
            step_timeout_s=step_timeout,
            connect_timeout_s=connect_timeout,
            tcu_map=tcu_map,
            description=description,
        )

    def _load_description(self, node: Node) -> TcuDescription:
        """``tcu.description``: ``builtin:NAME`` or a file next to the scenario."""
        from hil.description.loader import BUILTIN, load_description

        spec = node.string()
        if not spec.startswith(BUILTIN):
            spec = str(self._relative(node))
        try:
            return load_description(spec)
        except DescriptionError as exc:
            if spec.startswith(BUILTIN):
                node.fail(str(exc))
            raise

    def _description(self, spec: TcuSpec) -> TcuDescription | None:
        """The description the run judges by: the override, the file's, the reference's."""
        from hil.description.loader import load_description

        if self.description_override is not None:
            return load_description(self.description_override)
        if spec.description is not None:
            return spec.description
        return _reference_description() if spec.kind == "reference" else None

    def _fmus(self, node: Node | None, extra: Sequence[FmuNodeSpec]) -> tuple[FmuNodeSpec, ...]:
        """``fmus:``, a list of ``{bus: NAME, fmu: PATH[, step_ms: MS][, terminal: NAME]}``
        (paths relative to the scenario), then the ``--fmu`` options."""
        assert self.map is not None
        specs: list[FmuNodeSpec] = []
        for entry in node.sequence() if node is not None else ():
            m = entry.mapping(("bus", "fmu", "step_ms", "terminal"))
            bus_node = require(m, "bus", entry)
            bus = bus_node.choice(tuple(self.map.buses))
            path = self._relative(require(m, "fmu", entry))
            step_ms = m["step_ms"].number(minimum=0.1, maximum=1000.0) if "step_ms" in m else None
            terminal = m["terminal"].string() if "terminal" in m else None
            specs.append(FmuNodeSpec(bus=bus, path=path, step_ms=step_ms, terminal=terminal))
        return (*specs, *extra)

    def _check_calibration(self, node: Node, name: str) -> None:
        from hil.tcu.calibration import CALIBRATIONS_DIR

        if not (CALIBRATIONS_DIR / f"{name}.yaml").is_file():
            shipped = ", ".join(sorted(p.stem for p in CALIBRATIONS_DIR.glob("*.yaml")))
            node.fail(f"no calibration named {name!r} (shipped: {shipped})")

    def _buses(self, node: Node | None, overrides: Sequence[BusSpec]) -> tuple[BusSpec, ...]:
        assert self.map is not None
        specs: dict[str, BusSpec] = {}
        if node is not None:
            for bus, spec_node in node.mapping(tuple(self.map.buses)).items():
                try:
                    specs[bus] = parse_bus_spec(f"{bus}={spec_node.string()}")
                except BusSpecError as exc:
                    spec_node.fail(str(exc))
                problem = scenario_bus_problem(specs[bus])  # a scenario stays on this machine
                if problem is not None:
                    spec_node.fail(problem)
                origin = f"{spec_node.file}: line {spec_node.line}: {spec_node.path}"
                specs[bus] = replace(specs[bus], origin=origin)  # named if it fails to open
        for spec in overrides:
            if spec.name not in self.map.buses:
                raise BusSpecError(
                    f"--bus {spec.name}: no bus named {spec.name!r} in the signal map "
                    f"{self.map.path} (it has {', '.join(sorted(self.map.buses))})"
                )
            specs[spec.name] = spec
        return tuple(specs[name] for name in sorted(specs))

    # ------------------------------------------------------------------ road and timeline
    def _road(self, node: Node | None) -> tuple[tuple[str, float], ...]:
        initial: dict[str, float] = {"selector": float(SELECTOR_CODES["P"])}
        if node is not None:
            for key, value in node.mapping(("grade_pct", "adhesion")).items():
                field, lo, hi = _CONTINUOUS[key]
                initial[field] = value.number(minimum=lo, maximum=hi)
        return tuple(sorted(initial.items()))

    def _timeline(self, node: Node | None) -> tuple[InputChange, ...]:
        if node is None:
            return ()
        changes: list[InputChange] = []
        last_at = -1
        for entry in node.sequence():
            raw = entry.mapping()
            m = raw if "uds" in raw else entry.mapping(_TIMELINE_KEYS)
            at_ns = self._time(require(m, "at_s", entry), end_ok=False)
            if at_ns < last_at:
                m["at_s"].fail(
                    f"the timeline must be in time order ({at_ns / _NS:g} s comes after "
                    f"{last_at / _NS:g} s)"
                )
            last_at = at_ns
            if "uds" in m:
                self.uds_actions.append(parse_uds_action(m, entry, at_ns))
                continue
            ramp_ns = 0
            if "ramp_s" in m:
                ramp_ns = _to_ns(m["ramp_s"].number(positive=True))
                if not any(k in m for k in _CONTINUOUS):
                    m["ramp_s"].fail(
                        "ramp_s needs a continuous input in the same entry "
                        f"({', '.join(_CONTINUOUS)})"
                    )
                if at_ns + ramp_ns > self.duration_ns:
                    m["ramp_s"].fail("the ramp ends after the run")
            inputs = [k for k in m if k not in ("at_s", "ramp_s", "note", "paddle_hold_s")]
            if not inputs:
                entry.fail(
                    "a timeline entry must set at least one input "
                    f"({', '.join((*_CONTINUOUS, 'selector', 'paddle', 'ignition'))}) or "
                    "send a request ('uds:')"
                )
            for key in inputs:
                value = m[key]
                if key in _CONTINUOUS:
                    field, lo, hi = _CONTINUOUS[key]
                    changes.append(
                        InputChange(field, at_ns, value.number(minimum=lo, maximum=hi), ramp_ns)
                    )
                elif key == "selector":
                    changes.append(InputChange("selector", at_ns, self._selector(value)))
                elif key == "ignition":
                    changes.append(InputChange("ignition", at_ns, self._ignition(value)))
                elif key == "paddle":
                    side = value.choice(("up", "down"))
                    hold = _DEFAULT_PADDLE_HOLD_S
                    if "paddle_hold_s" in m:
                        hold = m["paddle_hold_s"].number(minimum=0.02, maximum=5.0)
                    field = f"paddle_{side}"
                    changes.append(InputChange(field, at_ns, 1.0))
                    changes.append(
                        InputChange(field, min(at_ns + _to_ns(hold), self.duration_ns), 0.0)
                    )
            if "paddle_hold_s" in m and "paddle" not in m:
                m["paddle_hold_s"].fail("paddle_hold_s needs 'paddle: up|down' in the same entry")
        changes.sort(key=lambda c: c.at_ns)  # stable: the order written is kept at equal times
        return tuple(changes)

    def _ignition(self, node: Node) -> float:
        """``ignition: on|off`` (or true/false): terminal 15, sent in the IGNITION message."""
        assert self.map is not None
        sent = {q for b in self.map.buses.values() for m in b.send for _, q in m.signals}
        if "ignition" not in sent:
            node.fail(
                f"the signal map {self.map.path.name} sends no terminal 15 (no signal carries "
                "the 'ignition' quantity), so the ignition cannot be switched"
            )
        if isinstance(node.value, bool):
            return 1.0 if node.value else 0.0
        return 1.0 if node.choice(("on", "off")) == "on" else 0.0

    # ------------------------------------------------------------------ diagnostics
    def _diagnostics(self, node: Node | None) -> UdsAddressing | None:
        """The scenario's ``diagnostics:`` over the signal map's addressing."""
        assert self.map is not None
        base = self.map.diagnostics
        if node is None:
            return base
        try:
            addressing = parse_addressing(node.plain(), base)
        except ValueError as exc:
            node.fail(str(exc))
        if addressing is not None and addressing.bus not in self.map.buses:
            node.fail(f"no bus named {addressing.bus!r} in the signal map")
        return addressing

    def _check_uds(self, checks: tuple[Check, ...], diagnostics: UdsAddressing | None) -> None:
        labels = [a.label for a in self.uds_actions if a.label]
        for label in labels:
            if labels.count(label) > 1:
                raise ScenarioError(f"{self.path}: timeline: UDS label {label!r} is used twice")
        # without a diagnostics address (diagnostics: none) the scenario still loads: its UDS
        # checks are not applicable (hil.scenario.applicability), its UDS requests not sent
        for c in checks:
            if isinstance(c, UdsResponseCheck) and c.label not in labels:
                raise ScenarioError(
                    f"{self.path}: check {c.name!r}: no timeline UDS request labelled "
                    f"{c.label!r} (labels: {', '.join(labels) or 'none'})"
                )

    def _selector(self, node: Node) -> float:
        if isinstance(node.value, int) and not isinstance(node.value, bool):
            return float(node.integer(minimum=0, maximum=4))
        return float(SELECTOR_CODES[node.choice(tuple(SELECTOR_CODES))])

    # ------------------------------------------------------------------ allow
    def _allow(self, node: Node | None) -> tuple[Allowance, ...]:
        """``allow:`` entries: a message the bench receives, ``from_s``, optional ``to_s``,
        ``bus`` and ``reason``."""
        if node is None:
            return ()
        assert self.map is not None
        out: list[Allowance] = []
        for entry in node.sequence():
            m = entry.mapping(("message", "bus", "from_s", "to_s", "reason"))
            bus = m["bus"].choice(tuple(self.map.buses)) if "bus" in m else None
            msg_node = require(m, "message", entry)
            name = msg_node.string()
            where = [
                b for b, bm in self.map.buses.items() if name in {r.codec.name for r in bm.receive}
            ]
            if not where or (bus is not None and bus not in where):
                known = ", ".join(sorted(self.map.received_names()))
                msg_node.fail(
                    f"allow: {name!r} is not a message the bench receives from the TCU"
                    f" (those are: {known})"
                )
            start = self._time(require(m, "from_s", entry), end_ok=False)
            end = self._time(m["to_s"]) if "to_s" in m else None
            if end is not None and end <= start:
                m["to_s"].fail("must be after from_s")
            reason = m["reason"].string() if "reason" in m else ""
            out.append(Allowance(name, start, end, bus, reason))
        return tuple(out)

    # ------------------------------------------------------------------ faults
    def _faults(self, node: Node | None) -> tuple[Fault, ...]:
        if node is None:
            return ()
        faults: list[Fault] = []
        for entry in node.sequence():
            faults.append(self._fault(entry))
        return tuple(faults)

    def _fault(self, entry: Node) -> Fault:
        m = entry.mapping()
        families = [k for k in ("can", "sensor", "actuator") if k in m]
        if len(families) != 1:
            entry.fail(
                "a fault needs exactly one of 'can: KIND', 'sensor: KIND' or 'actuator: KIND'"
                + (f" (got {', '.join(families)})" if families else "")
            )
        family = families[0]
        kinds, params = {
            "can": (CAN_FAULT_KINDS, _CAN_PARAMS),
            "sensor": (SENSOR_FAULT_KINDS, _SENSOR_PARAMS),
            "actuator": (ACTUATOR_FAULT_KINDS, _ACTUATOR_PARAMS),
        }[family]
        kind = m[family].choice(tuple(k for k in kinds if k in params))
        required, optional = params[kind]
        entry.mapping((family, *_FAULT_COMMON, *required, *optional))
        for key in required:
            require(m, key, entry)
        start_ns = self._time(require(m, "start_s", entry), end_ok=False)
        end_ns: int | None = None
        if "duration_s" in m:
            end_ns = start_ns + _to_ns(m["duration_s"].number(positive=True))
        window = Window(start_ns, end_ns)
        label = m["label"].string() if "label" in m else ""
        if label:
            if label in self.fault_refs:
                m["label"].fail(f"fault label {label!r} is used twice")
            self.fault_refs[label] = _FaultRef(label, start_ns, end_ns)
        if family == "can":
            return self._can_fault(kind, m, entry, window, label)
        if family == "sensor":
            return self._sensor_fault(kind, m, window, label)
        return self._actuator_fault(kind, m, entry, window, label)

    def _can_fault(
        self, kind: str, m: dict[str, Node], entry: Node, window: Window, label: str
    ) -> CanFault:
        assert self.map is not None
        bus = m["bus"].choice(tuple(self.map.buses)) if "bus" in m else None
        message = None
        kw: dict[str, Any] = {}
        if "message" in m:
            given = None
            if kind == "override_signal" and "signal" in m:
                # the library's MESSAGE.SIGNAL: the message of this map carrying its quantity
                for bus_name in (bus,) if bus is not None else tuple(self.map.buses):
                    target = self.map.resolve_target(
                        bus_name, str(m["message"].value), str(m["signal"].value)
                    )
                    if target is not None:
                        given = target[0]
                        break
            message, bus = self._message(m["message"], bus, given)
            received = {r.codec.name for r in self.map.buses[bus].receive}
            if message in received and kind not in _RX_KINDS:
                m[_family_key(m)].fail(
                    f"{message} is sent by the TCU; on what the bench receives it can only "
                    f"{', '.join(_RX_KINDS)} (not {kind})"
                )
        assert bus is not None  # required for bus-wide kinds; found from the message otherwise
        if "probability" in m:
            kw["probability"] = m["probability"].number(minimum=0.0, maximum=1.0)
        if "delay_ms" in m:
            kw["delay_ms"] = m["delay_ms"].number(positive=True, maximum=10_000.0)
        if "step" in m:
            kw["step"] = m["step"].integer(minimum=2, maximum=14)
        if "cycle_ms" in m:
            kw["cycle_ms"] = m["cycle_ms"].number(minimum=1.0, maximum=10_000.0)
        if "rate_hz" in m:
            kw["rate_hz"] = m["rate_hz"].number(positive=True, maximum=20_000.0)
        if "frame_id" in m:
            kw["frame_id"] = m["frame_id"].integer(minimum=0, maximum=0x1FFFFFFF)
        if "length" in m:
            kw["length"] = m["length"].integer(minimum=0, maximum=64)
        if kind == "override_signal":
            assert message is not None
            kw["signal"], kw["value"] = self._override(
                m["signal"], m["value"], bus, message, str(m["message"].value)
            )
            if kw["signal"] != m["signal"].value:
                kw["named_signal"] = str(m["signal"].value)
        if message is not None and message != m["message"].value:
            kw["named"] = str(m["message"].value)  # a library name, landed on this matrix
        return CanFault(kind=kind, bus=bus, window=window, message=message, label=label, **kw)

    def _message(self, node: Node, bus: str | None, given: str | None = None) -> tuple[str, str]:
        """Find the message on the bench's buses; return (message, bus)."""
        assert self.map is not None
        given = given if given is not None else node.string()
        where: list[str] = []
        resolved: dict[str, str] = {}
        for bus_name, bus_map in self.map.buses.items():
            names = {m.codec.name for m in bus_map.send} | {m.codec.name for m in bus_map.receive}
            # a library name (ENG_1 ...) stands for the message of this map with its quantities
            resolved[bus_name] = self.map.resolve_message(bus_name, given)
            if resolved[bus_name] in names:
                where.append(bus_name)
        name = resolved[where[0]] if len(where) == 1 else given
        if bus is not None:
            if bus not in where:
                node.fail(f"bus {bus!r} has no message {given!r} that the bench sends or receives")
            return resolved[bus], bus
        if not where:
            known = sorted(
                {s.codec.name for b in self.map.buses.values() for s in b.send}
                | {r.codec.name for b in self.map.buses.values() for r in b.receive}
            )
            node.fail(f"no bus carries a message {name!r} (known: {', '.join(known)})")
        if len(where) > 1:
            node.fail(f"message {name!r} is on buses {', '.join(where)}; say which with 'bus:'")
        return name, where[0]

    def _override(
        self, sig: Node, val: Node, bus: str, message: str, named: str
    ) -> tuple[str, float]:
        assert self.map is not None
        db = self.map.buses[bus].db
        codec = db.by_name(message)
        signal = sig.string()
        target = self.map.resolve_target(bus, named, signal)
        if target is not None and target[0] == message:
            signal = target[1]
        if signal not in codec.signal_names:
            sig.fail(
                f"message {message!r} has no signal {signal!r} "
                f"(it has {', '.join(codec.signal_names)})"
            )
        dbc_signal = db.cantools_signal(message, signal)
        if isinstance(val.value, str):  # a value-table name, e.g. SNA: sent as it is
            labels = {str(v).strip().lower(): int(r) for r, v in (dbc_signal.choices or {}).items()}
            raw = labels.get(val.value.strip().lower())
            if raw is None:
                val.fail(
                    f"{message}.{signal} has no value named {val.value!r} (it has "
                    f"{', '.join(str(v) for v in (dbc_signal.choices or {}).values()) or 'none'})"
                )
            if raw in codec.layouts[signal].reserved:
                return signal, float("nan")  # the encoder sends the reserved value (SNA/Error)
            return signal, raw * float(dbc_signal.scale) + float(dbc_signal.offset)
        value = val.number()
        lo, hi = dbc_signal.minimum, dbc_signal.maximum
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            val.fail(
                f"{value:g} is outside {message}.{signal}'s range "
                f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
            )
        return signal, value

    def _sensor_fault(self, kind: str, m: dict[str, Node], window: Window, label: str) -> Fault:
        quantity = m["quantity"].choice(
            field_names(Sensors), "sensor quantity of the plant (plant.interface.Sensors)"
        )
        offset = m["offset"].number() if "offset" in m else 0.0
        sigma = m["sigma"].number(positive=True) if "sigma" in m else 0.0
        return SensorFault(kind, quantity, window, offset=offset, sigma=sigma, label=label)

    def _actuator_fault(
        self, kind: str, m: dict[str, Node], entry: Node, window: Window, label: str
    ) -> Fault:
        clutch = m["clutch"].integer(minimum=1, maximum=2) if "clutch" in m else 0
        factor = 1.0
        if "factor" in m:
            factor = m["factor"].number(minimum=0.0, maximum=1.0)
            if factor == 1.0:
                m["factor"].fail("a factor of 1 is no fault; use a value below 1")
        heat_w = m["heat_w"].number(positive=True, maximum=1e6) if "heat_w" in m else 0.0
        rail = 0
        if kind == "sync_fail":
            if ("rail" in m) == ("gear" in m):
                entry.fail("sync_fail needs exactly one of 'rail: 1-4' or 'gear: 1-6|R'")
            if "rail" in m:
                rail = m["rail"].integer(minimum=1, maximum=4)
            else:
                rail = self._rail_of_gear(m["gear"])
        return ActuatorFault(
            kind, window, clutch=clutch, rail=rail, factor=factor, heat_w=heat_w, label=label
        )

    def _rail_of_gear(self, node: Node) -> int:
        gear = -1 if node.value == "R" else node.integer(minimum=1, maximum=6)
        for i, pair in enumerate(RAIL_GEARS):
            if gear in pair:
                return i + 1
        node.fail(f"no rail carries gear {node.value}")

    # ------------------------------------------------------------------ checks
    def _checks(self, node: Node | None) -> tuple[Check, ...]:
        if node is None:
            return ()
        checks: list[Check] = []
        seen: dict[str, int] = {}
        for entry in node.sequence():
            check = self._check(entry)
            if check.name in seen:
                where = entry.mapping().get("name", entry)
                where.fail(
                    f"check name {check.name!r} is used twice (first on line "
                    f"{seen[check.name]}); give one a 'name:'"
                )
            seen[check.name] = entry.line
            checks.append(check)
            if self.unobserved:
                self.check_unobserved[check.name] = tuple(sorted(self.unobserved))
                self.unobserved = set()
            requires = entry.mapping().get("requires")
            if requires is not None:
                self.check_requires[check.name] = self._requires(requires)
        return tuple(checks)

    def _check(self, entry: Node) -> Check:
        m = entry.mapping()
        kinds = [k for k in _CHECK_KINDS if k in m]
        if len(kinds) != 1:
            entry.fail(
                f"a check needs exactly one of {', '.join(_CHECK_KINDS)}"
                + (f" (got {', '.join(kinds)})" if kinds else "")
            )
        kind = kinds[0]
        name = m["name"].string() if "name" in m else None
        if kind.startswith("uds_"):
            return self._uds_check(kind, m, entry, name)
        if kind == "metric":
            entry.mapping(("metric", "name", "requires", "shifts", *_VALIDATOR_KEYS))
            return self._metric_check(m, entry, name)
        if kind == "measure":
            entry.mapping(
                ("measure", "name", "requires", "stat", "unit", *_VALIDATOR_KEYS, *_WINDOW_KEYS)
            )
            return self._measure_check(m, entry, name)
        if kind == "dtc":
            entry.mapping(
                (kind, "name", "requires", "reported", "latched", *_WINDOW_KEYS, *_CALIBRATED_KEYS)
            )
            return self._dtc_check(m, entry, name)
        entry.mapping((kind, "name", "requires", *_WINDOW_KEYS))
        expression = self._expression(m[kind])
        mode = cast(Literal["always", "never", "eventually"], kind)
        start, end, latency, trigger = self._window(m, entry, mode)
        default = f"{kind} {expression.text}"
        return ConditionCheck(name or default, mode, expression, start, end, latency, trigger)

    def _uds_check(self, kind: str, m: dict[str, Node], entry: Node, name: str | None) -> Check:
        poll_keys = ("poll_ms",)
        if kind == "uds_response":
            entry.mapping(("uds_response", "name", "requires", "positive", "nrc", "timing"))
            label = m["uds_response"].string()
            labels = [a.label for a in self.uds_actions if a.label]  # the timeline is read first
            if label not in labels:
                m["uds_response"].fail(
                    f"no timeline UDS request labelled {label!r} (labels: "
                    f"{', '.join(repr(x) for x in labels) or 'none'})"
                )
            expects = [k for k in ("positive", "nrc", "timing") if k in m]
            if len(expects) != 1:
                entry.fail(
                    "uds_response needs exactly one of positive: true, nrc: CODE, timing: p2"
                )
            expect = expects[0]
            nrc = None
            if expect == "positive" and not m["positive"].boolean():
                m["positive"].fail("write 'positive: true' (or check an 'nrc:')")
            if expect == "timing":
                m["timing"].choice(("p2",))
            if expect == "nrc":
                nrc = self._nrc(m["nrc"])
            default = f"{label}: {expect}" + (f" 0x{nrc:02X}" if nrc is not None else "")
            return UdsResponseCheck(name or default, label, expect, nrc)
        if kind == "uds_dtc":
            entry.mapping(("uds_dtc", "name", "requires", "status", "reported", "snapshot",
                           "number", *poll_keys, *_WINDOW_KEYS, *_CALIBRATED_KEYS))  # fmt: skip
            if "after" in m:
                m["after"].fail("UDS checks take from_s/to_s, after_fault/during_fault, not after:")
            fault_class = self._fault_class(m["uds_dtc"])
            if fault_class is not None:
                number = dtc_number(m["number"]) if "number" in m else 0
            else:
                if "number" in m:
                    m["number"].fail("'number:' names which DTC of a fault class is expected")
                number = 0 if m["uds_dtc"].value == "any" else dtc_number(m["uds_dtc"])
            if number == 0 and fault_class is None and "snapshot" in m:
                m["snapshot"].fail("a snapshot needs one DTC or fault class, not 'any'")
            status = 0x08
            if "status" in m:
                try:
                    status = status_mask(m["status"].plain())
                except ValueError as exc:
                    m["status"].fail(str(exc))
                if status == 0:
                    m["status"].fail("a status with no bit set says nothing; name a bit")
            reported = m["reported"].boolean() if "reported" in m else True
            mode = "eventually" if reported else "never"
            window = self._calibrated(m, entry, mode, fault_class)
            if window is None:
                start, end, latency, _ = self._window(m, entry, mode)
            else:
                start, end, latency = window.fault_start_ns, self.duration_ns, window.latency
            snapshot = self._snapshot_limits(m["snapshot"]) if "snapshot" in m else ()
            if snapshot and not reported:
                m["snapshot"].fail("a snapshot can only be checked on a DTC that is reported")
            text = fault_class if fault_class is not None and not number else dtc_text(number)
            default = f"DTC {text} {'' if reported else 'not '}{'/'.join(status_names(status))}"
            return UdsDtcCheck(
                name or default, number, text, status, reported, start, end, latency,
                self._poll_ns(m), snapshot, fault_class=fault_class, window=window,
            )  # fmt: skip
        entry.mapping(("uds_did", "name", "requires", "field", "format", "scale", "offset",
                       "stat", "unit", *poll_keys, *_VALIDATOR_KEYS, *_WINDOW_KEYS))  # fmt: skip
        if "after" in m:
            m["after"].fail("UDS checks take from_s/to_s, after_fault/during_fault, not after:")
        key = did_key(m["uds_did"])
        codec: DidCodec | None = None
        did = key if isinstance(key, int) else 0
        unit = str(m["unit"].value) if "unit" in m else ""
        if "format" in m:
            if not isinstance(key, int):
                m["format"].fail(f"DID {key} is read with the layout its description gives; "
                                 "'format:' is for a DID given by number")  # fmt: skip
            fmt = m["format"].string().lstrip("<>!=")
            if fmt not in ("B", "b", "H", "h", "I", "i"):
                m["format"].fail(f"format {fmt!r}: expected one of B, b, H, h, I, i (big-endian)")
            if "field" in m:
                m["field"].fail("a DID read with 'format:' has one field, 'value'")
            scale = m["scale"].number() if "scale" in m else 1.0
            offset = m["offset"].number() if "offset" in m else 0.0
            codec = FieldCodec((Field("value", fmt, scale, offset, unit),))
            field_name = "value"
        else:
            for k in ("scale", "offset"):
                if k in m:
                    m[k].fail(f"'{k}:' goes with 'format:'; without it the DID is read with "
                              "its described layout")  # fmt: skip
            field_name = m["field"].string() if "field" in m else ""
        stat = m["stat"].choice(("last", "first", "min", "max", "mean")) if "stat" in m else "last"
        validator = self._validator(m, entry)
        start, end, _, _ = self._window(m, entry, "measure")
        what = f"0x{key:04X}" if isinstance(key, int) else key
        default = f"DID {what}{' ' + field_name if field_name else ''} {stat}"
        return UdsDidCheck(
            name or default, did, field_name, codec, stat, unit, validator, start, end,
            self._poll_ns(m), key=key,
        )  # fmt: skip

    def _fault_class(self, node: Node) -> str | None:
        """A fault class of the library's vocabulary, or None (a number, ``any``, ``none``)."""
        from hil.description.vocabulary import FAULT_CLASSES

        value = node.value
        if not isinstance(value, str) or value in ("any", "none") or value[:1].isdigit():
            return None
        if value not in FAULT_CLASSES:
            known = ", ".join(FAULT_CLASSES)
            node.fail(f"{value!r} is not a fault class of the library (known: {known})")
        return value

    def _calibrated(
        self, m: dict[str, Node], entry: Node, mode: str, fault_class: str | None
    ) -> CalibratedWindow | None:
        """A window that follows the TCU's calibration (``reaction_ms:``), or None."""
        anchors: list[str] = [
            k for k in ("after_heal", "after_aging", "before_aging", "below_debounce") if k in m
        ]
        if "reaction_ms" not in m:
            if anchors:
                m[anchors[0]].fail(f"{anchors[0]} needs 'reaction_ms:' (the reaction budget)")
            if "fault_class" in m:
                m["fault_class"].fail("fault_class: goes with reaction_ms")
            return None
        budget = _to_ns(m["reaction_ms"].number(minimum=0.0, maximum=600_000.0) / 1000.0)
        if "after_fault" in m:
            anchors.insert(0, "after_fault")
        if len(anchors) != 1:
            m["reaction_ms"].fail(
                "reaction_ms needs exactly one of after_fault (the DTC's debounce), after_heal "
                "(its heal time), after_aging, before_aging (its aging cycles)"
            )
        anchor = anchors[0]
        for key in ("within_ms", "skip_ms", "during_fault", "after"):
            if key in m:
                m[key].fail(f"{key} does not combine with reaction_ms (the window follows the "
                            "TCU's calibration)")  # fmt: skip
        if anchor == "after_fault" and mode != "eventually":
            m["reaction_ms"].fail("after_fault with reaction_ms times a DTC being set: use it on "
                                  "a check that the DTC is reported")  # fmt: skip
        allowed_ends = {
            "after_fault": (),
            "after_heal": ("to_s",),
            "after_aging": ("to_s",),
            "before_aging": ("from_s",),
            "below_debounce": ("to_s",),
        }[anchor]
        if anchor == "below_debounce" and mode != "never":
            m[anchor].fail("below_debounce checks that a DTC is not set: use it with "
                           "'reported: false' (uds_dtc) or 'dtc: none'")  # fmt: skip
        for key in ("from_s", "to_s"):
            if key in m and key not in allowed_ends:
                m[key].fail(f"{key} does not combine with {anchor} and reaction_ms")
        if anchor == "before_aging" and "from_s" not in m:
            entry.fail("before_aging needs 'from_s:' (where the window starts)")
        if "fault_class" in m:
            if fault_class is not None:
                m["fault_class"].fail("the check names its fault class already")
            fault_class = self._fault_class(m["fault_class"])
        if fault_class is None:
            m["reaction_ms"].fail(
                "a window that follows the TCU's calibration needs a fault class (the check's, "
                "or 'fault_class: CLASS')"
            )
        label = m[anchor].string()
        ref = self.fault_refs.get(label)
        if ref is None:
            known = ", ".join(sorted(self.fault_refs)) or "none; give a fault a 'label:'"
            m[anchor].fail(f"no fault labelled {label!r} (labels: {known})")
        if anchor != "after_fault" and ref.end_ns is None:
            m[anchor].fail(f"fault {label!r} has no end (duration_s): it never heals or ages")
        kind = {
            "after_fault": "debounce",
            "after_heal": "heal",
            "after_aging": "aging",
            "before_aging": "before_aging",
            "below_debounce": "below_debounce",
        }[anchor]
        return CalibratedWindow(
            cast(WindowKind, kind),
            fault_class,
            label,
            ref.start_ns,
            ref.end_ns,
            budget,
            self.duration_ns,
            start_ns=self._time(m["from_s"]) if "from_s" in m else None,
            end_ns=self._time(m["to_s"]) if "to_s" in m else None,
            ignition_offs=self.ignition_offs,
        )

    def _poll_ns(self, m: dict[str, Node]) -> int:
        if "poll_ms" not in m:
            return 100_000_000
        return _to_ns(m["poll_ms"].number(minimum=10.0, maximum=10_000.0) / 1000.0)

    def _nrc(self, node: Node) -> int:
        value = node.value
        if isinstance(value, str) and not value.lower().startswith("0x"):
            codes = {nrc_name(c): c for c in range(0x10, 0x100) if Response.Code.get_name(c)}
            if value not in codes:
                node.fail(f"{value!r} is not an NRC name (e.g. requestOutOfRange) nor a number")
            return codes[value]
        if isinstance(value, str):
            try:
                value = int(value, 16)
            except ValueError:
                node.fail(f"{value!r} is not hex")
        if isinstance(value, bool) or not isinstance(value, int) or not 0x10 <= value <= 0xFF:
            node.fail(f"an NRC is a byte 0x10-0xFF, got {value!r}")
        return value

    def _snapshot_limits(self, node: Node) -> tuple[SnapshotLimit, ...]:
        """``snapshot: {vehicle_speed: [MIN, MAX], gear.actual: [1, 6], 0x2010.speed: ...}``:
        DIDs by library name or number, resolved (with their layouts) through the TCU
        description before the run."""
        from hil.description.vocabulary import DID_NAMES

        limits = []
        for key, value in node.mapping().items():
            did_text, _, field_name = key.partition(".")
            did_key: str | int = did_text
            if did_text not in DID_NAMES:
                try:
                    did_key = int(did_text, 16)
                except ValueError:
                    value.fail(f"{key!r}: {did_text!r} is not a DID name of the library (known: "
                               f"{', '.join(DID_NAMES)}) nor a hex DID number")  # fmt: skip
                if not 0 <= did_key <= 0xFFFF:
                    value.fail(f"{key!r}: a DID has 2 bytes (0x0000-0xFFFF)")
            pair = value.sequence()
            if len(pair) != 2:
                value.fail("expected [MIN, MAX]")
            low, high = pair[0].number(), pair[1].number()
            if low > high:
                value.fail(f"minimum {low:g} is above maximum {high:g}")
            did = did_key if isinstance(did_key, int) else 0
            limits.append(SnapshotLimit(did, field_name, low, high, key, did_key))
        return tuple(limits)

    def _metric_check(self, m: dict[str, Node], entry: Node, name: str | None) -> MetricCheck:
        metric = m["metric"].string()
        info = metric_info(metric)
        if info is None:
            from .metrics import METRICS

            hint = ", ".join(sorted(METRICS)) + ", gear_N_speed_kmh, gear_N_time_s"
            m["metric"].fail(f"unknown metric {metric!r} (known: {hint})")
        shifts = None
        if "shifts" in m:
            if not info.per_shift:
                m["shifts"].fail(f"metric {metric!r} is not per shift; 'shifts' does not apply")
            shifts = str(m["shifts"].value)
            if not valid_shift_filter(shifts):
                m["shifts"].fail(f"{shifts!r} must be 'N-M' (gears 1-6), 'up', 'down' or 'any'")
        validator = self._validator(m, entry)
        default = metric if shifts is None else f"{metric}[{shifts}]"
        return MetricCheck(name or default, metric, info.unit, validator, shifts)

    def _measure_check(self, m: dict[str, Node], entry: Node, name: str | None) -> MeasureCheck:
        expression = self._expression(m["measure"])
        stat = m["stat"].choice(_STATS) if "stat" in m else "mean"
        unit = str(m["unit"].value) if "unit" in m and m["unit"].value is not None else ""
        validator = self._validator(m, entry)
        start, end, _, trigger = self._window(m, entry, "measure")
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

    def _dtc_check(self, m: dict[str, Node], entry: Node, name: str | None) -> ConditionCheck:
        """``dtc: CLASS|[CLASS, ...]|CODE|any|none``: the TCU status's active DTC code
        (``tcu_active_dtc``).  A fault class compares it with the status codes the TCU
        description gives that class's DTCs (once resolved); ``reported: false`` checks it
        never shows, ``latched: true`` that it shows at every sample of the window (for DTCs
        the description declares latched)."""
        node = m["dtc"]
        signal = "tcu_active_dtc"
        classes: tuple[str, ...] = ()
        if isinstance(node.value, list):
            found = [self._fault_class(item) for item in node.sequence()]
            if not found or any(c is None for c in found):
                node.fail("a list of DTCs names fault classes of the library")
            classes = tuple(c for c in found if c is not None)
        elif (fault_class := self._fault_class(node)) is not None:
            classes = (fault_class,)
        if node.value in ("any", "none") or classes:
            text = "tcu_active_dtc != 0"  # a class's codes replace it once resolved
            label = str(node.value) if not classes else "/".join(classes)
        else:
            code = node.integer(minimum=1, maximum=0xFFFFFFFF)
            text = f"tcu_active_dtc == 0x{code:04X}"
            label = f"0x{code:04X}"
        del signal  # a map without it makes the check not applicable (see _parse_expression)
        for key in ("reported", "latched"):
            if key in m and not classes:
                m[key].fail(f"'{key}:' goes with 'dtc: CLASS' (for any or none, use dtc: none)")
        reported = m["reported"].boolean() if "reported" in m else True
        latched = m["latched"].boolean() if "latched" in m else False
        if latched and not reported:
            m["latched"].fail("a DTC that is not reported cannot be latched")
        expression = self._parse_expression(text, node)
        mode: Literal["always", "never", "eventually"] = "eventually"
        if node.value == "none" or not reported:
            mode = "never"
        elif latched:
            mode = "always"
        window = self._calibrated(m, entry, mode, classes[0] if classes else None)
        if window is not None:
            start, end, latency, trigger = window.fault_start_ns, self.duration_ns, False, None
            latency = window.latency
        else:
            start, end, latency, trigger = self._window(m, entry, mode)
        what = {"never": "not ", "always": "latched ", "eventually": ""}[mode]
        default = "dtc none" if node.value == "none" else f"dtc {what}{label}"
        return ConditionCheck(
            name or default, mode, expression, start, end, latency, trigger,
            dtc_classes=classes, window=window, latched=latched,
        )  # fmt: skip

    def _expression(self, node: Node) -> Expression:
        if not isinstance(node.value, str):
            node.fail(f"expected a condition such as 'gear == 3', got {node.value!r}")
        return self._parse_expression(node.value, node)

    def _parse_expression(self, text: str, node: Node) -> Expression:
        """Parse ``text`` against the signal map's names.  A TCU status signal of the library
        (``tcu_active_dtc`` ...) the map does not observe is accepted and noted: the check is
        not applicable on that matrix (its TCU map carries no such field), not bad input."""
        from .applicability import STATUS_SIGNALS

        def known(name: str) -> bool:
            if self.names.known(name):
                return True
            if name in STATUS_SIGNALS:
                self.unobserved.add(name)
                return True
            return False

        try:
            return parse_expression(text, known)
        except ExpressionError as exc:
            node.fail(str(exc))

    def _validator(self, m: dict[str, Node], entry: Node) -> Validator:
        keys = [k for k in _VALIDATOR_KEYS if k in m]
        if len(keys) != 1:
            entry.fail(
                f"needs exactly one limit: {', '.join(_VALIDATOR_KEYS)}"
                + (f" (got {', '.join(keys)})" if keys else "")
            )
        key = keys[0]
        node = m[key]
        if key == "in_range":
            pair = node.sequence()
            if len(pair) != 2:
                node.fail("in_range needs [MIN, MAX]")
            lo, hi = pair[0].number(), pair[1].number()
            if lo > hi:
                node.fail(f"in_range minimum {lo:g} is above its maximum {hi:g}")
            return InRange(lo, hi)
        if key == "at_most":
            return AtMost(node.number())
        if key == "at_least":
            return AtLeast(node.number())
        if key == "equals":
            return Equals(node.number())
        if key == "within":
            w = node.mapping(("target", "tolerance"))
            target = require(w, "target", node).number()
            return WithinTolerance(target, require(w, "tolerance", node).number(minimum=0.0))
        w = node.mapping(("target", "percent"))
        target = require(w, "target", node).number()
        return WithinPercent(target, require(w, "percent", node).number(positive=True))

    def _window(
        self, m: dict[str, Node], entry: Node, mode: str
    ) -> tuple[int, int, bool, Trigger | None]:
        """(start_ns, end_ns, latency, trigger) of a check's window; see scenarios/README.md.

        The start is ``from_s``, a fault's start (``after_fault``/``during_fault``) or, with
        ``after: EXPR``, the first instant EXPR holds (searched from ``from_s``); ``skip_ms``
        delays it.  The end is ``to_s``, the fault's end (``during_fault``), ``within_ms`` after
        the start, or the end of the run.
        """
        anchors = [k for k in ("after_fault", "during_fault", "after") if k in m]
        if len(anchors) > 1:
            m[anchors[1]].fail(
                f"use one of after_fault, during_fault, after; not {anchors[0]} and {anchors[1]}"
            )
        anchor = anchors[0] if anchors else None
        if anchor in ("after_fault", "during_fault") and "from_s" in m:
            m["from_s"].fail(f"use either from_s or {anchor}, not both")
        if "within_ms" in m and ("to_s" in m or "during_fault" in m):
            m["within_ms"].fail("use either within_ms or an end (to_s, during_fault), not both")
        if "within_ms" in m and "skip_ms" in m:
            m["skip_ms"].fail("skip_ms does not combine with within_ms")
        start = 0
        end = self.duration_ns
        if "from_s" in m:
            start = self._time(m["from_s"])
        if anchor in ("after_fault", "during_fault"):
            ref_node = m[anchor]
            label = ref_node.string()
            ref = self.fault_refs.get(label)
            if ref is None:
                known = ", ".join(sorted(self.fault_refs)) or "none; give a fault a 'label:'"
                ref_node.fail(f"no fault labelled {label!r} (labels: {known})")
            start = ref.start_ns
            if anchor == "during_fault" and ref.end_ns is not None:
                end = min(ref.end_ns, self.duration_ns)
        within = _to_ns(m["within_ms"].number(positive=True) / 1000.0) if "within_ms" in m else None
        skip = _to_ns(m["skip_ms"].number(minimum=0.0) / 1000.0) if "skip_ms" in m else 0
        latency = within is not None and mode == "eventually"
        if "to_s" in m:
            end = self._time(m["to_s"])
        trigger = None
        if anchor == "after":
            trigger = Trigger(self._expression(m["after"]), skip_ns=skip, within_ns=within)
        else:
            if within is not None:
                end = min(start + within, self.duration_ns)
            start += skip
        if end <= start:
            entry.fail(f"the check's window is empty ({start / _NS:g} s to {end / _NS:g} s)")
        return start, end, latency, trigger


def _family_key(m: dict[str, Node]) -> str:
    """The family key (``can``/``sensor``/``actuator``) of a fault entry."""
    return next(k for k in ("can", "sensor", "actuator") if k in m)


def _to_ns(seconds: float) -> int:
    return round(seconds * _NS)
