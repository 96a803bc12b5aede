"""One Taichi initialisation for the whole test session (f64 on the CPU)."""
import os

import pytest

# one offline kernel cache per pytest-xdist worker: Taichi locks its cache directory while it
# writes, and workers finishing together would skip writing theirs
_cache = os.environ.get("TISPH_CACHE_DIR") or os.path.join(os.path.dirname(__file__), "..", ".taichi_cache")
_worker = os.environ.get("PYTEST_XDIST_WORKER")
os.environ["TISPH_CACHE_DIR"] = os.path.join(_cache, _worker) if _worker else _cache

from tisph import backend  # noqa: E402

backend.init(arch="cpu", precision="f64")


@pytest.fixture(scope="session")
def ti_backend():
    return backend.active()
