"""Sweeps at scale: specs, canonical rollout tables, chunks, the results schema, Parquet folders.

Imports ``sweeper.run`` and ``sweeper.model`` only.
"""
