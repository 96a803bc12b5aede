"""How the command line runs a parsed scene: size checks, the output directory, the run with its
progress lines and live window, errors, pictures, video and summary.json, and the exit status
(:mod:`tisph.apps._errors`)."""
from __future__ import annotations

import gc
import logging
import os
import sys
import time
from pathlib import Path

from tisph.errors import BadInput
from tisph.output.outdir import OutputDirectory, scene_output_patterns
from tisph.params import Parameters
from tisph.run import Run, last_output_index
from tisph.scenes.base import Scene, run_formulations
from tisph.scenes.runs import RunContext, make_runner, new_runs, restore_run, write_summary

from ._errors import EXIT_INTERRUPTED, EXIT_OUTPUT, EXIT_UNSTABLE


def check_size(scene: Scene, params: Parameters, formulations: list, dry_run: bool,
               quiet: bool = True) -> bool:
    """Size the run of ``formulations`` before generating it (:func:`tisph.scenes.size.check_fits`,
    BadInput when it would not fit): with ``dry_run`` print the size and return True (nothing is
    written), else print it as the run's first line unless ``quiet``."""
    from tisph.scenes.size import check_fits

    size = check_fits(scene, params, formulations)
    if dry_run:
        print(f"{scene.name} at n = {params['run.n']}: {size.describe()}; nothing written")
        return True
    if not quiet:
        print(f"{scene.name} [{','.join(formulations)}] at n = {params['run.n']}: {size.describe()}",
              flush=True)
    return False


def execute(scene: Scene, params: Parameters, args) -> int:
    """Run a validated scene; returns the exit status."""
    from tisph import backend
    from tisph.apps._display import check_gui
    from tisph.numerics import engine as engines
    from tisph.numerics.neighbours import GridError

    check_gui(scene, params, args)
    if getattr(args, "export_swift", None) or getattr(args, "analyse", None):
        from tisph.apps._swift import analyse_scene, export_scene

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
    if restart is None and check_size(scene, params, formulations, getattr(args, "dry_run", False),
                                      args.quiet):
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
            announce = None if args.quiet else lambda line: print(line, flush=True)
            runs = new_runs(scene, params, announce=announce)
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
        for run in runs:  # the engines free for this process's next run at once, not at a collection
            run.sim.close()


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
                   if p.stem[len("snapshot_"):].isdigit()
                   and int(p.stem[len("snapshot_"):]) >= run.snapshot_index)
    if later:
        raise BadInput(f"--restart: {out / 'snapshots'} already holds {', '.join(later)}, which this restart "
                       f"would overwrite; choose another --out or remove them")


def _execute_locked(scene: Scene, params: Parameters, args, runs: list, out: Path, wall0: float,
                    built0: int) -> int:
    """The run itself, in an output directory this process holds (:func:`execute`)."""
    from tisph.apps._gui import STOPPED_BY_USER, LiveView
    from tisph.apps._progress import ProgressObserver
    from tisph.output.atomic import WriteError, atomic_write_text

    ctx = _run_context(scene, params, args, runs, out, wall0, built0)
    try:
        atomic_write_text(out / "config.toml", params.to_toml())
    except WriteError as exc:
        print(f"error: {exc}; nothing was run", file=sys.stderr)
        return EXIT_OUTPUT
    progress = ProgressObserver(f"{scene.name} [{','.join(run_formulations(params))}]", params["run.t_end"],
                                params["run.progress_seconds"], quiet=args.quiet, start=wall0)
    observers = [progress]
    live = LiveView(ctx, args) if getattr(args, "gui", False) else None
    if live is not None:
        observers.append(live)
    runner = make_runner(ctx, observers, wall_start=wall0)
    try:
        code = _outcome_code(runner, _run_frozen(runner))
        ctx.extra["errors"] = errors = _evaluate(scene, params, runs)
        code = _finish_outputs(scene, params, args, ctx, runner, code)
        wall = time.perf_counter() - wall0
        try:
            summary = write_summary(ctx, wall)
        except WriteError as exc:
            print(f"error: {exc}; {kept_outputs(out)}", file=sys.stderr)
            return EXIT_OUTPUT
        if not args.quiet:
            for form, errs in errors.items():
                text = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                 for k, v in errs.items())
                print(f"{scene.name} [{form}] errors: {text}" if text else
                      f"{scene.name} [{form}]: no error is defined at t = {ctx.runs[0].sim.time:.6g} "
                      f"(summary.json has the rest)")
            after = f" ({wall - progress.end:.1f} s after the last step: errors, pictures, summary)" \
                if progress.end is not None else ""
            print(f"wall time {wall:.2f} s{after}, status {summary['status']}, wrote {out}")
        runner.release_signals()
        if live is not None:
            live.close(hold=getattr(args, "hold", False) and code == 0
                       and summary["status"] != STOPPED_BY_USER)
        return code
    finally:
        runner.release_signals()  # the previous signal handlers, whatever happened


def _run_context(scene: Scene, params: Parameters, args, runs: list, out: Path, wall0: float,
                 built0: int) -> RunContext:
    """The context of the runs: the set-up's time, where a restart resumes, the frames and video."""
    from tisph.numerics import engine as engines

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
        from tisph.output.video import FrameSequence

        # a restart keeps the frames up to its snapshot and writes on after them
        ctx.frames = FrameSequence(out / "frames", keep=0 if restart is None else ctx.output_index + 1)
        ctx.video = Path(args.video) if args.video else out / f"{scene.name}.mp4"
    return ctx


def _run_frozen(runner) -> str:
    """``runner.run()``'s outcome, with what exists now (the engines' compiled kernels above all) left
    out of the cyclic garbage collector's passes while the run steps: a full pass over it costs tens
    of milliseconds, which would land at random in the step times."""
    gc.collect()
    gc.freeze()
    try:
        return runner.run()
    finally:
        gc.unfreeze()


def _outcome_code(runner, outcome: str) -> int:
    """The exit status of a run's outcome, its error said on stderr."""
    if outcome == "unstable":
        print(f"error: {runner.error}", file=sys.stderr)
        return EXIT_UNSTABLE
    if outcome == "interrupted":
        print(f"interrupted ({runner.interrupted() or 'SIGINT'}): writing the final snapshot and summary",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if outcome == "write failed":
        print(f"error: {runner.error}", file=sys.stderr)
        return EXIT_OUTPUT
    return 0


def _evaluate(scene: Scene, params: Parameters, runs: list) -> dict:
    """Each run's errors (``scene.evaluate``) by formulation; {} for a state that cannot be evaluated."""
    errors = {}
    for run in runs:
        try:
            errors[run.formulation] = scene.evaluate(run, params)
        except Exception as exc:  # an unstable state may not be evaluable: say so, keep going
            errors[run.formulation] = {}
            logging.getLogger(__name__).warning("could not evaluate %s: %s", run.formulation, exc)
    return errors


def _finish_outputs(scene: Scene, params: Parameters, args, ctx: RunContext, runner, code: int) -> int:
    """The outputs after the last step (the scene's, its pictures, the video of a run that ended
    well) and each run's status; returns the exit status ``code`` leads to."""
    from tisph.output.atomic import WriteError

    try:
        ctx.outputs.finish()
        if scene.finish:
            scene.finish(ctx)
        if ctx.frames is not None and len(ctx.frames) > 0 and code == 0 and not runner.interrupted():
            from tisph.output.video import encode_mp4

            if not args.quiet:
                print(f"encoding {len(ctx.frames)} frames to {ctx.video} ...", flush=True)
            encode_mp4(ctx.frames, ctx.video, fps=params["run.fps"])
    except WriteError as exc:
        if code != EXIT_OUTPUT:
            print(f"error: {exc}", file=sys.stderr)
            for run in ctx.runs:
                run.status = f"failed: {exc}"
        code = EXIT_OUTPUT
    if runner.interrupted() and code in (0, EXIT_INTERRUPTED):
        for run in ctx.runs:
            run.status = "interrupted"
        code = EXIT_INTERRUPTED
    return code

