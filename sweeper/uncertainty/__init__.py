"""Uncertainty and global sensitivity of the critical speeds (issue 12).

Uncertain parameters as data (``spec``: distributions, rank correlation), a seeded
design (``sampling``: Monte Carlo, Saltelli/Sobol', Morris), the critical-throttle
search per sample in resumable chunks (``running``, ``storage``: the sweeps' parts
machinery), then Monte Carlo probabilities and SALib's Sobol' and Morris analyses
(``analysis``) and figures (``plots``). The format and the definitions are in
``docs/uncertainty.md``.
"""

from .analysis import analyse
from .distributions import Distribution
from .running import UncertaintyReport, run_uncertainty, uncertainty_samples
from .sampling import draw_design
from .spec import UncertaintySpec, read_uncertainty_spec, uncertainty_spec
from .storage import load_samples

__all__ = ["Distribution", "UncertaintyReport", "UncertaintySpec", "analyse", "draw_design", "load_samples",
           "read_uncertainty_spec", "run_uncertainty", "uncertainty_samples", "uncertainty_spec"]
