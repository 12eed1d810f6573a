"""The variants of a design: every grid combination, or random / Latin-hypercube samples.

Samples are drawn in the unit cube (numpy's PCG64 for ``random``, scipy.stats.qmc's
LatinHypercube for ``lhs``, both seeded with the campaign seed) and mapped to values by each
parameter: a range linearly, a distribution by its inverse CDF, a list by equal shares.  So the
same campaign file always gives the same variants, in the same order.
"""

from __future__ import annotations

import itertools

import numpy as np

from .model import Campaign, Scalar

__all__ = ["design_points"]


def design_points(campaign: Campaign) -> list[dict[str, Scalar]]:
    """The parameter values of every variant of the campaign's design, in variant order."""
    design = campaign.design
    assert design is not None
    params = campaign.parameters
    if design.kind == "grid":
        axes = [p.grid_values() for p in params]
        return [
            {p.name: v for p, v in zip(params, combo, strict=True)}
            for combo in itertools.product(*axes)
        ]
    unit = unit_samples(design.kind, len(params), design.count, campaign.seed)
    return [
        {p.name: p.from_unit(float(u)) for p, u in zip(params, row, strict=True)} for row in unit
    ]


def unit_samples(kind: str, dims: int, count: int, seed: int) -> np.ndarray:
    """``count`` points in [0, 1)^dims: seeded uniform random, or a Latin hypercube."""
    if kind == "lhs":
        from scipy.stats import qmc

        return qmc.LatinHypercube(d=dims, rng=np.random.default_rng(seed)).random(count)
    return np.random.default_rng(seed).random((count, dims))
