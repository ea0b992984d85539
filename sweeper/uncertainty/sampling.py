"""The samples of a study: a design in the unit hypercube, mapped through each marginal.

- ``monte_carlo``: independent standard-normal scores from ``numpy.random.default_rng(seed)``
  (PCG64), correlated by a Gaussian copula when the spec gives rank correlations
  (normal-score correlation 2 sin(pi rho_s / 6), which gives Spearman's rho_s
  between the parameters whatever their marginals), mapped to (0, 1) by the normal
  CDF. The first k samples of a longer run are the k samples of a shorter one.
- ``sobol``: SALib's Saltelli/Sobol' design (``SALib.sample.sobol.sample``,
  scrambled, seeded): N (D + 2) rows, N (2 D + 2) with second-order indices.
- ``morris``: SALib's Morris trajectories (``SALib.sample.morris.sample``) on a
  ``levels``-level grid k / (levels - 1); grid level k is the marginal's quantile
  (k + 1/2) / levels, so that distributions without bounds get finite values.

Every design is drawn in the parent process from the spec alone, before any sample is
computed, so samples (and therefore results) do not depend on jobs, chunks or backend.
"""

from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from .spec import gaussian_copula_matrix

QUANTILE_EPSILON = 1e-12
"""Unit-cube coordinates are kept in [eps, 1 - eps]: a normal's quantile at 0 or 1 is infinite."""


@dataclass(frozen=True)
class Design:
    """``unit``: the design as the method draws it (n x D); ``values``: the parameter values
    (n x D, each column in its parameter's unit)."""

    unit: np.ndarray
    values: np.ndarray

    @property
    def n_samples(self):
        return self.values.shape[0]


def salib_problem(names):
    """SALib's problem dict over the unit hypercube (the marginals are applied afterwards)."""
    return {"num_vars": len(names), "names": list(names), "bounds": [[0.0, 1.0]] * len(names)}


def draw_design(spec):
    """The study's Design (see the module docstring)."""
    names = spec.parameter_names
    if spec.method == "monte_carlo":
        unit = _copula_uniforms(spec)
        quantiles = unit
    elif spec.method == "sobol":
        from SALib.sample import sobol

        unit = sobol.sample(salib_problem(names), spec.samples, calc_second_order=spec.second_order,
                            scramble=True, seed=spec.seed)
        quantiles = unit
    else:
        from SALib.sample import morris

        unit = morris.sample(salib_problem(names), spec.samples, num_levels=spec.levels, seed=spec.seed)
        quantiles = (unit * (spec.levels - 1) + 0.5) / spec.levels
    quantiles = np.clip(quantiles, QUANTILE_EPSILON, 1.0 - QUANTILE_EPSILON)
    values = np.column_stack([d.ppf(quantiles[:, j]) for j, d in enumerate(spec.distributions)])
    return Design(np.ascontiguousarray(unit, dtype=float), np.ascontiguousarray(values, dtype=float))


def _copula_uniforms(spec):
    names = spec.parameter_names
    rng = np.random.default_rng(spec.seed)
    scores = rng.standard_normal((spec.samples, len(names)))
    if spec.correlation is not None:
        chosen, rank_matrix = spec.correlation
        normal = np.eye(len(names))
        index = [names.index(name) for name in chosen]
        normal[np.ix_(index, index)] = gaussian_copula_matrix(rank_matrix)
        scores = scores @ np.linalg.cholesky(normal).T
    return ndtr(scores)
