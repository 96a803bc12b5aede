"""One Taichi initialisation for the whole test session (f64 on the CPU)."""
import os

import pytest

# one offline kernel cache per pytest-xdist worker: Taichi locks its cache directory while it
# writes, and workers finishing together would skip writing theirs
_cache = os.environ.get("TISPH_CACHE_DIR") or os.path.join(os.path.dirname(__file__), "..", ".taichi_cache")
_worker = os.environ.get("PYTEST_XDIST_WORKER")
os.environ["TISPH_CACHE_DIR"] = os.path.join(_cache, _worker) if _worker else _cache

# pytest captures sys.stdout, which Taichi takes for a graphical shell: it would wrap every
# kernel's output and log a line saying so at the end of the run (no kernel prints)
os.environ.setdefault("TI_ENABLE_PYBUF", "0")
# Taichi trims its offline cache by a quarter, least recently used first, whenever it holds 100 MB;
# a worker's cache, holding what the files it ran compiled (about 60 MB a run, other files another
# time), would lose kernels every run
os.environ.setdefault("TI_OFFLINE_CACHE_MAX_SIZE_OF_FILES", str(1 << 30))

from tisph import backend  # noqa: E402


def _memoise_taichi_front_end():
    """Taichi's front end reads, for every kernel and every function it inlines, the function's
    source (``inspect``, tokenising its block) and formats, for every node, its file, line and source
    with a caret underline (``ASTTransformerContext.get_pos_info``, through ``textwrap``) for its error
    messages; the suite compiles the same source once per engine, and these are most of the front
    end's time.  The same source and the same text, kept by what they are read from: the function's
    file, first line and name (the sources do not change during a run), and for a node the function,
    its indent and line offset, the node's extent and the source lines under it."""
    from taichi.lang import kernel_impl
    from taichi.lang.ast.ast_transformer_utils import ASTTransformerContext

    def by_location(read):
        memo = {}

        def cached(func):
            code = getattr(func, "__code__", None)
            if code is None:
                return read(func)
            key = (code.co_filename, code.co_firstlineno, code.co_name)
            if key not in memo:
                memo[key] = read(func)
            return memo[key]

        return cached

    kernel_impl.getsourcefile = by_location(kernel_impl.getsourcefile)
    kernel_impl.getsourcelines = by_location(kernel_impl.getsourcelines)

    build = ASTTransformerContext.get_pos_info
    memo = {}

    def get_pos_info(self, node):
        body = getattr(node, "body", None)
        key = (self.file, self.lineno_offset, self.func.func.__name__, self.indent, type(node).__name__,
               node.lineno, node.end_lineno, node.col_offset, node.end_col_offset,
               body[0].lineno if isinstance(body, list) and body else None,
               tuple(self.src[node.lineno - 1:node.end_lineno]))
        text = memo.get(key)
        if text is None:
            text = memo[key] = build(self, node)
        return text

    ASTTransformerContext.get_pos_info = get_pos_info


_memoise_taichi_front_end()
backend.init(arch="cpu", precision="f64")


@pytest.fixture
def stop_and_resume(tmp_path, capsys):
    """``run(scene, argv, steps, resume=())``: the scene's command line ``argv`` (which must write
    snapshots) to its end, then again stopped after ``steps`` steps and resumed from that run's last
    snapshot (with the further options ``resume``); returns the last snapshots (tisph.output.io.load)
    of the uninterrupted run and of the resumed one."""
    from tisph.apps._cli import main
    from tisph.output import io

    def last_snapshot(out):
        return sorted((out / "snapshots").glob("*.hdf5"))[-1]

    def run(scene, argv, steps, resume=()):
        full, stopped, resumed = tmp_path / "full", tmp_path / "stopped", tmp_path / "resumed"
        assert main(scene, [*argv, "--out", str(full)]) == 0
        assert main(scene, [*argv, "--max-steps", str(steps), "--out", str(stopped)]) == 0
        assert main(scene, ["--restart", str(last_snapshot(stopped)), "--max-steps", "0", "--quiet", *resume,
                            "--out", str(resumed)]) == 0
        capsys.readouterr()
        return io.load(last_snapshot(full)), io.load(last_snapshot(resumed))

    return run


#: Test files whose runs build the same engines (tisph.numerics.engine): one pytest-xdist worker runs each
#: group, so each engine compiles once (``--dist loadgroup``; every other file is its own group).
SHARED_ENGINES = {
    # lattices and tubes run on the Simulation directly: the formulations, kernels, dimensions and options
    **{name: "lattice-engines" for name in ("test_engine.py", "test_gradh.py", "test_every_formulation.py",
                                            "test_linear_gradient.py", "test_field_declaration.py",
                                            "test_h_prescriptions.py", "test_viscosity_switch.py",
                                            "test_tube_scenes.py")},
    # runs of the scenes at their defaults (the KH scene's linear gradients and reconstruction)
    **{name: "scene-engines" for name in ("test_api.py", "test_cli.py", "test_kh_app.py", "test_blob_app.py",
                                          "test_report.py", "test_grid_reference.py", "test_square.py",
                                          "test_output_safety.py", "test_swift.py", "test_stability.py",
                                          "test_declared_scene.py", "test_snapshots.py",
                                          "test_scenes_2d_materials.py", "test_gamma_scenes.py",
                                          "test_restart.py", "test_kh_slab.py")},
}

#: Files that import pyro (and with it numba) or swiftsimio: about 270,000 objects more for every later
#: full garbage collection of the process to visit (0.15 s a pass instead of 0.03 s; a command-line scene
#: run makes one, tisph.apps._execute), so they run last in their group, and a group of their own last on
#: its worker.
HEAVY_IMPORTS = ("test_swift.py", "test_snapshots.py", "test_grid_reference.py", "test_io.py")

#: Files that make many command-line scene runs (the report: a warm-up and a run per rung), each with a
#: full garbage collection: first in their group, while the process holds the fewest objects.
FIRST_IN_GROUP = ("test_report.py",)

#: Seconds the longer groups take from an empty kernel cache (measured on two busy cores; their ratios
#: are what matters), which the workers' plans balance; any other group counts 2 s.
GROUP_SECONDS = {"scene-engines": 500, "lattice-engines": 330, "test_materials.py": 72,
                 "test_reconstruction.py": 70, "test_neighbours.py": 34, "test_formulation_table.py": 29,
                 "test_phase_h.py": 20, "test_render.py": 20, "test_continuity_weight.py": 20,
                 "test_stiffened_gas.py": 17, "test_engine_pool.py": 12, "test_gui.py": 12, "test_io.py": 8}


def pytest_collection_modifyitems(config, items):
    for item in items:
        item.add_marker(pytest.mark.xdist_group(SHARED_ENGINES.get(item.path.name, item.path.name)))
    # stable: the order is kept otherwise
    items.sort(key=lambda item: (item.path.name in HEAVY_IMPORTS, item.path.name not in FIRST_IN_GROUP))


def worker_plans(groups, workers) -> dict:
    """Each worker's groups, in the order it runs them: the longest group first to the worker with the
    least planned time (ties to the lower name), each worker's groups longest first and the heavy
    imports last."""
    load = {worker: 0.0 for worker in workers}
    plans = {worker: [] for worker in workers}
    for group in sorted(groups, key=lambda g: -GROUP_SECONDS.get(g, 2.0)):  # stable: collection order
        worker = min(workers, key=lambda w: load[w])
        plans[worker].append(group)
        load[worker] += GROUP_SECONDS.get(group, 2.0)
    return {worker: sorted(plan, key=lambda g: g in HEAVY_IMPORTS) for worker, plan in plans.items()}


@pytest.hookimpl(optionalhook=True)  # a hook of pytest-xdist: without it (-p no:xdist) none
def pytest_xdist_make_scheduler(config, log):
    """``--dist loadgroup`` on a fixed plan (:func:`worker_plans`) over the workers gw0, gw1, ...: each
    worker runs the same groups in the same order every time.  Taichi's offline cache keys a kernel by
    the ids of the fields it reads, which count every field the process allocated before, so a worker's
    kernel cache (TISPH_CACHE_DIR above) serves the runs that repeat what it ran the last time.  A
    worker done with its plan takes the last group not yet started of the worker with the most planned
    time left."""
    if config.getvalue("dist") != "loadgroup":
        return None
    from xdist.scheduler import LoadGroupScheduling

    def number(node):
        return int(node.gateway.id.lstrip("gw") or 0)

    class Planned(LoadGroupScheduling):
        plans = None

        @property
        def nodes(self):
            return sorted(super().nodes, key=number)

        def _assign_work_unit(self, node):
            if self.plans is None:
                self.plans = worker_plans(list(self.workqueue), [n.gateway.id for n in self.nodes])
            left = {worker: [g for g in plan if g in self.workqueue] for worker, plan in self.plans.items()}
            mine = left.get(node.gateway.id)
            if mine:
                group = mine[0]
            else:
                busiest = max(left, key=lambda w: sum(GROUP_SECONDS.get(g, 2.0) for g in left[w]))
                group = left[busiest][-1] if left[busiest] else next(iter(self.workqueue))
            self.workqueue.move_to_end(group, last=False)
            super()._assign_work_unit(node)

    return Planned(config, log)


@pytest.fixture(scope="session")
def ti_backend():
    return backend.active()
