"""Ctrl-C and SIGTERM that stop a recording cleanly, never in the middle of a frame.

Python raises KeyboardInterrupt wherever the main thread happens to be, possibly half-way
through the messages of one frame or inside the MCAP library's chunk bookkeeping; the file
would then end with a frame missing some of its paired messages. Within
`handle_stop_signals()`, SIGINT raises KeyboardInterrupt and SIGTERM raises
SystemExit(143), as usual, except inside an `atomic_against_stop_signals()` block (the
writer wraps each frame and its close in one), where the exception is raised when the
block ends. `with EpisodeWriter(...)` then closes the file as an interrupted episode.

    with handle_stop_signals(), EpisodeWriter(config) as writer:
        ...

Python runs signal handlers in the main thread only, so deferral applies to writers in the
main thread; a writer in another thread must be stopped by its owner.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)

_atomic_depth = 0  # nesting of atomic blocks in the main thread
_deferred_signal: int | None = None  # a stop signal that arrived inside an atomic block


@contextmanager
def handle_stop_signals() -> Iterator[None]:
    """Install the deferring handlers for SIGINT and SIGTERM; restore the previous ones
    after. Call it from the main thread."""
    previous = {signum: signal.signal(signum, _on_stop_signal) for signum in STOP_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextmanager
def atomic_against_stop_signals() -> Iterator[None]:
    """Within the block, a stop signal caught by `handle_stop_signals` waits for its end."""
    global _atomic_depth, _deferred_signal
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _atomic_depth += 1
    try:
        yield
    finally:
        _atomic_depth -= 1
        if _atomic_depth == 0 and _deferred_signal is not None:
            signum, _deferred_signal = _deferred_signal, None
            _raise_for(signum)


def _on_stop_signal(signum: int, frame: FrameType | None) -> None:
    global _deferred_signal
    if _atomic_depth > 0:
        _deferred_signal = signum
        return
    _raise_for(signum)


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise SystemExit(128 + signum)
