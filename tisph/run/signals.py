"""SIGINT / SIGTERM handling that ends a run at a step boundary."""
from __future__ import annotations

import signal
from typing import Optional


class Interrupted(Exception):
    """A stop signal arrived while stepping (the message is the signal's name)."""


class StopSignals:
    """SIGINT / SIGTERM for one run: the first asks it to stop at the next step boundary (so a
    final snapshot holds a consistent state), a second one while stepping stops it at once
    (``hard``).  After :meth:`finishing` (final snapshot, summary, video) signals are only
    recorded.  Use as a context manager: the previous handlers come back on exit."""

    def __init__(self):
        self.signal: Optional[str] = None
        self.hard = False
        self.stepping = False
        self._previous = {}

    def __enter__(self):
        self.signal, self.hard, self.stepping = None, False, True
        self._previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc):
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous = {}
        self.stepping = False

    def _on_signal(self, signum, frame):
        name = signal.Signals(signum).name
        first = self.signal is None
        self.signal = self.signal or name
        if self.stepping and not first:
            self.hard = True
            raise Interrupted(name)

    def finishing(self) -> None:
        """From now on a signal is recorded and the run finishes."""
        self.stepping = False

    def check(self) -> None:
        """Raise Interrupted when a stop signal has arrived."""
        if self.signal:
            raise Interrupted(self.signal)
