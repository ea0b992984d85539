"""sweeper.run.interrupts: a Ctrl-C that Python swallows still stops a sweep at its next chunk."""

import os
import signal

import pytest

from sweeper.run.interrupts import raise_if_requested, remembered


class _InterruptedWhileCollected:
    """Sends this process SIGINT from its finalizer, where Python swallows the
    KeyboardInterrupt ("Exception ignored")."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):  # bytecode for the pending signal's handler to run in
            pass


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_ctrl_c_swallowed_in_a_finalizer_is_raised_at_the_next_check():
    with remembered():
        _InterruptedWhileCollected()  # collected at once: its KeyboardInterrupt is swallowed
        with pytest.raises(KeyboardInterrupt):
            raise_if_requested()


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_outside_the_block_nothing_is_remembered_and_the_handler_is_back():
    before = signal.getsignal(signal.SIGINT)
    with remembered():
        pass
    assert signal.getsignal(signal.SIGINT) is before
    with pytest.raises(KeyboardInterrupt):  # Python's own handler, in plain code
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            pass
    raise_if_requested()  # nothing to raise


def test_a_ctrl_c_in_the_block_raises_where_python_is():
    with remembered(), pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            pass
    raise_if_requested()  # the block's end forgets it
