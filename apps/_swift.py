"""``--export-swift DIR`` and ``--analyse DIR`` of every scene (tisph.swift; docs/swift.md)."""
from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

from ._errors import BadInput

log = logging.getLogger(__name__)

#: The column name of SWIFT's run in the analysis outputs (CSV headers, summary.json).
ANALYSED = "swift"


def _start_state(scene, params):
    """(state, config) of the scene's one formulation at t = 0, as a run would start."""
    from ._cli import sim_config

    formulation = params["sph.formulation"]
    config = sim_config(scene, params, formulation)
    state = scene.build(params)
    if scene.prepare:
        state = scene.prepare(state, params, config)
    return state, config


def export_scene(scene, params, directory: str, quiet: bool = False) -> int:
    """Write the scene's t = 0 state and numerics for SWIFT into ``directory``; exit status."""
    from tisph import backend, swift

    if params["run.compare"]:
        raise BadInput("--export-swift exports one formulation (SWIFT runs one scheme); leave out --compare")
    backend.init(precision=params["run.precision"], threads=params["run.threads"] or None)
    try:
        state, config = _start_state(scene, params)
        written = swift.export(directory, name=scene.name, state=state, config=config, t_end=params["run.t_end"],
                               output_dt=params["run.output_dt"],
                               snapshot_dt=params["run.snapshot_dt"] if params["run.snapshots"] else 0.0)
    except OSError as exc:
        raise BadInput(f"--export-swift {directory}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if not quiet:
        print(f"{scene.name}: {state.n} particles for SWIFT {swift.SWIFT_VERSION} in {written.directory} "
              f"({written.ics.name}, {written.parameters.name}, {written.readme.name}); configure with "
              + " ".join(written.configure))
    return 0


def analyse_scene(scene, params, args) -> int:
    """The scene's diagnostics, errors, CSVs and plots of a directory of SWIFT files; exit status.

    Every file is read back (:func:`tisph.swift.read_state`) and its density and pressure
    evaluated with the scene's formulation and kernel, so the figures are those tisph's own
    estimators give for SWIFT's particles."""
    from tisph import backend, swift
    from tisph.atomic import atomic_write_text
    from tisph.run import Run
    from tisph.simulation import Simulation

    from ._cli import RunContext, sim_config, write_summary
    from ._outputs import SceneOutputs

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
    for index, path in enumerate(paths):
        try:
            state = swift.read_state(path, kernel=params["sph.kernel"])
        except ValueError as exc:
            raise BadInput(f"--analyse: {exc}") from None
        if run is not None:
            run.sim.close()
        sim = Simulation(state, config)
        sim.initialise()
        if run is None:
            run = Run(ANALYSED, sim)
            ctx = RunContext(scene, params, out, [run])
            outputs = SceneOutputs(ctx)
        run.sim = sim
        outputs.output(_At(sim.time, index))
    errors = {ANALYSED: scene.evaluate(run, params)}
    ctx.extra["errors"] = errors
    ctx.extra.setdefault("summary", {}).update(analysed=str(args.analyse), files=[str(p) for p in paths])
    outputs.finish()
    if scene.finish:
        scene.finish(ctx)
    atomic_write_text(out / "config.toml", params.to_toml())
    write_summary(ctx, time.perf_counter() - wall0)
    if not args.quiet:
        text = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in errors[ANALYSED].items())
        print(f"{scene.name} [{ANALYSED}, {len(paths)} files]: {text or 'no error defined'}; wrote {out}", file=sys.stdout)
    return 0


class _At:
    """The runner's view an output hook reads (time and output index) for one analysed file."""

    def __init__(self, t: float, index: int):
        self.time, self.output_index = t, index
