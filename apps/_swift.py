"""``--export-swift DIR`` and ``--analyse DIR`` of every scene (tisph.output.swift; docs/swift.md)."""
from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from tisph.errors import BadInput
from tisph.params import set_arguments

log = logging.getLogger(__name__)

#: The column name of SWIFT's run in the analysis outputs (CSV headers, summary.json).
ANALYSED = "swift"


def export_scene(scene, params, directory: str, quiet: bool = False) -> int:
    """Write the scene's t = 0 state and numerics for SWIFT into ``directory``; exit status."""
    from tisph import backend
    from tisph.output import swift
    from tisph.scenes.runs import start_state

    if params["run.compare"]:
        raise BadInput("--export-swift exports one formulation (SWIFT runs one scheme); leave out --compare")
    backend.init(precision=params["run.precision"], threads=params["run.threads"] or None)
    try:
        state, config = start_state(scene, params)
        written = swift.export(directory, name=scene.name, state=state, config=config,
                               t_end=params["run.t_end"], output_dt=params["run.output_dt"],
                               snapshot_dt=params["run.snapshot_dt"] if params["run.snapshots"] else 0.0,
                               analyse_options=set_up_options(scene, params))
    except OSError as exc:
        raise BadInput(f"--export-swift {directory}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if not quiet:
        print(f"{scene.name}: {state.n} particles for SWIFT {swift.SWIFT_VERSION} in {written.directory} "
              f"({written.ics.name}, {written.parameters.name}, {written.readme.name}); configure with "
              + " ".join(written.configure))
    return 0


def set_up_options(scene, params) -> list:
    """The options that give ``--analyse`` this run's set-up: --n and the scene's own parameters
    that differ from their defaults (a 3D KH slab's box depends on both)."""
    options = [] if params.is_default("run.n") else ["--n", str(params["run.n"])]
    return options + set_arguments({key: params[key] for key in params
                                    if key.startswith(scene.name + ".") and not params.is_default(key)})


def analyse_scene(scene, params, args) -> int:
    """The scene's diagnostics, errors, CSVs and plots of a directory of SWIFT files; exit status.

    Every file is read back (:func:`tisph.output.swift.read_state`) and its density and pressure
    evaluated with the scene's formulation and kernel, so the figures are those tisph's own
    estimators give for SWIFT's particles."""
    from tisph import backend
    from tisph.numerics.simulation import Simulation
    from tisph.output import swift
    from tisph.output.atomic import atomic_write_text
    from tisph.run import Run
    from tisph.scenes.outputs import SceneOutputs
    from tisph.scenes.runs import RunContext, sim_config, write_summary

    wall0 = time.perf_counter()
    try:
        paths = swift.snapshot_paths(args.analyse)
    except ValueError as exc:
        raise BadInput(f"--analyse: {exc}") from None
    backend.init(precision=params["run.precision"], threads=params["run.threads"] or None)
    config = sim_config(scene, params, params["sph.formulation"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params.set("run.compare", False, source="--analyse")
    run = None
    ctx = None
    outputs = None
    first_totals = None
    for index, path in enumerate(paths):
        try:
            state = swift.read_state(path, kernel=params["sph.kernel"])
        except ValueError as exc:
            raise BadInput(f"--analyse: {exc}") from None
        if index == 0:
            _check_scene_geometry(scene, params, state, path)
        if run is not None:
            run.sim.close()
        try:  # a file without the MaterialIDs (or with ids) a scene of several materials (or one) needs
            sim = Simulation(state, config)
        except ValueError as exc:
            raise BadInput(f"--analyse: {path}: {exc}") from None
        sim.initialise()
        if first_totals is None:
            first_totals = sim.initial_totals
        sim.initial_totals = first_totals  # conservation: the drift from the first file to this one
        if run is None:
            run = Run(ANALYSED, sim)
            ctx = RunContext(scene, params, out, [run])
            outputs = SceneOutputs(ctx)
        run.sim = sim
        outputs.output(_At(sim.time, index))
    errors = {ANALYSED: scene.evaluate(run, params)}
    ctx.extra["errors"] = errors
    ctx.extra.setdefault("summary", {}).update(analysed=str(args.analyse), files=[str(p) for p in paths])
    # SWIFT's snapshots record neither its steps nor its timings: taken from its timesteps.txt
    # where the directory has one, left out (null, not 0) otherwise
    timesteps = swift.read_timesteps(args.analyse)
    ctx.extra["not_measured"] = ("density_passes_per_step", "density_sums_per_step", "min_dt", "guards",
                                 "guard_first", "h_unconverged_steps", "seconds", "snapshot_seconds")
    if timesteps is None:
        ctx.extra["not_measured"] += ("steps", "microseconds_per_particle_step", "step_seconds")
    else:
        run.sim.stats.steps = timesteps["steps"]
        run.step_seconds = timesteps["wall_seconds"]
        ctx.extra["summary"]["swift_run"] = timesteps
    outputs.finish()
    if scene.finish:
        scene.finish(ctx)
    atomic_write_text(out / "config.toml", params.to_toml())
    write_summary(ctx, time.perf_counter() - wall0)
    if not args.quiet:
        text = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                         for k, v in errors[ANALYSED].items())
        print(f"{scene.name} [{ANALYSED}, {len(paths)} files]: {text or 'no error defined'}; wrote {out}",
              file=sys.stdout)
    return 0


def _check_scene_geometry(scene, params, state, path) -> None:
    """BadInput unless the analysed files have the scene's dimension and box (snapshots of
    another scene would otherwise be scored against this one's reference)."""
    import numpy as np

    from tisph.scenes.size import PROBE_N, with_resolution

    dim = scene.dim(params)
    # a probe at a few particles has the box, except where the box follows n (the 3D KH slab)
    probe_n = min(params["run.n"], PROBE_N) if dim < 3 else params["run.n"]
    probe = scene.build(with_resolution(params, probe_n))
    if state.dim != dim or not np.allclose(state.box, probe.box, rtol=1e-9):
        raise BadInput(f"--analyse: {path} is a {state.dim}D box {np.round(state.box, 6).tolist()}, "
                       f"not the {scene.name} scene's {dim}D box {np.round(probe.box, 6).tolist()}: "
                       "another scene's files?")


class _At:
    """The runner's view an output hook reads (time and output index) for one analysed file."""

    def __init__(self, t: float, index: int):
        self.time, self.output_index = t, index
