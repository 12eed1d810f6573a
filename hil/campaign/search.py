"""Worst-case search: scipy's differential evolution over the parameters, within a budget.

The method is :func:`scipy.optimize.differential_evolution` (Storn & Price), used as
documented: ``vectorized=True`` so each generation is one batch of variants (run in parallel
on the cluster), ``updating="deferred"``, ``polish=False`` (no extra gradient runs), the
initial population a seeded Latin hypercube of ``population`` points, list parameters searched
over their indices with ``integrality``.  Runs = population x (generations + 1) <= budget.

The objective, minimised: a check's margin (``minimise_margin``; a check that has no value
counts -1e6, the worst case), or a metric (``minimise``; ``maximise`` minimises its negative;
a missing metric counts +1e6).  A variant that could not run counts +1e6 (no information).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .design import unit_samples
from .model import Campaign, Parameter, Scalar, Search
from .worker import VariantOutcome

__all__ = ["PENALTY", "objective", "plan", "run_search"]

PENALTY = 1e6


def objective(search: Search, outcome: VariantOutcome) -> float:
    """The value the search minimises for one variant (see the module docstring)."""
    if outcome.status == "error":
        return PENALTY
    if search.goal == "min_margin":
        check = outcome.check(search.target)
        if check is None or check.margin is None:
            return -PENALTY
        return check.margin
    value = outcome.metric(search.target)
    if value is None:
        return PENALTY
    return -value if search.goal == "max" else value


def plan(search: Search, dims: int) -> tuple[int, int]:
    """(population, generations): the population is ``search.population`` or
    max(5, min(10·dims, budget // 4)); generations fill the budget."""
    population = search.population or max(5, min(10 * dims, search.budget // 4))
    population = min(population, search.budget)
    return population, search.budget // population - 1


def _values(params: Sequence[Parameter], x: np.ndarray) -> dict[str, Scalar]:
    out: dict[str, Scalar] = {}
    for p, xi in zip(params, x, strict=True):
        if p.values is not None:
            out[p.name] = p.values[round(float(xi))]
        else:
            out[p.name] = float(xi)
    return out


def run_search(
    campaign: Campaign,
    evaluate: Callable[[list[dict[str, Scalar]]], list[VariantOutcome]],
) -> tuple[list[float], int]:
    """Run the search; ``evaluate`` runs a batch of variants (in order) and returns outcomes.

    Returns every evaluation's objective (variant order) and the number of generations.
    """
    from scipy.optimize import differential_evolution

    search = campaign.search
    assert search is not None
    params = campaign.parameters
    bounds = []
    for p in params:
        b = p.search_bounds
        assert b is not None
        bounds.append(b)
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    integrality = np.array([p.values is not None for p in params])
    population, generations = plan(search, len(params))
    init = lo + (hi - lo) * unit_samples("lhs", len(params), population, campaign.seed)
    init[:, integrality] = np.round(init[:, integrality])
    history: list[float] = []

    def batch(x: np.ndarray) -> np.ndarray:
        columns = np.atleast_2d(x.T)  # scipy passes (dims, S)
        outcomes = evaluate([_values(params, row) for row in columns])
        values = [objective(search, o) for o in outcomes]
        history.extend(values)
        return np.array(values, dtype=float)

    differential_evolution(
        batch,
        bounds,
        maxiter=max(generations, 0),
        init=init,
        rng=np.random.default_rng(campaign.seed),
        polish=False,
        updating="deferred",
        vectorized=True,
        integrality=integrality if integrality.any() else None,
    )
    return history, generations
