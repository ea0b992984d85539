"""Ctrl-C that always stops a sweep.

Python turns SIGINT into a KeyboardInterrupt raised wherever the main thread happens to
be. If that is inside a finalizer (an object's ``__del__``, a weakref or garbage-collector
callback), Python prints "Exception ignored" and carries on. On 2026-12-16 a sweep given
Ctrl-C ran to its end and exited 0 in 4 of 7 full test runs (never when its test ran
alone; the process did catch SIGINT); where its KeyboardInterrupt went was not found,
and a swallowed one is the way we know for that to happen. ``remembered()`` installs a
handler that also records the request, and ``raise_if_requested()``, called between
chunks, raises it again.
"""

import signal
import threading
from contextlib import contextmanager

_requested = threading.Event()


def _on_sigint(signum, frame):
    _requested.set()
    raise KeyboardInterrupt


@contextmanager
def remembered():
    """SIGINT raises KeyboardInterrupt and is remembered until the block ends (main thread
    only; elsewhere, and when SIGINT is ignored, nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.getsignal(signal.SIGINT)
    if before is signal.SIG_IGN:
        yield
        return
    _requested.clear()
    signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)
        _requested.clear()


def raise_if_requested():
    """Raise KeyboardInterrupt if Ctrl-C came inside ``remembered()`` (even if the first
    KeyboardInterrupt was swallowed)."""
    if _requested.is_set():
        raise KeyboardInterrupt
