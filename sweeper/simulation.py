"""Moved to ``sweeper.run.simulation``. This path is kept only because
``benchmarks/rollouts_per_second.py`` imports ``run_packed`` from it; delete it once
the benchmark imports ``sweeper.run.simulation``.
"""

from .run.simulation import run_packed  # noqa: F401
