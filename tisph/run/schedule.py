"""The stop times of a run: outputs every ``output_dt``, periodic snapshots every ``snapshot_dt``.

The step is capped at every stop time so the run lands on it exactly; each time is a product
(k output_dt), never a running sum, so a restarted run stops where the uninterrupted one did.
"""
from __future__ import annotations

import math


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
