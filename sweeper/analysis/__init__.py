"""Questions asked of many rollouts: the critical-throttle search, and figures.

Imports ``sweeper.run`` and ``sweeper.model`` only.
"""
