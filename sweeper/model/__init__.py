"""The model's inputs: vehicle parameter sets, throttle plans, and rollouts packed for the kernels.

Imports only ``kernels`` (never another layer of ``sweeper``).
"""
