"""Running simulations to their end time: the schedule, the stop conditions, snapshots, observers.

:class:`Runner` is the loop every driver uses (the command line, the live window, the Python
API, the stability suite); :mod:`.schedule` holds its stop times and :mod:`.signals` its
SIGINT / SIGTERM handling.
"""
from .runner import Observer, Run, Runner, SnapshotWriter, StopRun
from .schedule import last_output_index, output_schedule, passed
from .signals import Interrupted, StopSignals

__all__ = ["Interrupted", "Observer", "Run", "Runner", "SnapshotWriter", "StopRun", "StopSignals",
           "last_output_index", "output_schedule", "passed"]
