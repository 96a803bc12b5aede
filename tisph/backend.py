"""The one place that calls ``ti.init``: architecture, precision, threads, offline cache.

Precision is a single setting: ``ti.init(default_fp=...)`` is set to match, because with
``default_fp=f32`` Taichi keeps float literals f32 even inside kernels that use f64 fields.

Taichi's control-flow-graph optimisation (``cfg_optimization``: store-to-load forwarding and
dead-store elimination over each kernel's CFG, before LLVM's own passes) is off.  It takes about
a third of a kernel's compile time and, measured on the KH scene's step (n = 32 and 128, 50
steps, three interleaved runs each), buys no run time, the states being bit for bit the same
(docs/performance.md).
"""
from __future__ import annotations

import atexit
import contextlib
import io
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import taichi as ti

log = logging.getLogger(__name__)

_PRECISIONS = {"f64": ti.f64, "f32": ti.f32}
_ARCHS = {"cpu": ti.cpu, "cuda": ti.cuda, "gpu": ti.gpu, "vulkan": ti.vulkan, "metal": ti.metal}


@dataclass(frozen=True)
class BackendConfig:
    arch: str = "cpu"
    precision: str = "f64"
    threads: int | None = None
    cache_dir: str | None = None


_active: BackendConfig | None = None


def default_cache_dir() -> str:
    """Offline kernel cache, shared between runs so a warm start skips compilation."""
    base = os.environ.get("TISPH_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", str(Path.home() / ".cache")), "tisph", "taichi")
    return base


def init(arch: str = "cpu", precision: str = "f64", threads: int | None = None,
         cache_dir: str | None = None) -> BackendConfig:
    """Initialise Taichi once for this process; a second call must ask for the same settings.

    Raises ValueError for an unknown arch or precision, and RuntimeError when Taichi is already
    initialised with different settings (Taichi cannot switch precision inside one process
    without discarding every field).
    """
    global _active
    if precision not in _PRECISIONS:
        raise ValueError(f"unknown precision {precision!r} (choose from {', '.join(_PRECISIONS)})")
    if arch not in _ARCHS:
        raise ValueError(f"unknown arch {arch!r} (choose from {', '.join(_ARCHS)})")
    if threads is not None and threads <= 0:
        raise ValueError(f"threads must be positive, got {threads}")
    config = BackendConfig(arch, precision, threads, cache_dir or default_cache_dir())
    if _active is not None:
        if (config.arch, config.precision) != (_active.arch, _active.precision) or (
                threads is not None and threads != _active.threads):
            raise RuntimeError(f"Taichi is already initialised with {_active}; cannot switch to {config}")
        return _active
    kwargs = dict(arch=_ARCHS[arch], default_fp=_PRECISIONS[precision], default_ip=ti.i32,
                  offline_cache=True, offline_cache_file_path=config.cache_dir,
                  cfg_optimization=False, log_level=ti.WARN)
    if threads is not None and arch == "cpu":
        kwargs["cpu_max_num_threads"] = threads
    with contextlib.redirect_stdout(io.StringIO()) as banner:  # Taichi prints "[Taichi] Starting on arch=..."
        ti.init(**kwargs)
    log.debug("%s", banner.getvalue().strip())
    # Taichi writes its offline cache when the program is torn down, which interpreter exit does
    # not guarantee while compiled engines are still referenced (tisph.numerics.engine keeps them)
    atexit.register(ti.reset)
    _active = config
    log.info("taichi initialised: %s", config)
    return config


def active() -> BackendConfig | None:
    """The settings Taichi runs with, or None before :func:`init`."""
    return _active


def real():
    """The Taichi float type of the active precision."""
    if _active is None:
        raise RuntimeError("tisph.backend.init() must be called before fields are allocated")
    return _PRECISIONS[_active.precision]


SERIAL_BELOW = 8192
"""Particle count under which the light per-particle loops (kicks, copies, cell bookkeeping) run
serially on the CPU: launching a parallel loop costs about 45 us there, more than a serial loop
over a few thousand particles (benchmarks/README.md)."""


def serial_loops(n: int) -> bool:
    """Whether the light loops over ``n`` items should be serial (CPU only, small n).  The choice
    does not depend on the thread count, nor do the pair loops' (always parallel), so a run
    compiles the same code on any number of threads, and the fixed order of every sum
    (tisph.numerics.colouring) makes the runs agree bit for bit (tests/test_restart.py)."""
    return _active is not None and _active.arch == "cpu" and n < SERIAL_BELOW
