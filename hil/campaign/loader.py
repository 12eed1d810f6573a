"""Read a campaign file into a validated :class:`~hil.campaign.model.Campaign`.

Same rules as scenarios (it uses the scenario's YAML reader, :mod:`hil.scenario.source`): one
line ``<file>: line N: <where>: <problem>`` for any mistake, found before anything runs or is
written.  Beyond the file's own shape, the loader builds a variant at each end of every
parameter's domain and loads it through the normal scenario loader (and the vehicle and
calibration loaders), so a value that makes a scenario invalid is reported against the
campaign's line, not discovered on a worker.  The format: ``docs/campaign-format.md``.
"""

from __future__ import annotations

import copy
import math
import re
import tempfile
from pathlib import Path
from typing import Any, Literal, cast

from hil.config.campaign import CAMPAIGN, MAX_VARIANTS, SEARCH_GOALS
from hil.config.schema import Section
from hil.config_yaml import load_config_yaml
from hil.errors import ConfigError, HilError, ScenarioError
from hil.input_files import read_input_text
from hil.scenario.loader import load_scenario
from hil.scenario.metrics import METRICS, metric_info
from hil.scenario.source import Node, load_yaml_file, load_yaml_text
from hil.yaml_source import MAX_SCENARIO_BYTES, closest
from plant import PlantConfigError, load_vehicle
from plant.loader import vehicle_path

from .model import Campaign, Design, Distribution, Parameter, ReportSpec, Scalar, Search
from .paths import ParamPath, PathError, parse_path, set_value
from .variants import SCENARIO_FILE, VariantTask, build_task, write_documents

__all__ = [
    "MAX_VARIANTS",
    "TOP_KEYS",
    "check_budget",
    "load_campaign",
    "load_campaign_text",
    "metric_columns",
]

TOP_KEYS = tuple(key.name for key in CAMPAIGN.keys)
"""The top-level keys of a campaign file (declared in :data:`hil.config.campaign.CAMPAIGN`)."""


def metric_columns() -> tuple[str, ...]:
    """The scalar metrics a results row holds: the catalog, then gear N's first time/speed."""
    gears = [f"gear_{g}_{what}" for g in range(1, 7) for what in ("time_s", "speed_kmh")]
    return (*METRICS, *gears)


def load_campaign(path: Path | str, *, budget: int | None = None) -> Campaign:
    """Load and validate the campaign file ``path``; ``budget`` is the CLI's size knob
    (see docs/campaign-format.md).  Raises a :class:`~hil.errors.ConfigError`."""
    path = Path(path)
    # read once, under the input limits, and named for what it is (it said "the scenario")
    text = read_input_text(path, what="campaign", error=ScenarioError, limit=MAX_SCENARIO_BYTES)
    return _Parser(path, load_yaml_text(text, str(path)), text, budget).parse()


def load_campaign_text(
    text: str, path: Path | str = "<campaign>", *, budget: int | None = None
) -> Campaign:
    """Like :func:`load_campaign` from text (``base:`` resolves against ``path``'s folder)."""
    path = Path(path)
    return _Parser(path, load_yaml_text(text, str(path)), text, budget).parse()


def check_budget(budget: int | None) -> None:
    """``--budget`` bounded before anything is read, allocated or written: at most as many
    variants as a campaign file may ask for itself (:data:`MAX_VARIANTS`)."""
    if budget is not None and not 1 <= budget <= MAX_VARIANTS:
        raise ConfigError(f"--budget {budget}: must be 1 to {MAX_VARIANTS:,} variants")


class _Parser:
    def __init__(self, path: Path, root: Node, text: str, budget: int | None) -> None:
        check_budget(budget)
        self.path = path
        self.root = root
        self.text = text
        self.budget = budget

    def parse(self) -> Campaign:
        top = CAMPAIGN.read(self.root)
        name = top["campaign"]
        description = top["description"].strip() if top["description"] is not None else ""
        seed = top["seed"]
        base = self._file(top.at("base"))
        scenario = load_scenario(base)  # the base itself must be a valid scenario
        base_data = _absolute_paths(load_yaml_file(base).plain(), base.parent)
        check_names = tuple(c.name for c in scenario.checks)
        if top["checks"] is not None:
            base_data, check_names = self._keep_checks(top.at("checks"), base_data, check_names)
        if top["set"] is not None:
            for key, value in top["set"].items():
                path = self._path(value, key)
                if path.document != "scenario":
                    value.fail(f"'set' writes the scenario only, not {path.document}: files")
                self._apply(value, base_data, path, value.plain())
        params_node = top.at("parameters")
        params: Section = top["parameters"]
        parameters = tuple(
            self._parameter(key, params.at(key), spec) for key, spec in params.items()
        )
        if not parameters:
            params_node.fail("a campaign needs at least one parameter")
        documents = {path.document for p in parameters for path in p.paths}
        vehicle_data = self._vehicle_data(base_data) if "vehicle" in documents else None
        calibration_data = self._calibration_data(base_data) if "calibration" in documents else None
        design = None
        if top["design"] is not None:
            design, parameters = self._design(top.at("design"), top["design"], parameters)
        search = (
            self._search(top["search"], parameters, check_names)
            if top["search"] is not None
            else None
        )
        report = self._report(top["report"], parameters, check_names)
        campaign = Campaign(
            name=name,
            path=self.path,
            text=self.text,
            base=base,
            base_data=base_data,
            vehicle_data=vehicle_data,
            calibration_data=calibration_data,
            parameters=parameters,
            check_names=check_names,
            metric_names=metric_columns(),
            description=description,
            seed=seed,
            design=design,
            search=search,
            report=report,
        )
        self._try_variants(campaign, params_node)
        return campaign

    # ------------------------------------------------------------------ helpers
    def _file(self, node: Node) -> Path:
        p = Path(node.string())
        resolved = (p if p.is_absolute() else self.path.parent / p).resolve()
        if not resolved.is_file():
            node.fail(f"file {str(resolved)!r} not found")
        return resolved

    def _path(self, node: Node, text: str) -> ParamPath:
        try:
            return parse_path(text)
        except PathError as exc:
            node.fail(str(exc))

    def _apply(self, node: Node, data: dict[str, Any], path: ParamPath, value: Any) -> None:
        try:
            set_value(data, path, value)
        except PathError as exc:
            node.fail(str(exc))

    def _keep_checks(
        self, node: Node, data: dict[str, Any], names: tuple[str, ...]
    ) -> tuple[dict[str, Any], tuple[str, ...]]:
        wanted = [n.string() for n in node.sequence()]
        for item, label in zip(node.sequence(), wanted, strict=True):
            if label not in names:
                item.fail(f"the base scenario has no check {label!r} (it has: {', '.join(names)})")
        keep = [i for i, n in enumerate(names) if n in wanted]
        data = copy.deepcopy(data)
        data["checks"] = [data["checks"][i] for i in keep]
        return data, tuple(names[i] for i in keep)

    # ------------------------------------------------------------------ parameters
    def _parameter(self, name: str, node: Node, m: Section) -> Parameter:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            node.fail(f"parameter name {name!r} must be an identifier (letters, digits, '_')")
        if name in metric_columns() or name in ("variant", "status", "passed", "seed", "error"):
            node.fail(f"parameter name {name!r} is taken by a results.csv column; choose another")
        path_node = m.at("path")
        raw_paths = path_node.sequence() if isinstance(path_node.value, list) else [path_node]
        paths = tuple(self._path(p, p.string()) for p in raw_paths)
        if m["values"] is not None:
            return Parameter(name, paths, values=tuple(m["values"]), line=node.line)
        if m["range"] is not None:
            return Parameter(name, paths, bounds=m["range"], count=m["count"], line=node.line)
        return Parameter(name, paths, distribution=_distribution(m["distribution"]), line=node.line)

    def _vehicle_data(self, data: dict[str, Any]) -> dict[str, Any]:
        name = data.get("vehicle", "paper_dsg")
        try:
            path = vehicle_path(str(name))
        except PlantConfigError as exc:
            raise ConfigError(str(exc)) from None
        return _read_mapping(path, "vehicle")

    def _calibration_data(self, data: dict[str, Any]) -> dict[str, Any]:
        from hil.tcu.calibration import CALIBRATIONS_DIR

        tcu = data.get("tcu")
        if tcu == "external" or (isinstance(tcu, dict) and tcu.get("type") == "external"):
            self.root.fail("'calibration:' parameters need the reference TCU; the base is external")
        name = tcu.get("calibration", "paper_dsg") if isinstance(tcu, dict) else "paper_dsg"
        path = Path(name)
        if not path.is_absolute():
            path = CALIBRATIONS_DIR / f"{name}.yaml"
        return _read_mapping(path, "calibration")

    # ------------------------------------------------------------------ design and search
    def _design(
        self, node: Node, value: Section | str, parameters: tuple[Parameter, ...]
    ) -> tuple[Design, tuple[Parameter, ...]]:
        """The design, and the parameters (a grid's ranges resized by ``--budget``)."""
        if isinstance(value, str):  # grid
            for p in parameters:
                if p.values is None and p.count is None:
                    node.fail(
                        f"a grid needs values or a range with count; parameter {p.name!r} has "
                        + ("a distribution" if p.distribution else "a range without count")
                    )
            if self.budget is not None:
                parameters = _fit_grid(parameters, self.budget)
            size = math.prod(len(p.grid_values()) for p in parameters)
            if size > MAX_VARIANTS:
                node.fail(f"the grid has {size} variants (at most {MAX_VARIANTS})")
            return Design("grid", size), parameters
        kind = "random" if value["random"] is not None else "lhs"
        count = value[kind] if self.budget is None else self.budget
        return Design(cast(Literal["random", "lhs"], kind), count), parameters

    def _search(
        self, s: Section, parameters: tuple[Parameter, ...], checks: tuple[str, ...]
    ) -> Search:
        goal_key = next(k for k in SEARCH_GOALS if s.given(k))
        goal = SEARCH_GOALS[goal_key]
        target = self._target(s.at(goal_key), goal, checks)
        budget = s["budget"]
        if self.budget is not None:
            if self.budget < 5:
                raise ConfigError(f"--budget {self.budget}: a search needs at least 5 runs")
            budget = self.budget
        population = s["population"]
        if population is not None and population > budget:
            s.at("population").fail(
                f"the population {population} is larger than the budget {budget}"
            )
        for p in parameters:
            if p.search_bounds is None:
                s.node.fail(
                    f"a search needs bounds; parameter {p.name!r} has a normal distribution"
                )
        return Search(cast(Literal["min_margin", "max", "min"], goal), target, budget, population)

    def _target(self, node: Node, goal: str, checks: tuple[str, ...]) -> str:
        target = node.string()
        if goal == "min_margin":
            if target not in checks:
                node.fail(f"no check named {target!r} (checks: {', '.join(checks)})")
        elif metric_info(target) is None or target not in metric_columns():
            node.fail(f"unknown metric {target!r} (known: {', '.join(metric_columns())})")
        return target

    def _report(
        self, r: Section | None, parameters: tuple[Parameter, ...], checks: tuple[str, ...]
    ) -> ReportSpec:
        names = [p.name for p in parameters]
        default_map = tuple(names[:2])
        if r is None:
            return ReportSpec(map_params=default_map)
        metrics = None
        if r["metrics"] is not None:
            metrics = tuple(self._target(i, "max", checks) for i in r.at("metrics").sequence())
        map_params = default_map
        if r["map"] is not None:
            map_params = tuple(i.choice(names, "parameter") for i in r.at("map").sequence())
            if map_params[0] == map_params[1]:
                r.at("map").fail("the map needs two different parameters")
        worst = r["worst"]
        rank_section = r["rank"]
        if rank_section is None:
            return ReportSpec(map_params, worst, metrics=metrics)
        kind = next(k for k in ("margin", "max", "min") if rank_section.given(k))
        goal = "min_margin" if kind == "margin" else kind
        target = self._target(rank_section.at(kind), goal, checks)
        rank = cast(Literal["margin", "max", "min"], kind)
        return ReportSpec(map_params, worst, rank, target, metrics)

    # ------------------------------------------------------------------ variants
    def _try_variants(self, campaign: Campaign, params_node: Node) -> None:
        """Load a variant at each end of every parameter's domain (the other parameters left
        at the base's values, so an error names its parameter), then the first variant."""
        nodes = params_node.mapping()
        for p in campaign.parameters:
            spec = nodes[p.name].mapping()
            domain = next(spec[k] for k in ("values", "range", "distribution") if k in spec)
            seen: set[str] = set()
            for value in _ends(p):
                if repr(value) not in seen:
                    seen.add(repr(value))
                    self._try(
                        campaign,
                        {p.name: value},
                        nodes[p.name],
                        domain,
                        f"the value {value!r} makes an invalid scenario",
                        paths=(p.paths, spec["path"]),
                    )
        first = {p.name: _ends(p)[0] for p in campaign.parameters}
        self._try(
            campaign,
            first,
            params_node,
            params_node,
            "the parameters' first values together make an invalid scenario",
        )

    def _try(
        self,
        campaign: Campaign,
        values: dict[str, Scalar],
        path_node: Node,
        value_node: Node,
        what: str,
        *,
        paths: tuple[tuple[ParamPath, ...], Node] | None = None,
    ) -> None:
        try:
            task = build_task(campaign, 0, values)
        except PathError as exc:
            path_node.fail(str(exc))
        problem = _variant_problem(task)
        if problem is None:
            return
        if paths is not None:
            named = _path_at_fault(problem, paths[0])
            if named is not None:
                # a key the parameter's own path names is refused: the path is wrong, not the value
                paths[1].fail(f"{named.text}: {_said_of_path(problem, named)}")
        if values and _variant_problem(build_task(campaign, 0, {})) == problem:
            # the base itself (as 'set:' leaves it) fails the same way: not the parameter's fault
            top = self.root.mapping()
            problem = _as_base(problem, campaign.base)
            if "set" in top:
                top["set"].fail(f"the base with these set: values is invalid: {problem}")
            top["base"].fail(f"the base is invalid: {problem}")
        value_node.fail(f"{what}: {problem}")


def _distribution(d: Section) -> Distribution:
    """A parameter's checked ``distribution:``."""
    if d["normal"] is not None:
        return Distribution("normal", d["normal"]["mean"], d["normal"]["sd"])
    kind = "uniform" if d["uniform"] is not None else "loguniform"
    lo, hi = d[kind]
    return Distribution(cast(Literal["uniform", "loguniform"], kind), lo, hi)


def _variant_problem(task: VariantTask) -> str | None:
    """Why the variant ``task`` does not load (one line, its files named ``variant ...``), or
    None when its scenario, vehicle file and calibration load."""
    with tempfile.TemporaryDirectory(prefix="hil-campaign-check-") as tmp:
        folder = Path(tmp)
        scenario_file = write_documents(task, folder)
        try:
            _load_variant(scenario_file)
        except (HilError, PlantConfigError) as exc:
            return " ".join(str(exc).replace(str(folder) + "/", "variant ").split())
    return None


def _dotted(path: ParamPath) -> str | None:
    """``path``'s steps as a loader's error names a key (``vehicle.mass_kg``); None when a step
    is an index or a selector, which the loaders name otherwise."""
    if not all(isinstance(step, str) for step in path.steps):
        return None
    return ".".join(str(step) for step in path.steps)


def _path_at_fault(problem: str, paths: tuple[ParamPath, ...]) -> ParamPath | None:
    """The parameter path whose own key ``problem`` refuses (``...: vehicle.mass_kgg: unknown
    key``), or None when the problem is with the value written there."""
    for path in paths:
        dotted = _dotted(path)
        if dotted is not None and re.search(rf": {re.escape(dotted)}: unknown key\b", problem):
            return path
    return None


def _said_of_path(problem: str, path: ParamPath) -> str:
    """``problem`` without the temporary file it was found in: what the key's file is, then
    the loader's own words (the keys it accepts)."""
    dotted = _dotted(path)
    tail = problem.split(f": {dotted}: ", 1)[-1].removeprefix("unknown key").strip()
    key = str(path.steps[-1])
    found = re.search(r"\(expected ([^)]*)\)", tail)
    hint = closest(key, found.group(1).split(", ")) if found else None
    said = f"the {path.document} file has no key {key!r}"
    if hint is not None:
        said += f" (did you mean {hint!r}?)"
    return f"{said} {tail}".strip()


def _as_base(problem: str, base: Path) -> str:
    """``problem`` of the base as a variant writes it, said of the base scenario file: the
    variant's scenario file is a temporary copy, and its line numbers are of the copy, not
    of the base (the entry's dotted key is kept)."""
    pattern = rf"variant {re.escape(SCENARIO_FILE)}(: line \d+)?: "
    return re.sub(pattern, lambda _: f"{base}: ", problem)


def _load_variant(scenario_file: Path) -> None:
    scenario = load_scenario(scenario_file)
    load_vehicle(scenario.vehicle)
    if scenario.tcu.kind == "reference":
        from hil.tcu.calibration import load_calibration

        load_calibration(scenario.tcu.calibration)


def _ends(p: Parameter) -> list[Scalar]:
    if p.values is not None:
        return list(p.values)
    if p.bounds is not None:
        return [p.bounds[0], p.bounds[1]]
    assert p.distribution is not None
    if p.distribution.kind == "normal":
        d = p.distribution.frozen()
        return [float(d.ppf(0.001)), float(d.ppf(0.999))]
    return [p.distribution.a, p.distribution.b]


def _fit_grid(parameters: tuple[Parameter, ...], budget: int) -> tuple[Parameter, ...]:
    """The ``--budget`` of a grid: every ranged parameter gets the largest equal count k that
    keeps the grid at most ``budget`` variants (lists keep their values; k >= 1)."""
    from dataclasses import replace

    fixed = math.prod(len(p.values) for p in parameters if p.values is not None)
    ranged = [p for p in parameters if p.values is None]
    if not ranged:
        return parameters
    n = len(ranged)
    # the n-th root, then corrected for float rounding: no loop of ``budget`` steps
    k = max(1, int((budget / fixed) ** (1 / n)))
    while fixed * (k + 1) ** n <= budget:
        k += 1
    while k > 1 and fixed * k**n > budget:
        k -= 1
    return tuple(p if p.values is not None else replace(p, count=k) for p in parameters)


def _absolute_paths(data: Any, folder: Path) -> dict[str, Any]:
    """The base scenario's data with every file it names made absolute (the variant file lives
    elsewhere): signal_map, a vehicle file, tcu.calibration and tcu.tcu_map files."""
    if not isinstance(data, dict):  # pragma: no cover - load_scenario checked it
        raise ScenarioError("the base scenario is not a mapping")

    def fix(value: Any) -> Any:
        if isinstance(value, str) and (value.endswith((".yaml", ".yml")) or "/" in value):
            p = Path(value)
            return str(p if p.is_absolute() else (folder / p).resolve())
        return value

    out = copy.deepcopy(data)
    for key in ("signal_map", "vehicle"):
        if key in out:
            out[key] = fix(out[key])
    tcu = out.get("tcu")
    if isinstance(tcu, dict):
        for key in ("calibration", "tcu_map"):
            if key in tcu:
                tcu[key] = fix(tcu[key])
    return out


def _read_mapping(path: Path, what: str) -> dict[str, Any]:
    """A vehicle or calibration file's data, read as ``hil run`` reads configuration: the
    bounded reader of :mod:`hil.config_yaml` (a regular file of bounded size, no aliases, no
    nesting deeper than 64, no key twice; one line naming the file and line otherwise).  A
    variant writes this data back out, so an alias bomb read here would be expanded there."""
    data = load_config_yaml(path, ConfigError, f"{what} file")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the {what} file is not a mapping")
    return data
