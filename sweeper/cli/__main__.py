"""``python -m sweeper.cli``: the ``sweeper`` command."""

import sys

from . import main

sys.exit(main())
