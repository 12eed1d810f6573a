"""A validated campaign as frozen data: a base scenario, parameters, a design or a search.

:func:`hil.campaign.loader.load_campaign` builds these from YAML (format:
``docs/campaign-format.md``); the design, the executor and the report only read them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .paths import ParamPath

__all__ = [
    "Campaign",
    "Design",
    "Distribution",
    "Parameter",
    "ReportSpec",
    "Search",
]

Scalar = str | int | float | bool


@dataclass(frozen=True)
class Distribution:
    """A scipy.stats distribution by name with its arguments (``uniform``: [low, high])."""

    kind: Literal["uniform", "normal", "loguniform"]
    a: float
    """uniform/loguniform: the low end; normal: the mean."""
    b: float
    """uniform/loguniform: the high end; normal: the standard deviation."""

    def frozen(self) -> Any:
        """The frozen scipy.stats distribution (its ``ppf`` maps [0, 1) samples to values)."""
        from scipy import stats

        if self.kind == "uniform":
            return stats.uniform(loc=self.a, scale=self.b - self.a)
        if self.kind == "loguniform":
            return stats.loguniform(self.a, self.b)
        return stats.norm(loc=self.a, scale=self.b)

    @property
    def bounds(self) -> tuple[float, float] | None:
        return None if self.kind == "normal" else (self.a, self.b)


@dataclass(frozen=True)
class Parameter:
    """One varied value: a name, the paths it is written to, and its domain.

    Exactly one of ``values`` (a list), ``bounds`` (a range; ``count`` points for a grid) or
    ``distribution`` is the domain.
    """

    name: str
    paths: tuple[ParamPath, ...]
    values: tuple[Scalar, ...] | None = None
    bounds: tuple[float, float] | None = None
    count: int | None = None
    distribution: Distribution | None = None
    line: int = 0

    def grid_values(self) -> tuple[Scalar, ...]:
        """The values of a full grid (``values``, or ``count`` evenly spaced over the range)."""
        if self.values is not None:
            return self.values
        assert self.bounds is not None and self.count is not None
        lo, hi = self.bounds
        if self.count == 1:
            return (lo,)
        return tuple(_clean(lo + (hi - lo) * i / (self.count - 1)) for i in range(self.count))

    def from_unit(self, u: float) -> Scalar:
        """The value at quantile ``u`` in [0, 1) (random and Latin-hypercube designs)."""
        if self.values is not None:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        if self.distribution is not None:
            return float(self.distribution.frozen().ppf(u))
        assert self.bounds is not None
        lo, hi = self.bounds
        return lo + (hi - lo) * u

    @property
    def search_bounds(self) -> tuple[float, float] | None:
        """Continuous bounds for a search (a list is searched over its indices)."""
        if self.values is not None:
            return (0.0, float(len(self.values) - 1))
        if self.distribution is not None:
            return self.distribution.bounds
        return self.bounds


def _clean(x: float) -> float:
    """Round away float noise of the grid arithmetic (0.30000000000000004 -> 0.3)."""
    return float(f"{x:.12g}")


@dataclass(frozen=True)
class Design:
    """Which variants to run: ``grid`` (every combination), ``random`` or ``lhs`` (count)."""

    kind: Literal["grid", "random", "lhs"]
    count: int = 0


@dataclass(frozen=True)
class Search:
    """Hunt the worst case with scipy's differential evolution within ``budget`` runs.

    ``goal`` is ``min_margin`` (of the check ``target``), ``max`` or ``min`` (of the metric
    ``target``).
    """

    goal: Literal["min_margin", "max", "min"]
    target: str
    budget: int
    population: int | None = None
    method: str = "differential_evolution"


@dataclass(frozen=True)
class ReportSpec:
    """What the report shows: the pass/fail map's two parameters, how many worst variants,
    and how "worst" is ranked (a check's margin, lowest first; or a metric)."""

    map_params: tuple[str, ...] = ()
    worst: int = 3
    rank_kind: Literal["default", "margin", "max", "min"] = "default"
    rank_target: str = ""
    metrics: tuple[str, ...] | None = None
    """The metrics plotted against the parameters (None: every metric that varies)."""


@dataclass(frozen=True)
class Campaign:
    """Everything a campaign run needs, validated."""

    name: str
    path: Path
    text: str
    """The campaign file's text (copied into the output folder as campaign.yaml)."""
    base: Path
    base_data: dict[str, Any]
    """The base scenario's YAML data with the campaign's ``set:`` and ``checks:`` applied and
    relative file names made absolute."""
    vehicle_data: dict[str, Any] | None
    """The vehicle file's data, when a parameter addresses it."""
    calibration_data: dict[str, Any] | None
    parameters: tuple[Parameter, ...]
    check_names: tuple[str, ...]
    metric_names: tuple[str, ...]
    description: str = ""
    seed: int = 0
    design: Design | None = None
    search: Search | None = None
    report: ReportSpec = field(default_factory=ReportSpec)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)
