"""The shared command line of every scene (a contract: scripts and the README rely on it).

    python -m tisph.apps.<scene> [--formulation F] [--kernel K] [--n N] [--t-end T]
        [--max-steps K] [--max-wall S] [--out DIR] [--no-frames] [--video PATH] [--set key=value ...]
        [--snapshot-dt DT] [--restart SNAPSHOT] [--config FILE] [--dry-run]

Bad input gives a one-line error naming the bad value and exit status 2, before anything is
written, and so does a run too large for the available memory (sized before it is generated,
apps/_size.py; ``--dry-run`` prints the size and writes nothing).  A run that goes unstable stops with a one-line diagnostic, status 1, and a
summary.json whose ``status`` says why.  SIGINT or SIGTERM stops a run at the end of its
current step with a final snapshot and a summary.json with status "interrupted", exit status
130.  Snapshots (DIR/snapshots/snapshot_NNNN.hdf5, at the end and every --snapshot-dt) are
restart files: --restart continues a run bit for bit (see README "Snapshots and restart").
"""
from __future__ import annotations

import argparse
import gc
import logging
import math
import os
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Optional

from tisph import __version__
from tisph.formulations import FORMULATIONS
from tisph.kernels import KERNEL_NAMES
from tisph.params import Param, Parameters, plain
from tisph.run import Run, SnapshotWriter, last_output_index  # noqa: F401 (SnapshotWriter: re-exported)

from ._errors import (EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_OUTPUT, EXIT_UNSTABLE,  # noqa: F401 (re-exported)
                      BadInput, OneLineParser)
from ._outdir import OutputDirectory, scene_output_patterns
from ._runs import RunContext, make_runner, restore_run, sim_config, write_summary  # noqa: F401 (re-exported)

log = logging.getLogger(__name__)

SPH_PARAMETERS = {
    "sph.formulation": Param("energy", "SPH formulation: " + ", ".join(FORMULATIONS) + " (docs/energy-form.md)"),
    "sph.kernel": Param("cubic", "smoothing kernel: " + ", ".join(KERNEL_NAMES)),
    "sph.eta": Param(1.2, "support radius H = 2 eta V^(1/d), V the particle volume (neighbours ~ (2 eta)^d)",
                     above=0.0),
    "sph.cfl": Param(0.3, "Courant factor of dt = cfl h / v_sig", above=0.0, at_most=1.0),
    "sph.acc_cfl": Param(0.3, "acceleration factor of dt = acc_cfl sqrt(h / |a|)", above=0.0),
    "sph.alpha": Param(1.0, "artificial viscosity alpha (Monaghan 1997), the ceiling with the switch", at_least=0.0),
    "sph.beta": Param(3.0, "signal-velocity beta of the viscosity and the time step", at_least=0.0),
    "sph.balsara": Param(False, "Balsara (1995) shear switch on the viscosity (2D and 3D)"),
    "sph.h_tol": Param(1e-3, "smoothing-length iteration tolerance max |H_new / H - 1|", above=0.0),
    "sph.h_max_iter": Param(30, "density passes per step before the h iteration counts as unconverged",
                           at_least=1),
    "sph.h_iterate_all": Param(False, "every h pass sums all particles, not only those whose H moved"),
    "sph.fixed_h": Param(False, "keep every support radius at its initial value"),
    "sph.guard": Param(True, "energy guards: a half kick lowers u by at most 1/sqrt(2), u above a floor"),
    "sph.cell_fraction": Param(1.0, "neighbour-grid cell width over the median support radius", above=0.0),
    "sph.conductivity": Param(0.0, "artificial conductivity alpha_u (Price 2008); 0 = off", at_least=0.0),
    "sph.conductivity_signal": Param("pressure", "the conductivity's signal speed: pressure, sqrt(|P_i - P_j| / "
                                                 "rho_ij) (Price 2008), or velocity, |v_ij . x_ij| / r_ij (Wadsley "
                                                 "et al. 2008), which mixes u in shear layers (docs/physics.md)"),
    "sph.alpha_switch": Param(False, "Morris & Monaghan (1997) per-particle alpha_i in [alpha_min, alpha]"),
    "sph.alpha_min": Param(0.1, "floor of the switch's alpha_i (at most sph.alpha)", at_least=0.0),
    "sph.alpha_decay": Param(0.1, "the switch's decay: alpha_i relaxes over h / (alpha_decay c)", above=0.0),
    "sph.h_continuous": Param(False, "symmetrised formulations: H_i >= H_j - r_ij for every neighbour"),
    "sph.gradient": Param("kernel", "gradient in the forces, viscosity and conductivity: kernel, or linear (integral "
                                    "approach, Garcia-Senz et al. 2012: its difference-form estimate is exact for "
                                    "linear fields; docs/physics.md)"),
    "sph.gradient_condition": Param(1e4, "with gradient = linear: a correction matrix with a larger condition "
                                         "number falls back to the kernel gradient (counted in guards)", at_least=1.0),
    "sph.reconstruct": Param("none", "viscosity and conductivity on values reconstructed linearly to each pair's "
                                     "midpoint with a van Leer limiter (none, linear; docs/physics.md)"),
    "sph.reconstruct_shock": Param(0.01, "with reconstruct = linear: the reconstruction fades out, and the plain "
                                         "viscosity acts, where a particle within a pair's supports compresses "
                                         "faster than this (-div v H / c, weighted by the compression's share of "
                                         "grad v; gone at twice it): shocks (docs/physics.md)", above=0.0),
    "sph.h_from": Param("formulation", "what H follows: the formulation's volume (formulation), the number "
                                       "density (number; symmetrised formulations) or the number density with "
                                       "phase weights, continuous across contacts (phase; the symmetrised "
                                       "formulations and energy; docs/energy-form.md)"),
    "sph.h_phase_max": Param(100.0, "with h_from = phase: the largest phase weight kappa_i (a particle counts "
                                    "1 / kappa_i in the number density that sets H, so a dense phase has up "
                                    "to kappa_i times the neighbours)", at_least=1.0),
}

#: Parameters that act only where another setting holds: key -> (that setting, in words; whether it
#: holds).  A value set for one of them where the setting does not hold is logged, not refused.
DEPENDENT_PARAMETERS = {
    "sph.conductivity_signal": ("sph.conductivity > 0", lambda p: p["sph.conductivity"] > 0),
    "sph.alpha_min": ("sph.alpha_switch = true", lambda p: p["sph.alpha_switch"]),
    "sph.alpha_decay": ("sph.alpha_switch = true", lambda p: p["sph.alpha_switch"]),
    "sph.h_phase_max": ("sph.h_from = phase", lambda p: p["sph.h_from"] == "phase"),
    "sph.reconstruct_shock": ("sph.reconstruct = linear", lambda p: p["sph.reconstruct"] == "linear"),
    "sph.gradient_condition": ("sph.gradient = linear or sph.reconstruct = linear",
                               lambda p: "linear" in (p["sph.gradient"], p["sph.reconstruct"])),
}


def warn_inactive(params: Parameters) -> None:
    """Log each dependent parameter given a value other than its default that has no effect
    because the setting it depends on does not hold (a config.toml or a snapshot repeats every
    default: those are not the user's settings)."""
    for key, (needs, holds) in DEPENDENT_PARAMETERS.items():
        if key in params and not params.is_default(key) and not holds(params):
            log.warning("%s = %s has no effect without %s", key, params[key], needs)


RUN_PARAMETERS = {
    "run.n": Param(100, "resolution: particles per unit length (--n)", at_least=1),
    "run.t_end": Param(1.0, "end time (--t-end)", at_least=0.0, restart_may_change=True),
    "run.max_steps": Param(0, "stop after this many steps; 0 = no limit (--max-steps)", at_least=0,
                           restart_may_change=True),
    "run.max_wall_seconds": Param(0.0, "stop this many seconds after the start; 0 = no limit (--max-wall)",
                                   at_least=0.0, restart_may_change=True),
    "run.output_dt": Param(0.1, "interval of outputs: diagnostics and frames", above=0.0,
                           restart_may_change=True),
    "run.frames": Param(True, "draw frames, video and plots (--no-frames: false)", restart_may_change=True),
    "run.fps": Param(24, "frames per second of the video", above=0, restart_may_change=True),
    "run.resolution": Param(512, "frame width in pixels", at_least=16, restart_may_change=True),
    "run.precision": Param("f64", "floating-point precision: f64 or f32 (--precision)"),
    "run.threads": Param(0, "CPU threads; 0 = all (--threads)", at_least=0, restart_may_change=True),
    "run.compare": Param(False, "run standard and energy SPH side by side (--compare)"),
    "run.progress_seconds": Param(2.0, "seconds between progress lines (0: every step)", at_least=0.0,
                                  restart_may_change=True),
    "run.max_projected_steps": Param(20_000_000, "stop as unstable when the time step would need more "
                                                 "steps than this to finish", at_least=1, restart_may_change=True),
    "run.snapshots": Param(True, "write restart snapshots (the final one at least)", restart_may_change=True),
    "run.snapshot_dt": Param(0.0, "interval of periodic snapshots; 0 = only the final one (--snapshot-dt)",
                              at_least=0.0, restart_may_change=True),
}


@dataclass
class Scene:
    """What a scene module declares; the runner does the rest.

    ``build(params) -> ParticleState``; ``evaluate(run, params) -> dict`` of named errors;
    ``diagnostics`` and ``frames`` declare what is recorded and drawn at every output time
    (apps/_outputs.py writes them); ``on_output(ctx)``, where given, is called after them at t = 0
    and at every output time for anything else;
    ``finish(ctx)`` after the last step (plots); ``prepare(state, params, config)``, where given,
    makes each formulation's own initial state from the built one (a relaxed start).  ``defaults`` holds the scene's own
    "scene.key" parameters and any overrides of the sph.* / run.* defaults.
    """

    name: str
    description: str
    dim: Callable
    defaults: dict
    build: Callable
    evaluate: Callable
    validate: Optional[Callable] = None
    on_output: Optional[Callable] = None
    finish: Optional[Callable] = None
    diagnostics: tuple = ()  # apps/_outputs.Diagnostic: figures recorded at every output time
    frames: Optional[object] = None  # apps/_outputs.Frames: what the frames show (None: no frames)
    add_arguments: Optional[Callable] = None
    prepare: Optional[Callable] = None  # prepare(state, params, config) -> the state one formulation starts from
    prepare_status: Optional[Callable] = None  # prepare_status(params) -> what prepare does, for the terminal ("" none)
    apply_arguments: Optional[Callable] = None
    gamma_key: str = ""
    outputs: tuple = ()  # files its finish writes beside the diagnostics' (apps/_outdir.scene_output_patterns)

    @property
    def has_frames(self) -> bool:
        return self.frames is not None

    def parameters(self) -> Parameters:
        merged = dict(SPH_PARAMETERS)
        merged.update(RUN_PARAMETERS)
        for key, value in self.defaults.items():
            # a scene's own key comes as a Param; a plain value overrides a common key's default
            # (keeping the common key's meaning and range: one declaration of each)
            merged[key] = value if isinstance(value, Param) or key not in merged else replace(merged[key], default=value)
        return Parameters(merged, sources={key: "scene" for key in self.defaults})



def build_parser(scene: Scene, prog: Optional[str] = None) -> argparse.ArgumentParser:
    params = scene.parameters()
    listing = "\n".join(f"  {k} = {plain(v)}" + (f"\n      {params.describe(k)}" if params.describe(k) else "")
                        for k, v in params.items())
    parser = OneLineParser(
        prog=prog or f"python -m tisph.apps.{scene.name}", description=scene.description,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="parameters for --set (with defaults):\n" + listing)
    parser.add_argument("--formulation", metavar="{" + ",".join(sorted(FORMULATIONS)) + "}",
                        help=f"SPH formulation (default: {params['sph.formulation']})")
    parser.add_argument("--kernel", metavar="{" + ",".join(KERNEL_NAMES) + "}",
                        help=f"smoothing kernel (default: {params['sph.kernel']})")
    parser.add_argument("--n", metavar="N", help=f"resolution: particles per unit length (default: {params['run.n']})")
    parser.add_argument("--compare", action="store_true",
                        help="run standard and energy SPH from the same initial state, side by side")
    parser.add_argument("--t-end", metavar="T", help=f"end time (default: {params['run.t_end']})")
    parser.add_argument("--max-steps", metavar="K", help="stop after K steps (default: 0 = no limit)")
    parser.add_argument("--max-wall", metavar="S", help="stop at the first step boundary S seconds after the run "
                                                        "started, with a final snapshot (default: 0 = no limit)")
    parser.add_argument("--out", metavar="DIR", default=f"out/{scene.name}",
                        help="output directory (default: %(default)s), one run's at a time: a new run first "
                             "removes what an earlier one wrote there (" + ", ".join(scene_output_patterns(scene))
                             + "; docs/outputs.md)")
    parser.add_argument("--no-frames", action="store_true", help="skip rendering frames and video")
    parser.add_argument("--video", metavar="PATH", help=f"video path (default: DIR/{scene.name}.mp4 when frames are on)")
    parser.add_argument("--precision", choices=("f64", "f32"), help="floating-point precision (default: f64)")
    parser.add_argument("--threads", metavar="K", help="CPU threads (default: all)")
    parser.add_argument("--snapshot-dt", metavar="DT",
                        help="snapshot interval, DIR/snapshots/snapshot_NNNN.hdf5 (default: "
                             f"{params['run.snapshot_dt']:g} = only the final snapshot)")
    parser.add_argument("--restart", metavar="SNAPSHOT",
                        help="continue the run stored in SNAPSHOT, with its parameters unless overridden here")
    parser.add_argument("--config", metavar="FILE",
                        help="take the parameters of a config.toml a run wrote (--set and the options above apply on top)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override any parameter listed below (repeatable)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines; warnings and errors only")
    parser.add_argument("--verbose", action="store_true", help="log what the engine does (compilation, smoothing-length "
                                                               "iterations, snapshots) at INFO level")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the particle count, memory and a rough run time, and write nothing")
    from ._gui import gui_help

    parser.add_argument("--export-swift", metavar="DIR",
                        help="write the t = 0 state, a parameter file and a README for SWIFT into DIR, and run nothing "
                             "(docs/swift.md)")
    parser.add_argument("--analyse", metavar="DIR",
                        help="run nothing: compute the scene's diagnostics, errors, CSVs and plots of the SWIFT "
                             "snapshots in DIR")
    parser.add_argument("--gui", action="store_true", help=gui_help())
    parser.add_argument("--hold", action="store_true", help="with --gui: keep the window open at the end until q")
    parser.add_argument("--version", action="version", version=f"tisph {__version__}")
    if scene.add_arguments:
        scene.add_arguments(parser)
    return parser


def parse(scene: Scene, argv, prog: Optional[str] = None) -> tuple:
    """Parse and validate; returns (params, args).  Raises BadInput with a one-line message."""
    parser = build_parser(scene, prog)
    args = parser.parse_args(argv)
    params = scene.parameters()
    args.restart_snapshot = None
    try:
        if args.restart:
            args.restart_snapshot = load_restart(scene, params, args.restart)
        if args.config:
            params.read_toml(args.config)
        for text in args.set:
            params.assign(text)
        direct = {"sph.formulation": ("--formulation", args.formulation), "sph.kernel": ("--kernel", args.kernel),
                  "run.n": ("--n", args.n), "run.t_end": ("--t-end", args.t_end),
                  "run.max_steps": ("--max-steps", args.max_steps), "run.max_wall_seconds": ("--max-wall", args.max_wall),
                  "run.precision": ("--precision", args.precision), "run.threads": ("--threads", args.threads),
                  "run.snapshot_dt": ("--snapshot-dt", args.snapshot_dt)}
        for key, (option, value) in direct.items():
            if value is not None:
                params.set(key, value, source=option)
        if args.no_frames:
            params.set("run.frames", False, source="--no-frames")
        if args.compare:
            params.set("run.compare", True, source="--compare")
        if args.video and not scene.has_frames:
            raise ValueError(f"--video: the {scene.name} scene draws no frames (profile or plot only)")
        if args.video and args.no_frames:
            raise ValueError("--video and --no-frames exclude each other")
        if scene.apply_arguments:
            scene.apply_arguments(args, params)
        validate_common(scene, params)
        if scene.validate:
            scene.validate(params)
        if args.restart_snapshot is not None:
            check_restart(scene, params, args.restart_snapshot)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    warn_inactive(params)
    return params, args


def validate_common(scene: Scene, params: Parameters) -> None:
    from tisph.formulations import formulation_class

    form_cls = formulation_class(params["sph.formulation"])  # ValueError naming an unknown or renamed one
    if params["sph.h_continuous"] and form_cls.uses_gradh:
        raise ValueError(f"sph.h_continuous applies to the symmetrised formulations (standard, energy-seed), "
                         f"not {params['sph.formulation']!r}")
    from tisph.simulation import CHOICES, unknown_choice

    for name in CHOICES:
        message = unknown_choice(name, params[f"sph.{name}"], prefix="sph.")
        if message:
            raise ValueError(message)
    for name in run_formulations(params):
        if not formulation_class(name).accepts_h_from(params["sph.h_from"]):
            raise ValueError(f"sph.h_from {params['sph.h_from']!r} applies to the symmetrised formulations "
                             f"(standard, energy-seed){' and energy' if params['sph.h_from'] == 'phase' else ''}, "
                             f"not {name!r}")
    if params["sph.kernel"] not in KERNEL_NAMES:
        raise ValueError(f"unknown kernel {params['sph.kernel']!r} (choose from {', '.join(KERNEL_NAMES)})")
    if params["run.n"] <= 0:
        raise ValueError(f"--n must be a positive integer, got {params['run.n']}")
    t_end = params["run.t_end"]
    if not math.isfinite(t_end) or t_end < 0:
        raise ValueError(f"--t-end must be a finite number >= 0, got {t_end}")
    if params["run.max_steps"] < 0:
        raise ValueError(f"--max-steps must be >= 0, got {params['run.max_steps']}")
    wall = params["run.max_wall_seconds"]
    if not math.isfinite(wall) or wall < 0:
        raise ValueError(f"--max-wall must be a finite number of seconds >= 0, got {wall}")
    snapshot_dt = params["run.snapshot_dt"]
    if not math.isfinite(snapshot_dt) or snapshot_dt < 0:
        raise ValueError(f"--snapshot-dt must be a finite number >= 0, got {snapshot_dt}")
    if params["run.threads"] < 0:
        raise ValueError(f"--threads must be >= 0, got {params['run.threads']}")
    if params["run.precision"] not in ("f64", "f32"):
        raise ValueError(f"unknown precision {params['run.precision']!r} (choose from f64, f32)")
    if scene.gamma_key and params[scene.gamma_key] <= 1.0:
        raise ValueError(f"gamma must be > 1, got {params[scene.gamma_key]}")
    params.check()  # the declared ranges (SPH_PARAMETERS, RUN_PARAMETERS, the scenes' own)


def load_restart(scene: Scene, params: Parameters, path: str):
    """Read ``--restart SNAPSHOT`` and take its parameters (the command line is applied after).

    Raises ValueError (tisph.io.SnapshotError for unreadable files) with a one-line message.
    """
    from tisph import io

    snapshot = io.load(path)
    runner = snapshot.restart.get("runner")
    if not runner:
        raise ValueError(f"snapshot {path}: holds no restart data of a tisph.apps run")
    if runner.get("scene") != scene.name:
        raise ValueError(f"snapshot {path} is from a {runner.get('scene')!r} run, not {scene.name!r}")
    for key, value in snapshot_parameters(scene, snapshot).items():
        params.set(key, value, source=f"snapshot {path}")
    params.set("run.compare", False, source=f"snapshot {path}")  # a snapshot holds one formulation's run
    if str(snapshot.code.get("Code Version", "")).startswith("0.1."):
        # tisph 0.1 called the seed's equations "energy" and the pressure-energy scheme "energy-gradh"
        from tisph.formulations import LEGACY_NAMES

        for record in (runner, snapshot.restart["config"]):
            record["formulation"] = LEGACY_NAMES.get(record["formulation"], record["formulation"])
    params.set("sph.formulation", runner["formulation"], source=f"snapshot {path}")
    return snapshot


def snapshot_parameters(scene: Scene, snapshot) -> dict:
    """The scene's parameters that ``snapshot`` stores, as typed values."""
    stored = scene.parameters()
    keys = [key.replace(":", ".", 1) for key in snapshot.parameters]
    for dotted, value in zip(keys, snapshot.parameters.values()):
        if dotted in stored:
            stored.set(dotted, value)
    return {dotted: stored[dotted] for dotted in keys if dotted in stored}


def check_restart(scene: Scene, params: Parameters, snapshot) -> None:
    """A restart continues the stored run: same formulation, kernel and dimension, and the same
    value of every parameter but those that say when and what the run writes (a Param's
    ``restart_may_change``: run.t_end, run.output_dt, ...).  The initial state (run.n, the
    scene's own keys) and the numerics (sph.*, gamma) are the snapshot's; a command that asks
    for others is refused, so config.toml records what was really run."""
    for key, value in snapshot_parameters(scene, snapshot).items():
        declared = params.declaration(key)
        if key in ("run.compare", "sph.formulation"):
            continue  # a restart continues one formulation of a --compare run (checked below)
        if params[key] != value and not (declared is not None and declared.restart_may_change):
            raise ValueError(f"--restart continues the stored run: {key} = {plain(params[key])} differs from the "
                             f"snapshot's {plain(value)} (leave it out, or start a new run)")
    stored = snapshot.restart["config"]
    for key, name in (("sph.formulation", "formulation"), ("sph.kernel", "kernel")):
        if params[key] != stored[name]:
            raise ValueError(f"--restart continues the snapshot's {name} {stored[name]!r}; "
                             f"it cannot switch to {params[key]!r}")
    if params["run.compare"]:
        raise ValueError("--restart continues one formulation; run.compare must be false")
    if scene.dim(params) != snapshot.dim:
        raise ValueError(f"snapshot {snapshot.path} is {snapshot.dim}D but this scene is {scene.dim(params)}D")


def _resume_frames(directory: Path, count: int):
    """A FrameSequence that keeps the first ``count`` frames of an earlier run and writes on after them."""
    from tisph.video import FrameSequence, list_frames

    frames = FrameSequence(directory, clear_existing=False)
    kept = list_frames(directory)[:count]
    for stale in list_frames(directory)[count:]:
        stale.unlink()
    if kept:
        import imageio.v3 as iio

        height, width = iio.improps(kept[0]).shape[:2]
        frames._size = (width, height)  # FrameSequence has no public resume; it numbers by _paths
        frames._paths = list(kept)
    return frames


def run_formulations(params: Parameters) -> list:
    """The formulations a run steps: tisph.formulations.COMPARE with run.compare, else sph.formulation."""
    from tisph.formulations import COMPARE

    return list(COMPARE) if params["run.compare"] else [params["sph.formulation"]]


def new_runs(scene: Scene, params: Parameters, quiet: bool = True) -> list:
    """One Run per formulation, each on its own copy of the scene's initial state (not initialised);
    unless ``quiet``, the scene's ``prepare_status`` line before each formulation's preparation."""
    from tisph.simulation import Simulation

    state = scene.build(params)
    runs = []
    for formulation in run_formulations(params):
        config = sim_config(scene, params, formulation)
        status = scene.prepare_status(params) if scene.prepare and scene.prepare_status else ""
        if status and not quiet:
            print(f"{scene.name} [{formulation}]: {status} ...", flush=True)
        start = scene.prepare(state, params, config) if scene.prepare else state.copy()
        runs.append(Run(formulation, Simulation(start, config)))
    return runs


def check_size(scene: Scene, params: Parameters, formulations: list, dry_run: bool, quiet: bool = True) -> bool:
    """Size the run of ``formulations`` before generating it (apps/_size.py): with ``dry_run`` print
    the size and return True (nothing is written), else print it as the run's first line unless
    ``quiet``; raise BadInput when it would not fit in the available memory."""
    from ._size import MAX_FILES, available_memory, estimate, format_bytes

    try:
        size = estimate(scene, params, formulations)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    if size.outputs > MAX_FILES:
        raise BadInput(f"run.output_dt = {plain(params['run.output_dt'])}: {size.outputs:,} output times to "
                       f"t = {plain(params['run.t_end'])}, more than {MAX_FILES:,}")
    if size.snapshots > MAX_FILES:
        raise BadInput(f"--snapshot-dt {plain(params['run.snapshot_dt'])}: {size.snapshots:,} snapshots to "
                       f"t = {plain(params['run.t_end'])}, more than {MAX_FILES:,}")
    available = available_memory()
    if available is not None and size.image_bytes > available:
        raise BadInput(f"run.resolution = {params['run.resolution']}: one frame needs about "
                       f"{format_bytes(size.image_bytes)} of memory, but {format_bytes(available)} is available")
    if available is not None and size.bytes > available:  # a dry run says so too, with the same exit status
        raise BadInput(f"--n {params['run.n']}: about {size.particles:,} particles need about "
                       f"{format_bytes(size.bytes)} of memory, but {format_bytes(available)} is available")
    if dry_run:
        print(f"{scene.name} at n = {params['run.n']}: {size.describe()}; nothing written")
        return True
    if not quiet:
        print(f"{scene.name} [{','.join(formulations)}] at n = {params['run.n']}: {size.describe()}", flush=True)
    return False


def execute(scene: Scene, params: Parameters, args) -> int:
    """Run a validated scene; returns the exit status."""
    from tisph import backend, engine as engines
    from tisph.neighbours import GridError

    from ._gui import check_gui

    check_gui(scene, params, args)
    if getattr(args, "export_swift", None) or getattr(args, "analyse", None):
        from ._swift import analyse_scene, export_scene

        if args.export_swift and args.analyse:
            raise BadInput("--export-swift and --analyse exclude each other")
        if getattr(args, "restart_snapshot", None) is not None or getattr(args, "gui", False):
            raise BadInput("--export-swift and --analyse run nothing: leave out --restart and --gui")
        if args.export_swift:
            return export_scene(scene, params, args.export_swift, quiet=args.quiet)
        return analyse_scene(scene, params, args)
    wall0 = time.perf_counter()
    formulations = run_formulations(params)
    restart = getattr(args, "restart_snapshot", None)
    check_writable_video(scene, params, args)
    if restart is None and check_size(scene, params, formulations, getattr(args, "dry_run", False), args.quiet):
        return 0
    built0 = engines.stats.built
    if not args.quiet:
        print(f"{scene.name} [{','.join(formulations)}]: building the initial state and the engines "
              f"(kernels compile on a first run, later runs load them from the cache) ...", flush=True)
    threads = params["run.threads"] or None
    backend.init(precision=params["run.precision"], threads=threads)
    try:
        if restart is not None:
            runs = [restore_run(scene, params, restart)]
        else:
            runs = new_runs(scene, params, quiet=args.quiet)
    except (ValueError, GridError) as exc:
        raise BadInput(str(exc)) from None
    out = Path(args.out)
    directory = OutputDirectory(out)
    directory.acquire()  # BadInput while another run writes there
    try:
        if restart is not None:
            check_restart_outputs(out, runs[0])
        else:
            directory.clear(scene_output_patterns(scene))
        return _execute_locked(scene, params, args, runs, out, wall0, built0)
    finally:
        directory.release()


def kept_outputs(out: Path) -> str:
    """What a run whose summary.json could not be written leaves in ``out``, in words."""
    snapshots = sorted(p.relative_to(out).as_posix() for p in out.glob("snapshots/**/snapshot_*.hdf5"))
    kept = [name for name in ("config.toml",) if (out / name).is_file()]
    if snapshots:
        kept.append(f"{len(snapshots)} snapshots (the last {snapshots[-1]})")
    return "kept: " + (", ".join(kept) if kept else "nothing")


def check_writable_video(scene: Scene, params: Parameters, args) -> None:
    """BadInput before any work for a --video path that cannot take the video (a directory, or a
    parent that cannot be created or written)."""
    video = getattr(args, "video", None)
    if not video or not (params["run.frames"] and scene.has_frames):
        return
    path = Path(video)
    if path.is_dir():
        raise BadInput(f"--video {video}: is a directory, not a video file path")
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise BadInput(f"--video {video}: {parent} is not a writable directory")


def check_restart_outputs(out: Path, run: Run) -> None:
    """A restart writes its snapshots from the stored one's number on: BadInput where DIR/snapshots
    already holds snapshots from there on (another run's, which it would overwrite)."""
    later = sorted(p.name for p in (out / "snapshots").glob("snapshot_*.hdf5")
                   if p.stem[len("snapshot_"):].isdigit() and int(p.stem[len("snapshot_"):]) >= run.snapshot_index)
    if later:
        raise BadInput(f"--restart: {out / 'snapshots'} already holds {', '.join(later)}, which this restart "
                       f"would overwrite; choose another --out or remove them")


def _execute_locked(scene: Scene, params: Parameters, args, runs: list, out: Path, wall0: float,
                    built0: int) -> int:
    """The run itself, in an output directory this process holds (:func:`execute`)."""
    from tisph import engine as engines
    from tisph.atomic import WriteError, atomic_write_text

    from ._gui import STOPPED_BY_USER, LiveView
    from ._progress import ProgressObserver

    formulations = run_formulations(params)
    restart = getattr(args, "restart_snapshot", None)
    ctx = RunContext(scene, params, out, runs)
    # set-up before the first pass: initial state and engines (a new engine compiles during
    # the initial passes and first step, which the step time then includes)
    ctx.extra.setdefault("summary", {}).update(
        startup_seconds=time.perf_counter() - wall0, engines_built=engines.stats.built - built0)
    if restart is not None:
        ctx.time = runs[0].sim.time
        ctx.output_index = last_output_index(params["run.t_end"], params["run.output_dt"], ctx.time)
    if params["run.frames"] and scene.has_frames:
        from tisph.video import FrameSequence

        if restart is not None:
            ctx.frames = _resume_frames(out / "frames", ctx.output_index + 1)
        else:
            ctx.frames = FrameSequence(out / "frames")
        ctx.video = Path(args.video) if args.video else out / f"{scene.name}.mp4"
    try:
        atomic_write_text(out / "config.toml", params.to_toml())
    except WriteError as exc:
        print(f"error: {exc}; nothing was run", file=sys.stderr)
        return EXIT_OUTPUT
    progress = ProgressObserver(f"{scene.name} [{','.join(formulations)}]", params["run.t_end"],
                                params["run.progress_seconds"], quiet=args.quiet, start=wall0)
    observers = [progress]
    live = LiveView(ctx, args) if getattr(args, "gui", False) else None
    if live is not None:
        observers.append(live)
    runner = make_runner(ctx, observers, wall_start=wall0)
    try:
        # what exists now (the engines' compiled kernels above all) is left out of the cyclic garbage
        # collector's passes while the run steps: a full pass over it costs tens of milliseconds,
        # which would land at random in the step times
        gc.collect()
        gc.freeze()
        try:
            outcome = runner.run()
        finally:
            gc.unfreeze()
        code = 0
        if outcome == "unstable":
            print(f"error: {runner.error}", file=sys.stderr)
            code = EXIT_UNSTABLE
        elif outcome == "interrupted":
            print(f"interrupted ({runner.interrupted() or 'SIGINT'}): writing the final snapshot and summary",
                  file=sys.stderr)
            code = EXIT_INTERRUPTED
        elif outcome == "write failed":
            print(f"error: {runner.error}", file=sys.stderr)
            code = EXIT_OUTPUT
        errors = {}
        for run in runs:
            try:
                errors[run.formulation] = scene.evaluate(run, params)
            except Exception as exc:  # an unstable state may not be evaluable: say so, keep going
                errors[run.formulation] = {}
                logging.getLogger(__name__).warning("could not evaluate %s: %s", run.formulation, exc)
        ctx.extra["errors"] = errors
        try:
            ctx.outputs.finish()
            if scene.finish:
                scene.finish(ctx)
            if ctx.frames is not None and len(ctx.frames) > 0 and code == 0 and not runner.interrupted():
                from tisph.video import encode_mp4

                if not args.quiet:
                    print(f"encoding {len(ctx.frames)} frames to {ctx.video} ...", flush=True)
                encode_mp4(ctx.frames, ctx.video, fps=params["run.fps"])
        except WriteError as exc:
            if code != EXIT_OUTPUT:
                print(f"error: {exc}", file=sys.stderr)
                for run in runs:
                    run.status = f"failed: {exc}"
            code = EXIT_OUTPUT
        if runner.interrupted() and code in (0, EXIT_INTERRUPTED):
            for run in runs:
                run.status = "interrupted"
            code = EXIT_INTERRUPTED
        wall = time.perf_counter() - wall0
        try:
            summary = write_summary(ctx, wall)
        except WriteError as exc:
            print(f"error: {exc}; {kept_outputs(out)}", file=sys.stderr)
            return EXIT_OUTPUT
        if not args.quiet:
            for form, errs in errors.items():
                text = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}" for k, v in errs.items())
                print(f"{scene.name} [{form}] errors: {text}" if text else
                      f"{scene.name} [{form}]: no error is defined at t = {ctx.runs[0].sim.time:.6g} (summary.json has the rest)")
            after = f" ({wall - progress.end:.1f} s after the last step: errors, pictures, summary)" \
                if progress.end is not None else ""
            print(f"wall time {wall:.2f} s{after}, status {summary['status']}, wrote {out}")
        runner.release_signals()
        if live is not None:
            live.close(hold=getattr(args, "hold", False) and code == 0 and summary["status"] != STOPPED_BY_USER)
        return code
    finally:
        runner.release_signals()  # the previous signal handlers, whatever happened


def main(scene: Scene, argv=None, prog: Optional[str] = None) -> int:
    """Entry point of ``python -m tisph.apps.<scene>`` (and ``tisph <scene>``): returns the exit status."""
    from ._progress import configure_logging

    configure_logging()
    argv = sys.argv[1:] if argv is None else argv
    try:
        params, args = parse(scene, argv, prog)
        if args.verbose and args.quiet:
            raise BadInput("--verbose and --quiet exclude each other")
        logging.getLogger("tisph").setLevel(logging.INFO if args.verbose else logging.WARNING)
        return execute(scene, params, args)
    except BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
