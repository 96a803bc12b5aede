"""Stepping runs to their stop times: the output schedule, exact stops, and stop signals.

What every driver of a :class:`tisph.simulation.Simulation` needs (the command line, the live
window, the Python API): a schedule of stop times (outputs every ``output_dt``, periodic
snapshots every ``snapshot_dt``) at which the step is capped so the run lands on them exactly,
a stepping loop that stops there (or at a step limit, or a wall-clock limit) and refuses a time
step collapsed too far to ever finish, and SIGINT / SIGTERM handling that ends a run at a step
boundary.
"""
from __future__ import annotations

import math
import signal
import time
from typing import Callable, Optional

from .integrator import InstabilityError


class Interrupted(Exception):
    """A stop signal arrived while stepping (the message is the signal's name)."""


def passed(t: float, t_now: float) -> bool:
    """Whether a run at ``t_now`` has reached the stop time ``t`` (to 1e-12 relative)."""
    return not (t_now < t - 1e-12 * max(1.0, abs(t)))


def output_schedule(t_end: float, output_dt: float, snapshot_dt: float = 0.0, t_start: float = 0.0):
    """The stop times after ``t_start`` in order, as (t, output index or None, snapshot due).

    Output k is at min(t_end, k output_dt), periodic snapshots at j snapshot_dt < t_end (the
    final snapshot is written after the last step; ``snapshot_dt`` 0: none).  The step is capped
    at every stop time, so each time is a product, never a running sum: a restarted run stops
    at exactly the times the uninterrupted one did, which bitwise restarts need.
    """
    if t_end <= 0:
        return
    n_out = max(1, int(math.ceil(t_end / output_dt - 1e-9)))
    k = max(1, int(t_start / output_dt) - 1)
    while k <= n_out and passed(min(t_end, k * output_dt), t_start):
        k += 1
    j = max(1, int(t_start / snapshot_dt) - 1) if snapshot_dt > 0 else 1
    while snapshot_dt > 0 and passed(j * snapshot_dt, t_start):
        j += 1
    while True:
        t_out = min(t_end, k * output_dt) if k <= n_out else math.inf
        t_snap = j * snapshot_dt if snapshot_dt > 0 and not passed(t_end, j * snapshot_dt) else math.inf
        if t_out == math.inf and t_snap == math.inf:
            return
        if t_out < math.inf and t_snap < math.inf and passed(t_out, t_snap) and passed(t_snap, t_out):
            yield t_out, k, True
            k, j = k + 1, j + 1
        elif t_out < t_snap:
            yield t_out, k, False
            k += 1
        else:
            yield t_snap, None, True
            j += 1


def last_output_index(t_end: float, output_dt: float, t: float) -> int:
    """Index of the last output time a run at time ``t`` has passed (0: only the initial one)."""
    if t_end <= 0:
        return 0
    n_out = max(1, int(math.ceil(t_end / output_dt - 1e-9)))
    k = 0
    while k < n_out and passed(min(t_end, (k + 1) * output_dt), t):
        k += 1
    return k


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


def advance(sim, t_target: float, *, max_steps: int = 0, stop: Optional[StopSignals] = None,
            t_end: Optional[float] = None, max_projected_steps: int = 0, stalled: int = 0,
            on_step: Optional[Callable] = None, deadline: Optional[float] = None) -> tuple:
    """Step ``sim`` to ``t_target`` exactly (the last step shortened); returns (reached, stalled,
    seconds stepping).  ``reached`` is False when ``max_steps`` (the run's total) or the wall-clock
    ``deadline`` (a time.perf_counter() value) stopped it first, at a step boundary.

    A run whose time step has collapsed so far that reaching ``t_end`` would take more than
    ``max_projected_steps`` further steps, for 100 steps in a row, raises InstabilityError
    instead of appearing to hang (``stalled`` carries that count between calls).
    ``on_step(sim, dt)`` is called after every step.
    """
    eps = 1e-12 * max(1.0, abs(t_target))
    t_end = t_target if t_end is None else t_end
    seconds = 0.0
    while sim.time < t_target - eps:
        if stop is not None:
            stop.check()
        if max_steps and sim.stats.steps >= max_steps:
            return False, stalled, seconds
        t0 = time.perf_counter()
        if deadline is not None and t0 >= deadline:
            return False, stalled, seconds
        dt_cfl = sim.timestep()
        if max_projected_steps and (t_end - sim.time) > max_projected_steps * dt_cfl:
            stalled += 1
            if stalled >= 100:
                raise InstabilityError(
                    f"time step collapsed at step {sim.stats.steps}, t = {sim.time:.6g}: dt = {dt_cfl:.3e} "
                    f"would need {(t_end - sim.time) / dt_cfl:.1e} more steps")
        else:
            stalled = 0
        dt = min(dt_cfl, t_target - sim.time)
        sim.step(dt)
        seconds += time.perf_counter() - t0
        if on_step is not None:
            on_step(sim, dt)
    return True, stalled, seconds
