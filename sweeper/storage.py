"""Moved to ``sweeper.sweeps.storage``. This path is kept only because
``benchmarks/sweep_memory.py`` imports ``scan_folder`` from it; delete it once the
benchmark imports ``sweeper.sweeps.storage``.
"""

from .sweeps.storage import scan_folder  # noqa: F401
