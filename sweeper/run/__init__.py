"""Running rollouts: the batch kernel calls, Numba threads, worker processes, progress.

Imports ``sweeper.model`` and ``kernels`` only.
"""
