"""SIGINT and SIGTERM as one clean stop: ``KeyboardInterrupt`` in the main thread.

Ctrl-C (SIGINT) and ``kill``, systemd, containers or ROS launch (SIGTERM) all mean "stop and
keep what you have". Python turns only SIGINT into ``KeyboardInterrupt``; SIGTERM would end the
process on the spot, leaving no statistics and a recording with half a record in it. So every
command that writes runs inside ``stop_on_signals()``, which makes both signals raise
``KeyboardInterrupt`` and restores the previous handlers on leaving; every place that stops
cleanly on Ctrl-C then stops the same way on SIGTERM.

``held()`` marks a stretch that must not be cut in two (a committed step being handed to the
observers, files being closed): a signal that arrives inside it is remembered and raised as
``KeyboardInterrupt`` on leaving the outermost ``held()``. Holding is a flag that the handler
reads, not a signal mask: Python runs handlers in the main thread whichever thread the kernel
delivered the signal to, so the flag works also when other threads (DDS, a writer) exist, which
a per-thread mask does not (a mask also sends the signal to another thread, whose delivery does
not wake a main thread that is waiting). Both work in the main thread only (only it may set
handlers); elsewhere they do nothing.

A call into a C extension that calls back into Python must be ``held()`` too: rclpy's take
builds each message with Python code, and a ``KeyboardInterrupt`` raised there comes out as a
``RuntimeError`` that names no signal. (Its publish passes the ``KeyboardInterrupt`` on.)
numba's compiled calls may call back into Python as well (its dispatcher unpickles constants
with Python code): a ``KeyboardInterrupt`` raised there comes out as a ``SystemError`` whose
cause is the ``KeyboardInterrupt``. They are far too many to hold, so the loops that call them
tell a stop by the cause (``from_signal``), as do the commands' outermost handlers.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_held = 0  # depth of nested held() stretches
_pending: int | None = None  # the signal that arrived while held, if any


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def handler(signum, frame) -> None:
    """The handler of both signals: ``KeyboardInterrupt`` now, or on leaving ``held()``."""
    global _pending
    if _held:
        _pending = signum
        return
    raise KeyboardInterrupt


@contextmanager
def stop_on_signals():
    """Inside: SIGINT and SIGTERM raise ``KeyboardInterrupt`` (unless ``held()``)."""
    if not _in_main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, handler) for sig in SIGNALS}
    try:
        yield
    finally:
        for sig, before in previous.items():
            signal.signal(sig, before)


@contextmanager
def held():
    """Inside: a SIGINT or SIGTERM waits; it is raised as ``KeyboardInterrupt`` on leaving
    (unless another exception is already on its way out)."""
    global _held, _pending
    if not _in_main_thread():
        yield
        return
    _held += 1
    try:
        yield
    except BaseException:
        _held -= 1
        if not _held:
            _pending = None
        raise
    _held -= 1
    if not _held and _pending is not None:
        _pending = None
        raise KeyboardInterrupt


def arrived() -> bool:
    """Inside ``held()``: whether a SIGINT or SIGTERM has come (since the stretch began or the
    last call), forgetting it, so that leaving the stretch does not raise it. For a stretch that
    waits and must see each signal itself (a sweep: the first stops its workers, a second
    forces them down) instead of being cut by ``KeyboardInterrupt`` wherever it is."""
    global _pending
    signum, _pending = _pending, None
    return signum is not None


def from_signal(error: BaseException) -> bool:
    """Whether ``error`` is the ``KeyboardInterrupt`` of a signal, or was caused by one (a C
    extension's callback into Python that the handler interrupted)."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return False
