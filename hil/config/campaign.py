"""The campaign file (``docs/campaign-format.md``): its schema.

Every key of a campaign is declared here once; :mod:`hil.campaign.loader` reads a file against
:data:`CAMPAIGN` and builds the frozen :class:`~hil.campaign.model.Campaign` from the checked
sections (what only it knows: the base scenario, its checks, the metric catalog, a variant at
each end of every parameter's domain), and the documentation's key reference is generated from
the same tables.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hil.config.schema import (
    Choice,
    Either,
    Integer,
    Key,
    Kind,
    ListOf,
    MapOf,
    Number,
    Raw,
    Rule,
    Scalar,
    Section,
    Table,
    Text,
)
from hil.yaml_source import Node

__all__ = ["CAMPAIGN", "MAX_VARIANTS", "SEARCH_GOALS"]

MAX_VARIANTS = 1_000_000
SEARCH_GOALS = {"minimise_margin": "min_margin", "maximise": "max", "minimise": "min"}
"""A search's goal key -> the goal it names."""


@dataclass(frozen=True)
class _Word(Kind):
    """A name matching ``pattern`` (``problem`` says what it must be, with ``{!r}``)."""

    pattern: str
    problem: str

    def read(self, node: Node) -> str:
        value = node.string()
        if not re.fullmatch(self.pattern, value):
            node.fail(self.problem.format(value))
        return value

    def describe(self) -> str:
        return "a word (letters, digits, `_`, `-`, `.`)"


@dataclass(frozen=True)
class _Range(Kind):
    """``[LOW, HIGH]``: two numbers, the first below the second."""

    shape = "list"

    def read(self, node: Node) -> tuple[float, float]:
        items = node.sequence()
        if len(items) != 2:
            node.fail("expected [LOW, HIGH]")
        lo, hi = items[0].number(), items[1].number()
        if lo >= hi:
            node.fail(f"the low end {lo:g} must be below the high end {hi:g}")
        return lo, hi

    def describe(self) -> str:
        return "`[LOW, HIGH]`"


def _one_of(keys: tuple[str, ...], problem: str) -> Rule:
    def check(s: Section) -> tuple[str | None, str] | None:
        if sum(s.given(k) for k in keys) != 1:
            return None, problem
        return None

    return Rule(f"Exactly one of {', '.join(f'`{k}`' for k in keys)}.", check)


def _loguniform_above_zero(s: Section) -> tuple[str | None, str] | None:
    if s["loguniform"] is not None and s["loguniform"][0] <= 0:
        return "loguniform", "loguniform needs a low end above 0"
    return None


NORMAL = Table(
    "normal distribution",
    (
        Key("mean", Number(), "the mean", required=True),
        Key("sd", Number(positive=True), "the standard deviation", required=True),
    ),
)
DISTRIBUTION = Table(
    "distribution",
    (
        Key("uniform", _Range(), "uniform between LOW and HIGH"),
        Key("loguniform", _Range(), "log-uniform between LOW and HIGH (LOW above 0)"),
        Key("normal", NORMAL, "normal"),
    ),
    rules=(
        _one_of(
            ("uniform", "loguniform", "normal"),
            "a distribution is one of uniform: [LOW, HIGH], loguniform: [LOW, HIGH], "
            "normal: {mean: M, sd: S}",
        ),
        Rule("`loguniform` needs a low end above 0.", _loguniform_above_zero),
    ),
)


def _domain(s: Section) -> tuple[str | None, str] | None:
    domains = [k for k in ("values", "range", "distribution") if s.given(k)]
    if len(domains) != 1:
        return None, "a parameter needs exactly one of values, range, distribution" + (
            f" (got {', '.join(domains)})" if domains else ""
        )
    if s.given("count") and domains[0] != "range":
        return "count", "'count' goes with 'range'"
    return None


_PATH = Text("a parameter path (`timeline[2].pedal_pct`, `vehicle:mass_kg`)")
PARAMETER = Table(
    "parameter",
    (
        Key(
            "path",
            Either((_PATH, ListOf(_PATH))),
            "where the value goes (several: all of them)",
            required=True,
        ),
        Key("values", ListOf(Scalar()), "the values it takes"),
        Key("range", _Range(), "the interval it takes values from"),
        Key("count", Integer(1, 10_000), "values of a range in a grid (evenly spaced)"),
        Key("distribution", DISTRIBUTION, "the distribution it is drawn from"),
        Key("description", Text(), "what it is"),
    ),
    rules=(
        Rule("Exactly one of `values`, `range`, `distribution`; `count` with `range`.", _domain),
    ),
)
DESIGN = Either(
    (
        Choice(("grid",)),
        Table(
            "design",
            (
                Key("random", Integer(1, MAX_VARIANTS), "COUNT variants drawn at random"),
                Key("lhs", Integer(1, MAX_VARIANTS), "COUNT variants by Latin hypercube"),
            ),
            rules=(_one_of(("random", "lhs"), "expected one of random: COUNT, lhs: COUNT"),),
        ),
    )
)
SEARCH = Table(
    "search",
    (
        Key("minimise_margin", Text("a check name"), "find the variant closest to failing it"),
        Key("maximise", Text("a metric"), "find the variant of the largest metric"),
        Key("minimise", Text("a metric"), "find the variant of the smallest metric"),
        Key("budget", Integer(5, MAX_VARIANTS), "the runs the search may spend", required=True),
        Key("population", Integer(5, 1000), "the optimiser's population (at most the budget)"),
        Key(
            "method",
            Choice(("differential_evolution",)),
            "the optimiser",
            default="differential_evolution",
        ),
    ),
    rules=(
        _one_of(
            tuple(SEARCH_GOALS),
            "a search needs exactly one of minimise_margin: CHECK, maximise: METRIC, "
            "minimise: METRIC",
        ),
    ),
)
RANK = Table(
    "rank",
    (
        Key("margin", Text("a check name"), "by a check's margin"),
        Key("max", Text("a metric"), "by a metric, largest first"),
        Key("min", Text("a metric"), "by a metric, smallest first"),
    ),
    rules=(
        _one_of(("margin", "max", "min"), "rank by one of margin: CHECK, max: METRIC, min: METRIC"),
    ),
)


def _two_map_params(s: Section) -> tuple[str | None, str] | None:
    if s["map"] is not None and len(s["map"]) != 2:
        return "map", "the map needs two parameter names"
    return None


REPORT = Table(
    "report",
    (
        Key(
            "map",
            ListOf(Text("a parameter name")),
            "the two parameters the map plots (default: the first two)",
        ),
        Key("worst", Integer(0, 100), "how many worst variants the report lists", default=3),
        Key("rank", RANK, "how variants are ranked"),
        Key("metrics", ListOf(Text("a metric")), "the metrics the report shows"),
    ),
    rules=(Rule("`map` names two parameters.", _two_map_params),),
)


def _design_or_search(s: Section) -> tuple[str | None, str] | None:
    if s.given("design") == s.given("search"):
        return None, "a campaign needs exactly one of 'design' or 'search'"
    return None


CAMPAIGN = Table(
    "campaign",
    (
        Key(
            "campaign",
            _Word(
                r"[A-Za-z0-9_][A-Za-z0-9_.\-]*",
                "campaign name {!r} must be a word (letters, digits, '_', '-', '.')",
            ),
            "the campaign's name (the key that makes a file a campaign)",
            required=True,
            missing="missing 'campaign: NAME' (the top-level key that makes a campaign)",
        ),
        Key("description", Text(), "what it is for"),
        Key(
            "base",
            Text("a scenario file"),
            "the scenario every variant starts from (relative to the campaign)",
            required=True,
        ),
        Key(
            "seed",
            Integer(0, 2**32 - 1),
            "the seed of the random designs and the search",
            default=0,
        ),
        Key("set", MapOf(Raw(), name="PATH"), "values written into the base scenario first"),
        Key(
            "checks",
            ListOf(Text("a check name"), min_items=0),
            "the base's checks a variant keeps (default: all)",
        ),
        Key("parameters", MapOf(PARAMETER, name="NAME"), "what varies", required=True),
        Key("design", DESIGN, "`grid`, `{random: COUNT}` or `{lhs: COUNT}`"),
        Key("search", SEARCH, "a search for a limit instead of a design"),
        Key("report", REPORT, "what the report shows"),
    ),
    "A campaign: variants of one scenario (docs/campaign-format.md).",
    rules=(Rule("Exactly one of `design` and `search`.", _design_or_search, early=True),),
)
