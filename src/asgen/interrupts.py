"""Ctrl-C at any moment: end the process at once, and hold signals back while files are written.

``honour_interrupts`` makes SIGINT (Ctrl-C) and SIGTERM end the process at once with exit code
130 (143 for SIGTERM) and the line ``interrupted``. A handler that raised ``KeyboardInterrupt``
would not do: trimesh wraps its optional imports in ``except BaseException`` and swallows it,
so a Ctrl-C during the first second was lost and the run completed. Exiting at once is safe
because asgen writes its outputs only inside ``held``, which holds these signals back (see
``asgen.runtime.publish``).

This module imports nothing beyond ``os``, ``signal``, ``sys`` and ``threading``: ``python -m
asgen`` installs the handler before anything else is imported.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

INTERRUPTED = 130
"""Exit code of a run ended by Ctrl-C (128 + SIGINT)."""

HELD_SIGNALS = frozenset(
    getattr(signal, name)
    for name in ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT")
    if hasattr(signal, name)
)
"""Signals held back while files are published."""


def _on_signal(signum: int, frame: FrameType | None) -> None:
    """End the process now: nothing has been written (files are published inside ``held``)."""
    if sys.stderr is not None and sys.stderr.isatty():
        os.write(2, b"\r\x1b[2K\x1b[?25h")  # clear the progress bar's line, show the cursor
    os.write(2, b"interrupted\n" if signum == signal.SIGINT else b"terminated\n")
    os._exit(128 + signum)


def honour_interrupts() -> None:
    """Make SIGINT (Ctrl-C) and SIGTERM end the process at once (exit 130 and 143)."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _on_signal)


_deferred: list[int] = []


def _defer(signum: int, frame: FrameType | None) -> None:
    _deferred.append(signum)


@contextmanager
def held() -> Iterator[None]:
    """Hold back ``HELD_SIGNALS`` for the block; the first that arrived acts when it ends.

    Signals the process ignores (``SIG_IGN``: SIGHUP under ``nohup``) are left ignored, so
    they cannot cancel a publication that they would not have stopped outside it.

    Python runs signal handlers in the main thread, whichever thread the signal lands on, so
    the block swaps in handlers that only note the signal (a thread's signal mask would not
    do: numpy's and embree's threads would still take it). Outside the main thread, where
    handlers cannot be set, nothing is held.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {  # a signal the process ignores (SIGHUP under nohup) stays ignored
        signum: signal.signal(signum, _defer)
        for signum in HELD_SIGNALS
        if signal.getsignal(signum) is not signal.SIG_IGN
    }
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if _deferred:
            signum = _deferred[0]
            _deferred.clear()
            signal.raise_signal(signum)


def pending() -> bool:
    """Return whether a held-back signal is waiting (inside ``held``)."""
    return bool(_deferred)
