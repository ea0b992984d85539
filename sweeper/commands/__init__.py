"""Sub-commands of the ``sweeper`` command line: each module has ``add_parser`` and ``main``."""
