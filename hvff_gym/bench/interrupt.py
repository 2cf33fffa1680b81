"""Ctrl-C and SIGTERM during ``hvff-bench``: one exception, a moment they must wait, an exit status.

SIGINT raises :class:`KeyboardInterrupt` (Python's own handler); inside
:func:`sigterm_raises`, SIGTERM raises :class:`Terminated`, a subclass, so that whatever lets
Ctrl-C through (``except Exception`` does) lets SIGTERM through too and one ``except
KeyboardInterrupt`` handles both. Which signal it was is recorded apart
(:class:`Received`), since a library may turn the exception into a plain
``KeyboardInterrupt`` (Ray's ``ray.wait`` does). :func:`deferred` holds both back while a
few renames must happen together (:meth:`hvff_gym.bench.outputs.StagedRun.install`). Signal
handlers can only be set in the main thread: elsewhere these context managers change
nothing.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an exception (see the module docstring).

    Attributes:
        signum: The signal that raised it.
    """

    def __init__(self, signum: int = signal.SIGTERM) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@dataclass
class Received:
    """The signal that interrupted a :func:`sigterm_raises` block.

    Attributes:
        signum: SIGTERM once it came; SIGINT otherwise (a ``KeyboardInterrupt`` is Ctrl-C).
    """

    signum: int = signal.SIGINT

    @property
    def exit_status(self) -> int:
        """128 plus the signal's number, as a shell reports a process ended by it: 130 for
        Ctrl-C (SIGINT), 143 for SIGTERM."""
        return 128 + int(self.signum)

    @property
    def verb(self) -> str:
        """``interrupted`` (Ctrl-C) or ``terminated (SIGTERM)``, for a message."""
        return "terminated (SIGTERM)" if self.signum == signal.SIGTERM else "interrupted"


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def sigterm_raises() -> Iterator[Received]:
    """SIGTERM raises :class:`Terminated` inside the block and is recorded in the
    :class:`Received` it yields, unless SIGTERM is ignored (a parent that ignores it, e.g.
    for a background job, meant it to be)."""
    received = Received()
    if not _in_main_thread() or signal.getsignal(signal.SIGTERM) is signal.SIG_IGN:
        yield received
        return

    def terminate(signum: int, frame: FrameType | None) -> None:
        received.signum = signum
        raise Terminated(signum)

    old = signal.signal(signal.SIGTERM, terminate)
    try:
        yield received
    finally:
        signal.signal(signal.SIGTERM, old)


@contextmanager
def deferred() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done, then act as they would have.

    A Python handler, not a blocked signal mask: another thread (tqdm's monitor, Ray's)
    could take a blocked signal and the main thread would still be interrupted.
    """
    if not _in_main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        caught.append(signum)

    # None: a handler not set from Python, which could not be put back.
    held = [s for s in (signal.SIGINT, signal.SIGTERM) if signal.getsignal(s) is not None]
    old = {s: signal.signal(s, hold) for s in held}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
    if caught:
        handler = old[signal.Signals(caught[0])]
        if callable(handler):
            handler(caught[0], None)
        elif handler is signal.SIG_DFL:
            signal.raise_signal(caught[0])
