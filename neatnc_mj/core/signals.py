"""Signals, in one place: ``kill`` (SIGTERM) stops a command as Ctrl-C does, and forked workers
leave both to the process that made them.

A SIGTERM turned into ``KeyboardInterrupt`` lets every ``finally`` run: atomic writes remove
their temporary files, a sweep logs its time, a pool is terminated. Workers must not inherit that
handler (see ``default_sigterm_while_forking``).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

_terminated = False
"""Whether SIGTERM arrived under ``sigterm_interrupts``."""


def interrupt(signum: int, frame: object) -> None:
    """The SIGTERM handler: note that it came, and stop as Ctrl-C does."""
    global _terminated
    _terminated = True
    raise KeyboardInterrupt


def terminated() -> bool:
    """Whether SIGTERM arrived: whatever it interrupted (an import, a C extension, an ``OSError``
    in a write), the command ends as interrupted."""
    return _terminated


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """Within: SIGTERM raises ``KeyboardInterrupt`` (main thread only; elsewhere nothing
    changes); the handler before is restored after."""
    global _terminated
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _terminated = False
    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def default_sigterm_while_forking() -> Iterator[None]:
    """SIGTERM at the system's default while a pool forks its workers (main thread only), so
    that none starts with a Python handler: a SIGTERM that reached a worker between its fork and
    its initializer was run by the inherited handler (``interrupt``, which raises
    KeyboardInterrupt wherever the worker was) or dropped by CPython once the initializer had
    reset it (bpo-43406), and ``Pool.terminate`` then waited for ever on a worker that lived on
    (reproduced: 1 pool in 63 made and terminated at once under load)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


def worker_signals() -> None:
    """A forked worker leaves SIGTERM to the system and Ctrl-C to the main process. Forked
    under ``sigterm_interrupts`` it inherits the handler that turns SIGTERM into
    KeyboardInterrupt; once (CI, ``neatnc evolve --workers 2`` in a test) ``Pool.terminate``
    then waited for ever on a worker still waiting for its next task, so a terminated worker now
    simply ends."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
