"""Studies users run, each a module runnable with ``python -m``; every one writes into an output folder.

- ``studies.rollover_envelope``: the critical speeds of lift-off, tip-up and overturn of
  the thesis vehicle over CG height x tire stiffness x maneuver, for the `thesis` and
  `physical` model variants side by side (Parquet tables, figures).
- ``studies.thesis_validation``: every result the thesis states, rerun on the model,
  side by side (Markdown and CSV).
- ``studies.steady_circle_ssf``: lateral acceleration at lift-off on a circle against
  the static stability factor.

Run any of them with ``--help`` for their options.
"""
