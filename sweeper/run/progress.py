"""Progress of a sweep on the terminal: a bar (rollouts done, rollouts/s, ETA) and notes.

Shown on stderr only when stderr is a terminal and the user did not ask for quiet;
otherwise nothing is printed (errors are raised, not printed, here).
"""

import sys

from tqdm import tqdm


def progress_enabled(progress=None):
    """``progress`` if given, else whether stderr is a terminal."""
    if progress is not None:
        return bool(progress)
    return sys.stderr.isatty()


class SweepProgress:
    """A rollout counter for one sweep; ``note`` prints a line above the bar."""

    def __init__(self, total, done, enabled):
        self.enabled = enabled
        self._bar = tqdm(total=total, initial=done, unit=" rollouts", unit_scale=total >= 100_000,
                         file=sys.stderr, disable=not enabled, delay=0.5, dynamic_ncols=True,
                         smoothing=0.1, desc="sweep")

    def advance(self, n):
        self._bar.update(n)

    def note(self, text):
        if self.enabled:
            self._bar.write(text, file=sys.stderr)

    def close(self):
        self._bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
