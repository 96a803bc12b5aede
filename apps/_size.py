"""Size before work: a scene run's particle count, memory and time, known before it generates anything.

The particle count comes from the scene's own initial state at a small probe resolution
(``PROBE_N`` particles per unit length, or n itself when smaller), scaled by (n / n_probe)^d:
every scene places its particles on lattices, so the count grows as n^d to within the rounding
of a few lattice rows (2% for KH at the default n = 64, 1% for the blob at n = 48).
Memory: the count times ``BYTES_PER_PARTICLE`` of the dimension, the growth of the process's
resident memory per particle measured by ``benchmarks/bench_engine.py`` (Taichi fields of the
store and grid, host copies of the state, the runtime), rounded up.  Time: particles times steps
times ``US_PER_PARTICLE_STEP`` plus ``STEP_OVERHEAD_S`` per step, with the steps from the probe
state's CFL time step (signal speed 2 c + |v|) scaled by n_probe / n and by ``STEP_FACTOR``: the
time step falls as the flow develops (shocks, mixing), by 1.4x over KH and the square to 3x in
the blob at n = 48 (docs/results/report/report.csv).  A rough figure, printed as such.
"""
from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass

PROBE_N = 32
BYTES_PER_PARTICLE = {1: 700, 2: 1000, 3: 1300}
US_PER_PARTICLE_STEP = {1: 1.0, 2: 1.3, 3: 2.3}
STEP_OVERHEAD_S = 1e-3  # kernel launches and Python per step, what small runs spend (report --quick)
STEP_FACTOR = 1.5


@dataclass(frozen=True)
class RunSize:
    particles: int
    bytes: int
    steps: int
    seconds: float

    def describe(self) -> str:
        return (f"about {self.particles:,} particles, {format_bytes(self.bytes)} of memory, "
                f"about {self.steps:,} steps and {_duration(self.seconds)} (rough)")


def format_bytes(nbytes: float) -> str:
    """A memory size for a message: MiB, or GiB from a quarter GiB on."""
    if nbytes < 2 ** 20:
        return "under 1 MiB"
    return f"{nbytes / 2 ** 30:.2f} GiB" if nbytes >= 2 ** 28 else f"{nbytes / 2 ** 20:.0f} MiB"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable; None when unknown)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass  # no /proc: ask the C library below
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def estimate(scene, params, runs: int = 1) -> RunSize:
    """The size of ``runs`` simulations of ``scene`` at ``params`` (``--compare``: 2)."""
    n = params["run.n"]
    dim = scene.dim(params)
    probe_n = min(n, PROBE_N)
    quiet = logging.getLogger("tisph.ics")
    level = quiet.level
    quiet.setLevel(logging.ERROR)  # the probe's own rounding notes are not the run's
    try:
        state = scene.build(_with_n(params, probe_n))
    finally:
        quiet.setLevel(level)
    particles = int(round(state.n * (n / probe_n) ** dim))
    gamma = params[scene.gamma_key] if scene.gamma_key else 5.0 / 3.0
    c = (gamma * (gamma - 1.0) * state.u) ** 0.5
    speed = (state.v ** 2).sum(axis=1) ** 0.5
    dt_probe = params["sph.cfl"] * float((0.5 * state.h / (2.0 * c + speed)).min())
    dt = dt_probe * probe_n / n
    steps = max(1, int(math.ceil(STEP_FACTOR * params["run.t_end"] / dt))) if params["run.t_end"] > 0 else 1
    if params["run.max_steps"]:
        steps = min(steps, params["run.max_steps"])
    seconds = runs * steps * (particles * US_PER_PARTICLE_STEP[dim] * 1e-6 + STEP_OVERHEAD_S)
    return RunSize(particles=particles, bytes=runs * particles * BYTES_PER_PARTICLE[dim], steps=steps,
                   seconds=seconds)


def _with_n(params, n: int):
    """A copy of ``params`` with run.n = n."""
    from tisph.params import Parameters

    probe = Parameters(dict(params))
    probe.set("run.n", n)
    return probe
